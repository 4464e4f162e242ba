// End to end: replayed SLAM on a map larger than the default (--map-size) keeps mapping where the
// default 102.4 m map has no cells. The first 25 s (125 scans, re-timed at 0.2 s) of MIT Killian
// Court's corrected log with its own poses as odometry: the robot is 60 m from the start by scan
// 80 (in its corridor), beyond the default map's 51.2 m half-width.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "tests/support/run_binary.hpp"
#include "tools/eval/perturb.hpp"

namespace {

struct MapFile {
  int width = 0;
  int height = 0;
  double origin_x = NAN;
  double origin_y = NAN;
  std::string cells;  // row 0 = the top row of the image
};

MapFile read_map(const std::string& dir) {
  MapFile m;
  const std::string yaml = test_support::read_file(dir + "/map.yaml");
  const auto at = yaml.find("origin: [");
  if (at != std::string::npos) std::sscanf(yaml.c_str() + at, "origin: [%lf, %lf", &m.origin_x, &m.origin_y);
  const std::string pgm = test_support::read_file(dir + "/map.pgm");
  // "P5\n# comment\nW H\n255\n" then the bytes.
  std::size_t pos = 0;
  for (int line = 0; line < 4 && pos != std::string::npos; ++line) {
    const std::size_t next = pgm.find('\n', pos);
    if (line == 2) std::sscanf(pgm.c_str() + pos, "%d %d", &m.width, &m.height);
    pos = next == std::string::npos ? next : next + 1;
  }
  if (pos != std::string::npos) m.cells = pgm.substr(pos);
  return m;
}

// Cells observed (not the unknown grey) farther than `radius` metres from (x, y).
std::size_t known_beyond(const MapFile& m, double x, double y, double radius) {
  constexpr unsigned char kUnknown = 205;
  std::size_t n = 0;
  for (int row = 0; row < m.height; ++row) {
    const double cy = m.origin_y + (m.height - 1 - row + 0.5) * 0.05;
    for (int col = 0; col < m.width; ++col) {
      if (static_cast<unsigned char>(m.cells[static_cast<std::size_t>(row) * m.width + col]) == kUnknown) continue;
      const double cx = m.origin_x + (col + 0.5) * 0.05;
      if (std::hypot(cx - x, cy - y) > radius) ++n;
    }
  }
  return n;
}

double farthest_from_first(const std::string& trajectory) {
  std::ifstream in(trajectory);
  double t = 0, x = 0, y = 0, th = 0, x0 = 0, y0 = 0, far = 0;
  bool first = true;
  while (in >> t >> x >> y >> th) {
    if (first) x0 = x, y0 = y, first = false;
    far = std::fmax(far, std::hypot(x - x0, y - y0));
  }
  return far;
}

bool run_onboard_ok(const std::string& args) {
  const test_support::Run r = test_support::run_onboard(args);
  if (r.status != 0) UNSCOPED_INFO(r.output);
  return r.status == 0;
}

}  // namespace

TEST_CASE("replayed SLAM on a 300 m map keeps mapping 60 m from the start", "[e2e][slam][map_extent]") {
  const std::string dir = test_support::temp_dir("mapsize");
  eval::PerturbOptions po;
  po.noise = {0.0, 0.0, 0.0, 0.0, 1.0, 0.0};  // the corrected poses themselves
  po.retime_period = 0.2;
  eval::PerturbResult pr;
  std::string error;
  REQUIRE(eval::perturb_log(std::string(ONBOARD_SHARED_DATA) + "/mit-killian/infinite-corridor-corrected.log.gz",
                            dir + "/killian.clf", po, pr, error));
  const std::string common =
      "--hal replay --log " + dir + "/killian.clf --mode slam --particles 4 --duration 25 --no-progress";
  REQUIRE(run_onboard_ok(common + " --map-size 300 --out " + dir + "/large"));
  REQUIRE(run_onboard_ok(common + " --out " + dir + "/default"));

  const MapFile large = read_map(dir + "/large");
  CHECK(large.width == 188 * 32);  // 300 m rounded up to whole 1.6 m patches: 300.8 m
  CHECK(large.height == large.width);
  CHECK(large.origin_x == Approx(-150.4));  // centred on the start, the map frame's origin
  CHECK(large.origin_y == Approx(-150.4));
  const MapFile normal = read_map(dir + "/default");
  CHECK(normal.width == 2048);
  CHECK(normal.origin_x == Approx(-51.2));

  CHECK(farthest_from_first(dir + "/large/trajectory.txt") > 60.0);
  // The large map holds walls seen from there; the default one cannot hold anything that far.
  CHECK(known_beyond(large, 0.0, 0.0, 60.0) > 1000);
  CHECK(known_beyond(normal, 0.0, 0.0, 60.0) == 0);
  const std::string s = test_support::read_file(dir + "/large/summary.json");
  CHECK(test_support::json_number(s, "refused_updates") == 0);
  CHECK(test_support::json_number(s, "allocations_after_init") == 0);
}
