// map_server yaml parser: the accepted subset, every error naming its line, and chunking
// independence (the same bytes split at every offset, and byte by byte, give the same result).
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>

#include "sim_hal/world/map_yaml_parser.hpp"

namespace {

using sim::MapYaml;
using sim::MapYamlParser;
using sim::ParseStatus;

struct Outcome {
  ParseStatus status = ParseStatus::kNeedMore;
  std::string error;
  MapYaml map;
};

bool same(const Outcome& a, const Outcome& b) {
  const MapYaml& x = a.map;
  const MapYaml& y = b.map;
  if (a.status != b.status || a.error != b.error) return false;
  if (x.image != y.image || x.resolution != y.resolution || x.origin_x != y.origin_x || x.origin_y != y.origin_y ||
      x.origin_yaw != y.origin_yaw || x.negate != y.negate || x.occupied_thresh != y.occupied_thresh ||
      x.free_thresh != y.free_thresh || x.has_start != y.has_start || x.start.x != y.start.x ||
      x.start.y != y.start.y || x.start.theta != y.start.theta || x.tour.size() != y.tour.size()) {
    return false;
  }
  for (std::size_t i = 0; i < x.tour.size(); ++i) {
    if (x.tour[i].x != y.tour[i].x || x.tour[i].y != y.tour[i].y) return false;
  }
  return true;
}

const std::uint8_t* bytes_of(const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); }

Outcome outcome_of(MapYamlParser& p) {
  p.finish();
  return {p.status(), p.error(), p.map()};
}

Outcome parse_whole(const std::string& in) {
  MapYamlParser p;
  p.feed(bytes_of(in), in.size());
  return outcome_of(p);
}

void check_chunking_invariant(const std::string& in) {
  const Outcome whole = parse_whole(in);
  for (std::size_t at = 0; at <= in.size(); ++at) {
    MapYamlParser p;
    p.feed(bytes_of(in), at);
    p.feed(bytes_of(in) + at, in.size() - at);
    INFO("split at byte " << at);
    REQUIRE(same(outcome_of(p), whole));
  }
  MapYamlParser p;
  for (std::size_t i = 0; i < in.size(); ++i) p.feed(bytes_of(in) + i, 1);
  REQUIRE(same(outcome_of(p), whole));
}

MapYaml parse_ok(const std::string& in) {
  check_chunking_invariant(in);
  const Outcome r = parse_whole(in);
  INFO(r.error);
  REQUIRE(r.status == ParseStatus::kDone);
  return r.map;
}

std::string parse_error(const std::string& in) {
  check_chunking_invariant(in);
  const Outcome r = parse_whole(in);
  REQUIRE(r.status == ParseStatus::kError);
  return r.error;
}

const std::string kBase =
    "image: map.pgm\n"
    "resolution: 0.05\n"
    "origin: [-1.0, 2.5, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

// kBase with the line for `key` replaced (or removed when `line` is empty).
std::string with(const std::string& key, const std::string& line) {
  std::string out;
  std::size_t pos = 0;
  bool replaced = false;
  while (pos < kBase.size()) {
    const std::size_t end = kBase.find('\n', pos);
    const std::string l = kBase.substr(pos, end - pos);
    if (l.rfind(key + ":", 0) == 0) {
      if (!line.empty()) out += line + "\n";
      replaced = true;
    } else {
      out += l + "\n";
    }
    pos = end + 1;
  }
  if (!replaced) out += line + "\n";
  return out;
}

}  // namespace

TEST_CASE("world yaml: a map_server file with our extensions", "[world][yaml]") {
  const MapYaml m = parse_ok(
      "\xEF\xBB\xBF# A map, CRLF line ends, comments everywhere\r\n"
      "---\r\n"
      "image: \"my map.pgm\"   # quoted, with a space\r\n"
      "resolution: 0.050\r\n"
      "origin: [ -12.5 , +3.0,0.0 ]\r\n"
      "negate: false\r\n"
      "occupied_thresh: 0.65\r\n"
      "free_thresh: 0.196\r\n"
      "mode: trinary\r\n"
      "\r\n"
      "unknown_key: [1, 2, {a: b}]\r\n"
      "another_unknown:\r\n"
      "  nested: value # ignored with its key\r\n"
      "  - item\r\n"
      "start: [1.5, -2.0, 3.14159]\r\n"
      "tour: [[0, 0], [1.5, 2e1],\r\n"
      "       # a comment inside the flow sequence\r\n"
      "\r\n"
      "       [-3, 4.25]]\r\n"
      "...\r\n");
  CHECK(m.image == "my map.pgm");
  CHECK(m.resolution == 0.05);
  CHECK(m.origin_x == -12.5);
  CHECK(m.origin_y == 3.0);
  CHECK(m.origin_yaw == 0.0);
  CHECK_FALSE(m.negate);
  CHECK(m.occupied_thresh == 0.65);
  CHECK(m.free_thresh == 0.196);
  REQUIRE(m.has_start);
  CHECK(m.start.x == 1.5);
  CHECK(m.start.y == -2.0);
  CHECK(m.start.theta == Approx(3.14159));
  REQUIRE(m.tour.size() == 3);
  CHECK(m.tour[1].x == 1.5);
  CHECK(m.tour[1].y == 20.0);
  CHECK(m.tour[2].x == -3.0);
  CHECK(m.tour[2].y == 4.25);
}

