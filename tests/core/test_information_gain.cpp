#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <utility>
#include <vector>

#include "core/explore/gain_cache.hpp"
#include "core/explore/information_gain.hpp"
#include "core/grid/ray_trace.hpp"
#include "firmware/alloc/alloc_counter.hpp"

namespace {
struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{8} << 20);
  core::Arena arena{buffer};
  core::CoverageMap map;
  Fixture(const core::GridGeometry& g, const core::CoverageParams& p) {
    REQUIRE(map.init(arena, g, p) == core::Status::kOk);
  }
};

// Three 1 m cells in a row, two bins, u = 0.5 at every distance: small enough to do by hand.
core::CoverageParams two_bins() {
  core::CoverageParams p;
  p.bins = 2;
  p.uniform_base = 0.5;
  p.uniform_per_m = 0.0;
  p.uniform_max = 0.5;
  return p;
}
constexpr core::GridGeometry kRow{0.0, 0.0, 1.0, 3, 1};
constexpr core::GainParams kOneRay{1, 2.0};  // from (0.5, 0.5) along +x: cells 0, 1, 2

// 16 m square, 10 cm cells, 11 bins; the viewpoint (0.05, 0.05) is the centre of cell (80, 80).
constexpr core::GridGeometry kField{-8.0, -8.0, 0.1, 160, 160};

void observe_disc(core::CoverageMap& map, double radius, int times) {
  const core::GridGeometry& g = map.geometry();
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const double d = std::hypot(g.cell_center_x(x) - 0.05, g.cell_center_y(y) - 0.05);
      if (d > radius) continue;
      for (int i = 0; i < times; ++i) map.observe({x, y}, 0.0, d);
    }
  }
}
}  // namespace

TEST_CASE("one ray through three unobserved cells, by hand", "[info_gain]") {
  // Two bins, u = 0.5: L(passed) = 0.5 N(c; 0, 0.01) + 0.5 = (0.5 * 3.989423 + 0.5, 0.5) = (2.494711, 0.5).
  // An unobserved cell (0.5, 0.5) becomes (0.833039, 0.166961): H = 0.451035, gain g = ln 2 - H
  // = 0.242113. Unobserved cells have maximum-likelihood coverage 0 (the uniform histogram's
  // lowest mode), so the simulated beam crosses all three: P(none) = 1, E = 3 g = 0.726339.
  Fixture f(kRow, two_bins());
  CHECK(core::expected_information_gain(f.map, 0.5, 0.5, kOneRay) == Approx(0.726339).epsilon(1e-5));
}

TEST_CASE("one ray with a cell believed covered, by hand", "[info_gain]") {
  // Cell 1 saw one endpoint: (0.166961, 0.833039), most likely coverage 1, so the beam passes
  // cell 0 (m = 0, gain g = 0.242113) and surely ends in cell 1. Another endpoint there:
  // (0.166961 * 0.5, 0.833039 * 2.494711) -> (0.038618, 0.961382), H = 0.163528, gain
  // 0.451035 - 0.163528 = 0.287506. Cell 2 is never reached: E = g + 0.287506 = 0.529619.
  Fixture f(kRow, two_bins());
  f.map.observe({1, 0}, 1.0, 1.0);
  CHECK(f.map.ml_coverage({1, 0}) == 1.0);
  CHECK(core::expected_information_gain(f.map, 0.5, 0.5, kOneRay) == Approx(0.529619).epsilon(1e-5));
}

TEST_CASE("the observed surroundings of a viewpoint are worth less than unknown ones", "[info_gain]") {
  core::GainParams p;
  p.max_range = 3.0;
  Fixture f(kField, {});
  const double unknown = core::expected_information_gain(f.map, 0.05, 0.05, p);
  // Unknown cells are crossed (maximum-likelihood coverage 0), so every ray walks its 3 m.
  CHECK(unknown > 72 * 1.0);
  CHECK(std::isfinite(unknown));

  // Observed 20 times out to 1 m: the rays now reach unknown cells only further away, where u(d)
  // is larger, and the observed ones have nothing left to give.
  observe_disc(f.map, 1.0, 20);
  const double inner = core::expected_information_gain(f.map, 0.05, 0.05, p);
  CHECK(inner < unknown);
  // Observed out to beyond max_range: almost nothing is left to learn.
  observe_disc(f.map, 4.0, 20);
  const double all = core::expected_information_gain(f.map, 0.05, 0.05, p);
  CHECK(all >= 0.0);
  CHECK(all < 0.01 * unknown);
}