TEST_CASE("world yaml: minimal file, CR-only line ends, no final newline", "[world][yaml]") {
  std::string in = kBase;
  for (char& c : in) {
    if (c == '\n') c = '\r';
  }
  in += "negate_extra: 1\rtour: []";  // last line without a line end
  const MapYaml m = parse_ok(in);
  CHECK(m.image == "map.pgm");
  CHECK_FALSE(m.has_start);
  CHECK(m.tour.empty());
}

TEST_CASE("world yaml: plain scalars keep apostrophes and hashes inside words", "[world][yaml]") {
  const MapYaml m = parse_ok(with("image", "image: bob's#1 map.pgm # comment") + "negate_: true\n");
  CHECK(m.image == "bob's#1 map.pgm");
  CHECK(parse_ok(with("image", "image: 'it''s.pgm'")).image == "it's.pgm");
  CHECK(parse_ok(with("negate", "negate: 1")).negate);
}

TEST_CASE("world yaml: a tour of exactly kMaxWaypoints loads, one more does not", "[world][yaml]") {
  std::string tour = "tour: [";
  for (std::size_t i = 0; i < core::config::kMaxWaypoints; ++i) {
    tour += (i ? ", " : "") + std::string("[") + std::to_string(i) + ", " + std::to_string(i % 7) + "]";
  }
  const MapYaml m = parse_ok(kBase + tour + "]\n");
  CHECK(m.tour.size() == core::config::kMaxWaypoints);
  CHECK(m.tour.back().x == static_cast<double>(core::config::kMaxWaypoints - 1));
  CHECK_THAT(parse_error(kBase + tour + ", [1, 2]]\n"), Catch::Contains("line 7: tour: more than 256 points"));
}

TEST_CASE("world yaml: missing keys and bad values name the line", "[world][yaml]") {
  CHECK_THAT(parse_error(""), Catch::Contains("missing required key 'image'"));
  CHECK_THAT(parse_error(with("resolution", "")), Catch::Contains("missing required key 'resolution'"));
  CHECK_THAT(parse_error(with("negate", "")), Catch::Contains("missing required key 'negate'"));
  CHECK_THAT(parse_error(with("resolution", "resolution: .nan")),
             Catch::Contains("line 2: resolution: '.nan' is not a finite number"));
  CHECK_THAT(parse_error(with("resolution", "resolution: nan")), Catch::Contains("is not a finite number"));
  CHECK_THAT(parse_error(with("resolution", "resolution: -.inf")), Catch::Contains("is not a finite number"));
  CHECK_THAT(parse_error(with("origin", "origin: [inf, 0, 0]")),
             Catch::Contains("line 3: origin: element 1: 'inf' is not a finite number"));
  CHECK_THAT(parse_error(with("resolution", "resolution: 1e999")), Catch::Contains("'1e999' is out of range"));
  CHECK_THAT(parse_error(with("resolution", "resolution: -0.05")),
             Catch::Contains("line 2: resolution must be > 0, got -0.05"));
  CHECK_THAT(parse_error(with("resolution", "resolution: 0")), Catch::Contains("resolution must be > 0"));
  CHECK_THAT(parse_error(with("resolution", "resolution: 1000")), Catch::Contains("m per cell is absurd"));
  CHECK_THAT(parse_error(with("resolution", "resolution: 0.05m")), Catch::Contains("'0.05m' is not a number"));
  CHECK_THAT(parse_error(with("resolution", "resolution: 0x10")), Catch::Contains("is not a number"));
  CHECK_THAT(parse_error(with("resolution", "resolution:")), Catch::Contains("line 2: 'resolution' has no value"));
  CHECK_THAT(parse_error(with("origin", "origin: [1, 2]")), Catch::Contains("origin: expected 3 numbers, got 2"));
  CHECK_THAT(parse_error(with("origin", "origin: [1, 2, 3, 4]")), Catch::Contains("expected 3 numbers, got 4"));
  CHECK_THAT(parse_error(with("origin", "origin: [1, , 3]")), Catch::Contains("element 2: missing number"));
  CHECK_THAT(parse_error(with("origin", "origin: [1 2 3]")), Catch::Contains("'1 2 3' is not a number"));
  CHECK_THAT(parse_error(with("origin", "origin: [1, 2, 3] x")), Catch::Contains("unexpected text 'x' after"));
  CHECK_THAT(parse_error(with("origin", "origin: 1, 2, 3")), Catch::Contains("expected '['"));
  CHECK_THAT(parse_error(with("origin", "origin: [1e7, 0, 0]")), Catch::Contains("origin x 1e+07 m is absurd"));
  CHECK_THAT(parse_error(with("negate", "negate: 2")), Catch::Contains("negate: '2' is not 0, 1, true or false"));
  CHECK_THAT(parse_error(with("occupied_thresh", "occupied_thresh: 1.5")),
             Catch::Contains("occupied_thresh must be in 0..1, got 1.5"));
  CHECK_THAT(parse_error(with("free_thresh", "free_thresh: 0.7")),
             Catch::Contains("line 6: free_thresh 0.7 must be below occupied_thresh 0.65 (line 5)"));
  CHECK_THAT(parse_error(kBase + "mode: scale\n"), Catch::Contains("line 7: mode 'scale' is not supported"));
  CHECK_THAT(parse_error(kBase + "mode: fancy\n"), Catch::Contains("unknown mode 'fancy'"));
  CHECK_THAT(parse_error(with("image", "image: [a.pgm]")), Catch::Contains("image: expected a string"));
  CHECK_THAT(parse_error(with("image", "image: \"a.pgm")), Catch::Contains("line 1: unterminated quoted string"));
  CHECK_THAT(parse_error(with("image", "image: \"a\\n.pgm\"")), Catch::Contains("unsupported escape"));
  CHECK_THAT(parse_error(kBase + "start: [0, 0]\n"), Catch::Contains("line 7: start: expected 3 numbers, got 2"));
  CHECK_THAT(parse_error(kBase + "start: [0, 2e6, 0]\n"), Catch::Contains("start y 2e+06 m is absurd"));
  CHECK_THAT(parse_error(kBase + "tour: [[0, 0], [1, 2, 3]]\n"), Catch::Contains("point 2: expected [x, y], got 3"));
  CHECK_THAT(parse_error(kBase + "tour: [[0, 0] [1, 2]]\n"), Catch::Contains("expected ',' or ']' after point 1"));
  CHECK_THAT(parse_error(kBase + "tour: [1, 2]\n"), Catch::Contains("point 1: expected '['"));
  CHECK_THAT(parse_error(kBase + "tour: [[0, nan]]\n"), Catch::Contains("point 1: element 2: 'nan' is not a finite"));
}