TEST_CASE("a viewpoint facing a close wall gains less than one in open unknown space", "[info_gain]") {
  Fixture f(kField, {});
  const core::GridGeometry& g = f.map.geometry();
  // A known wall along x = 0.55 (cells 85) from y = -4 to 4, the strip between it and the
  // viewpoint (cells 78..84) known free; everything else unknown.
  for (int y = 40; y < 120; ++y) {
    for (int x = 78; x <= 85; ++x) {
      const double d = std::hypot(g.cell_center_x(x) - 0.05, g.cell_center_y(y) - 0.05);
      for (int i = 0; i < 10; ++i) f.map.observe({x, y}, x == 85 ? 1.0 : 0.0, d);
    }
  }
  const core::GainParams p;
  const double walled = core::expected_information_gain(f.map, 0.05, 0.05, p);
  const double open = core::expected_information_gain(f.map, -5.0, 5.0, p);
  // The half facing the wall learns almost nothing, the other half as much as in the open.
  CHECK(walled < 0.75 * open);
  CHECK(walled > 0.25 * open);

  // Boxed in on all sides by walls 1 m away, everything inside seen 30 times: nothing is left.
  for (int y = 70; y <= 90; ++y) {
    for (int x = 70; x <= 90; ++x) {
      const bool wall = x == 70 || x == 90 || y == 70 || y == 90;
      const double d = std::hypot(g.cell_center_x(x) - 0.05, g.cell_center_y(y) - 0.05);
      for (int i = 0; i < 30; ++i) f.map.observe({x, y}, wall ? 1.0 : 0.0, d);
    }
  }
  const double boxed = core::expected_information_gain(f.map, 0.05, 0.05, p);
  CHECK(boxed >= 0.0);
  CHECK(boxed < 1e-3 * open);
}

TEST_CASE("the gain is finite and never negative, and 0 off the map", "[info_gain]") {
  Fixture f(kField, {});
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> cell(0, 159);
  std::uniform_real_distribution<double> coverage(0.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const core::CellIndex c{cell(rng), cell(rng)};
    f.map.observe(c, coverage(rng) < 0.7 ? 0.0 : coverage(rng), 2.0 * coverage(rng));
  }
  const alloc_counter::Scope scope;
  for (int i = 0; i < 50; ++i) {
    const double g = core::expected_information_gain(f.map, 14.0 * coverage(rng) - 7.0, 14.0 * coverage(rng) - 7.0, {});
    CHECK(std::isfinite(g));
    CHECK(g >= 0.0);
  }
  CHECK(scope.allocations() == 0);

  // A row known to be free: each ray's expectation would be slightly negative (an endpoint would
  // contradict the belief) and is clamped at 0.
  Fixture row(kRow, two_bins());
  for (int i = 0; i < 100; ++i) {
    for (int x = 0; x < 3; ++x) row.map.observe({x, 0}, 0.0, 1.0);
  }
  CHECK(core::expected_information_gain(row.map, 0.5, 0.5, kOneRay) == 0.0);

  CHECK(core::expected_information_gain(f.map, 100.0, 0.0, {}) == 0.0);
  CHECK(core::expected_information_gain(f.map, NAN, 0.0, {}) == 0.0);
  CHECK(core::expected_information_gain(f.map, 0.0, 0.0, {0, 8.0}) == 0.0);
  CHECK(core::expected_information_gain(f.map, 0.0, 0.0, {72, 0.0}) == 0.0);
}

namespace {
// The gain as eq. 3.16-3.18 define it, walking each ray cell by cell with outlook(): what
// expected_information_gain computes in chunks with prefetching, operation for operation.
double reference_gain(const core::CoverageMap& map, double x, double y, const core::GainParams& p) {
  const core::GridGeometry& g = map.geometry();
  double total = 0.0;
  const double step = 2.0 * 3.14159265358979323846 / p.rays;
  for (int r = 0; r < p.rays; ++r) {
    const double a = step * r;
    double survival = 1.0, passed = 0.0, expected = 0.0;
    core::trace_ray(g, x, y, x + p.max_range * std::cos(a), y + p.max_range * std::sin(a),
                    [&](core::CellIndex c, double) {
                      const double dx = g.cell_center_x(c.x) - x;
                      const double dy = g.cell_center_y(c.y) - y;
                      const core::CoverageMap::BeamOutlook o = map.outlook(c, std::sqrt(dx * dx + dy * dy));
                      expected += survival * o.ml_coverage * (passed + o.entropy - o.entropy_endpoint);
                      passed += o.entropy - o.entropy_passed;
                      survival *= 1.0 - o.ml_coverage;
                      return survival >= 1e-4;
                    });
    total += std::max(0.0, expected + survival * passed);
  }
  return total;
}
}  // namespace

TEST_CASE("the chunked, prefetching walk gives the cell-by-cell gain to the last bit", "[info_gain]") {
  // 5 cm cells and 8 m rays: up to 226 cells a ray, several chunks of 64; observed free space,
  // walls (rays that stop early), uncertain cells and unobserved space, as on a real frontier.
  const core::GridGeometry g{-8.0, -8.0, 0.05, 320, 320};
  Fixture f(g, core::CoverageParams{});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const double d = std::hypot(g.cell_center_x(x), g.cell_center_y(y));
      if (x == 250 && y > 40) {  // a wall
        for (int i = 0; i < 3; ++i) f.map.observe({x, y}, 1.0, d);
      } else if (x < 200 && uni(rng) < 0.9) {  // mostly observed free space, some of it once
        const int times = uni(rng) < 0.2 ? 1 : 4;
        for (int i = 0; i < times; ++i) f.map.observe({x, y}, 0.0, d);
      } else if (uni(rng) < 0.05) {  // scattered uncertain cells in the unknown
        f.map.observe({x, y}, uni(rng), d);
      }
    }
  }
  const core::GainParams p{36, 8.0};
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, std::pair{2.05, -1.35}, std::pair{-7.9, 7.9}, std::pair{4.6, 3.3}}) {
    const double gain = core::expected_information_gain(f.map, x, y, p);
    CHECK(gain > 0.0);
    CHECK(gain == reference_gain(f.map, x, y, p));
    // Again: the memoised outlooks of unobserved cells give the same bits as the first time.
    CHECK(core::expected_information_gain(f.map, x, y, p) == gain);
  }
}

TEST_CASE("an unobserved cell's outlook, memoised by distance, is entropy_after's", "[info_gain]") {
  const core::GridGeometry g{0.0, 0.0, 0.05, 64, 64};
  Fixture f(g, core::CoverageParams{});
  f.map.observe({3, 3}, 0.0, 1.0);  // one observed cell among unobserved ones
  for (int pass = 0; pass < 2; ++pass) {  // the second pass hits the memo
    for (const double d : {0.0, 0.025, 0.7071, 1.0, 3.3, 7.99, 8.0, 25.0}) {
      for (const core::CellIndex c : {core::CellIndex{0, 0}, core::CellIndex{63, 63}, core::CellIndex{3, 3}, core::CellIndex{10, 3}}) {
        const core::CoverageMap::BeamOutlook o = f.map.outlook(c, d);
        CHECK(o.entropy == f.map.entropy(c));
        CHECK(o.ml_coverage == f.map.ml_coverage(c));
        CHECK(o.entropy_passed == f.map.entropy_after(c, 0.0, d));
        CHECK(o.entropy_endpoint == f.map.entropy_after(c, 1.0, d));
      }
    }
  }
}

namespace {
// Storage for one GainRecord, as GainCache carves it.
struct OwnedRecord {
  std::vector<double> gains;
  std::vector<std::uint16_t> cells;
  core::GainRecord record;
  explicit OwnedRecord(int rays) : gains(static_cast<std::size_t>(rays)), cells(static_cast<std::size_t>(rays)) {
    record.ray_gain = gains;
    record.ray_cells = cells;
  }
  OwnedRecord(const OwnedRecord&) = delete;  // the record points into this one's vectors
  OwnedRecord& operator=(const OwnedRecord&) = delete;
};
}  // namespace