TEST_CASE("world yaml: structural errors name the line", "[world][yaml]") {
  CHECK_THAT(parse_error(kBase + "resolution: 0.1\n"),
             Catch::Contains("line 7: duplicate key 'resolution' (first on line 2)"));
  CHECK_THAT(parse_error(kBase + "just some words\n"), Catch::Contains("line 7: expected 'key: value'"));
  CHECK_THAT(parse_error(kBase + "resolution:0.05\n"), Catch::Contains("line 7: expected 'key: value'"));
  CHECK_THAT(parse_error("  indented: 1\n" + kBase),
             Catch::Contains("line 1: indented line or list item before any key"));
  CHECK_THAT(parse_error(kBase + "  extra: 1\n"), Catch::Contains("line 7: unexpected indented line"));
  CHECK_THAT(parse_error("origin:\n  - 1\n  - 2\n"), Catch::Contains("line 1: 'origin' has no value"));
  CHECK_THAT(parse_error(kBase + "bad: \x01\n"), Catch::Contains("line 7: control byte 0x01 is not allowed"));
  CHECK_THAT(parse_error(std::string("image: a\0b.pgm\n", 15)), Catch::Contains("line 1: control byte 0x00"));
  CHECK_THAT(parse_error(kBase + "tour: [[0, 0]]]\n"), Catch::Contains("line 7: unbalanced ']'"));
  CHECK_THAT(parse_error(kBase + "tour: [[0, 0],\n  [1, 1]]]\n"), Catch::Contains("line 8: unbalanced ']'"));
  // Too big to re-parse at every split offset; the line-length check is not chunk-sensitive.
  const std::string too_long(MapYamlParser::kMaxLineBytes + 1, 'a');
  const Outcome long_line = parse_whole(kBase + "extra: x\n" + too_long + "\n");
  CHECK(long_line.status == ParseStatus::kError);
  CHECK_THAT(long_line.error, Catch::Contains("line 8: line longer than 65536 bytes"));
}

TEST_CASE("world yaml: a truncated file is an error, not a short value", "[world][yaml]") {
  CHECK_THAT(parse_error(kBase + "tour: [[0, 0], [1,"), Catch::Contains("line 7: '[' of 'tour' is never closed"));
  CHECK_THAT(parse_error(with("origin", "origin: [-1.0, 2.5")), Catch::Contains("'[' of 'origin' is never closed"));
  CHECK_THAT(parse_error("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nneg"),
             Catch::Contains("line 4: expected 'key: value'"));
  CHECK_THAT(parse_error("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate:"),
             Catch::Contains("line 4: 'negate' has no value"));
}

TEST_CASE("world yaml: the first error is kept, input after finish is refused", "[world][yaml]") {
  MapYamlParser p;
  const std::string bad = "resolution: x\nresolution: y\n";
  CHECK(p.feed(bytes_of(bad), bad.size()) == ParseStatus::kError);
  CHECK(p.finish() == ParseStatus::kError);
  CHECK_THAT(p.error(), Catch::Contains("line 1:"));

  MapYamlParser q;
  q.feed(bytes_of(kBase), kBase.size());
  REQUIRE(q.finish() == ParseStatus::kDone);
  CHECK(q.feed(bytes_of(kBase), 1) == ParseStatus::kError);
}