TEST_CASE("an evaluation from a record gives a full evaluation's bits while the map changes", "[info_gain]") {
  // Walls, free space, uncertain and unknown cells; then rounds of small scattered updates, some
  // on the viewpoints' rays and some far from them, as the scans between two decisions are.
  const core::GridGeometry g{0.0, 0.0, 0.05, 400, 400};
  Fixture f(g, core::CoverageParams{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (x == 200 && (y < 150 || y > 190)) {
        for (int i = 0; i < 3; ++i) f.map.observe({x, y}, 1.0, 2.0);
      } else if (x < 180 && uni(rng) < 0.8) {
        const int times = uni(rng) < 0.3 ? 1 : 3;
        for (int i = 0; i < times; ++i) f.map.observe({x, y}, 0.0, 1.0 + 5.0 * uni(rng));
      }
    }
  }
  const core::GainParams p{36, 8.0};
  std::vector<std::pair<double, double>> viewpoints;
  for (int i = 0; i < 12; ++i) viewpoints.emplace_back(1.0 + 18.0 * uni(rng), 1.0 + 18.0 * uni(rng));
  std::deque<OwnedRecord> records;
  for (std::size_t v = 0; v < viewpoints.size(); ++v) records.emplace_back(p.rays);
  for (int round = 0; round < 8; ++round) {
    INFO("round " << round);
    for (std::size_t v = 0; v < viewpoints.size(); ++v) {
      const auto [x, y] = viewpoints[v];
      const double full = core::expected_information_gain(f.map, x, y, p);
      CHECK(core::expected_information_gain(f.map, x, y, p, &records[v].record) == full);
      CHECK(records[v].record.valid);
      CHECK(records[v].record.total == full);
      CHECK(records[v].record.revision == f.map.revision());
    }
    // A few discs of updates: cells on some viewpoints' rays change, most rays keep their cells.
    for (int k = 0; k < 3; ++k) {
      const int cx = static_cast<int>(uni(rng) * g.width), cy = static_cast<int>(uni(rng) * g.height);
      for (int y = cy - 6; y <= cy + 6; ++y) {
        for (int x = cx - 6; x <= cx + 6; ++x) f.map.observe({x, y}, uni(rng) < 0.2 ? 1.0 : 0.0, 3.0);
      }
    }
    // And one update of a single cell next to a viewpoint, which one of its rays reads.
    const auto [vx, vy] = viewpoints[static_cast<std::size_t>(round) % viewpoints.size()];
    f.map.observe(g.cell_of(vx + 0.3, vy), 1.0, 0.3);
  }
}

TEST_CASE("a record is kept only with room for every ray, and an invalid one is not used", "[info_gain]") {
  const core::GridGeometry g{0.0, 0.0, 0.05, 200, 200};
  Fixture f(g, core::CoverageParams{});
  f.map.observe({60, 60}, 1.0, 1.0);
  const core::GainParams p{36, 8.0};
  const double full = core::expected_information_gain(f.map, 3.0, 3.0, p);
  OwnedRecord small(35);
  CHECK(core::expected_information_gain(f.map, 3.0, 3.0, p, &small.record) == full);
  CHECK_FALSE(small.record.valid);
  // A record marked invalid holds garbage: it must not be read.
  OwnedRecord r(36);
  std::fill(r.gains.begin(), r.gains.end(), 1e9);
  std::fill(r.cells.begin(), r.cells.end(), std::uint16_t{1});
  r.record.revision = f.map.revision();
  r.record.read = {{0, 0}, {199, 199}};
  r.record.total = 1e9;
  CHECK(core::expected_information_gain(f.map, 3.0, 3.0, p, &r.record) == full);
  CHECK(r.record.valid);
  // Off the map, or without rays: 0, and nothing recorded.
  CHECK(core::expected_information_gain(f.map, -1.0, 3.0, p, &r.record) == 0.0);
  CHECK_FALSE(r.record.valid);
}

TEST_CASE("the gain cache hands back a viewpoint's record and makes room for new ones", "[info_gain]") {
  std::vector<std::byte> buffer(std::size_t{4} << 20);
  core::Arena arena{buffer};
  core::GainCache cache;
  REQUIRE(cache.init(arena, 36) == core::Status::kOk);
  const core::GridGeometry g{0.0, 0.0, 0.05, 200, 200};
  Fixture f(g, core::CoverageParams{});
  const core::GainParams p{36, 8.0};
  const double gain = core::expected_information_gain(f.map, 3.0, 3.0, p, &cache.record(7));
  CHECK(cache.record(7).valid);
  CHECK(cache.record(7).total == gain);
  CHECK_FALSE(cache.record(8).valid);
  // Far more viewpoints than records: every record handed out has room for the rays.
  for (int cell = 0; cell < static_cast<int>(3 * core::GainCache::kRecords); ++cell) {
    core::GainRecord& r = cache.record(cell);
    CHECK(r.ray_gain.size() == 36);
    r.valid = true;
  }
  cache.clear();
  CHECK_FALSE(cache.record(7).valid);
  // Before init, or for a negative cell: a record without room, never kept.
  core::GainCache none;
  CHECK(none.record(3).ray_gain.empty());
  CHECK(cache.record(-1).ray_gain.empty());
}
