#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/map/beam_model.hpp"
#include "core/math/rng.hpp"
#include "core/slam/slam_map.hpp"
#include "sim_hal/robot/sim_laser.hpp"
#include "tests/support/box_world.hpp"
#include "tests/support/reference_slam_map.hpp"

namespace {
// GMapping's full-cell test in float, written out: hits > fullness * visits.
bool gmapping_full(core::SlamCell s, double fullness) {
  return s.visits != 0 && static_cast<float>(s.hits) > static_cast<float>(fullness) * static_cast<float>(s.visits);
}

// Cells that differ between the map and the reference, and full-cell bits that differ from the
// rule applied to the reference's cells.
struct Differences {
  std::size_t cells = 0, bits = 0, full = 0;
};
Differences compare(const core::SlamMap& map, const core::SlamPatchMap& reference, const core::FullCellRule& rule) {
  Differences d;
  const core::GridGeometry& g = map.geometry();
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const core::SlamCell a = map.cell({x, y}), b = reference.get({x, y});
      if (a.hits != b.hits || a.visits != b.visits || a.mean_x != b.mean_x || a.mean_y != b.mean_y) ++d.cells;
      const core::SlamPatchBits* bits = map.patches().patch_summary_of({x, y});
      const bool bit = bits != nullptr && ((bits->rows[static_cast<std::size_t>(y % 32)] >> (x % 32)) & 1u) != 0;
      d.bits += bit != rule.full(b);
      d.full += rule.full(b);
    }
  }
  return d;
}

// A 12 m x 8 m room with an inner wall stub and two boxes, seen by a 360-degree laser.
struct RoomFixture {
  test_support::BoxWorld room{240, 160};
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{8} << 20);
  core::Arena arena{buffer};
  sim::SimLaser laser;
  hal::TimeUs t = 0;
  RoomFixture() {
    room.box(120, 4, 124, 70).box(40, 100, 60, 120).box(180, 30, 190, 60);
    sim::LaserSpec spec = sim::LaserSpec::sick_lms();
    spec.fov_deg = 360.0;
    spec.beams = 361;
    spec.dropout_probability = 0.0;
    REQUIRE(laser.init(room.view(), spec, 7, {}));
  }
  core::GridGeometry map_geometry() const {
    core::GridGeometry g = room.g;
    g.width = 256;
    return g;
  }
  hal::LaserScan scan_at(const core::Pose2& p) {
    laser.tick(t, p);
    t += 100'000;
    hal::LaserScan s;
    REQUIRE(laser.read(t - 100'000, s) == hal::ReadStatus::kOk);
    return s;
  }
};
}  // namespace

TEST_CASE("slam map: a beam passing through a cell that is not full leaves it not full, for every fullness from 0 to below 1", "[slam_map]") {
  // integrate() skips the full test of such cells; the rule checks the claim itself, and here it
  // is checked again against GMapping's float test over every cell state a map can hold.
  for (const double fullness : {0.0, 0.05, 0.1, 0.25, 0.5, 0.9, 0.999}) {
    const core::FullCellRule rule{fullness};
    std::size_t made_full = 0, mismatched = 0;
    for (int v = 0; v < 256; ++v) {
      for (int h = 0; h <= v; ++h) {
        const core::SlamCell c{static_cast<std::uint8_t>(h), static_cast<std::uint8_t>(v)};
        const core::SlamCell p = core::FullCellRule::passed(c);
        mismatched += rule.full(c) != gmapping_full(c, fullness);
        made_full += !gmapping_full(c, fullness) && gmapping_full(p, fullness);
      }
    }
    INFO("fullness " << fullness);
    CHECK(mismatched == 0);
    CHECK(made_full == 0);
    CHECK(rule.pass_keeps_not_full());
  }
  // A negative fullness makes a cell full after one pass: the rule says so.
  CHECK_FALSE(core::FullCellRule{-0.1}.pass_keeps_not_full());
  CHECK(core::kDefaultFullCellRule.pass_keeps_not_full());
}

TEST_CASE("slam map integration matches the plain reference when the pool runs out, with shared patches", "[slam_map]") {
  // Two maps on a small pool, the second sharing the first's patches (as after resampling), so
  // writes clone, and then allocations and clones are refused. The refusals must be the
  // reference's, cell for cell, and the first map must stay untouched by the second's writes.
  for (const double fullness : {core::kDefaultFullness, -0.1}) {
    RoomFixture f;
    const core::FullCellRule rule{fullness};
    core::SlamPatchPool pool, reference_pool;
    // The room spans 40 patches: the first map takes most of them, the second clones a few.
    REQUIRE(pool.init(f.arena, 44, core::SlamCell{}, "t") == core::Status::kOk);
    REQUIRE(reference_pool.init(f.arena, 44, core::SlamCell{}, "t") == core::Status::kOk);
    core::SlamMap a, b;
    test_support::ReferenceSlamMap ra, rb;
    REQUIRE(a.init(f.arena, pool, f.map_geometry(), rule) == core::Status::kOk);
    REQUIRE(b.init(f.arena, pool, f.map_geometry(), rule) == core::Status::kOk);
    REQUIRE(ra.map.init(f.arena, reference_pool, f.map_geometry(), "t") == core::Status::kOk);
    REQUIRE(rb.map.init(f.arena, reference_pool, f.map_geometry(), "t") == core::Status::kOk);
    core::Rng rng(5);
    std::size_t refused = 0, reference_refused = 0, refused_before_share = 0;
    std::size_t mismatched_scans = 0;
    for (int i = 0; i < 120; ++i) {
      const core::Pose2 p{1.0 + 10.0 * rng.uniform(), 1.0 + 6.0 * rng.uniform(), 6.28 * rng.uniform()};
      const hal::LaserScan scan = f.scan_at(p);
      if (i == 40) {
        refused_before_share = refused;
        b.share_from(a);
        rb.map.share_from(ra.map);
      }
      // Before the share only `a` maps; after it only `b` does.
      const std::size_t r = i < 40 ? a.integrate(scan, p, {}) : b.integrate(scan, p, {});
      const std::size_t rr = i < 40 ? ra.integrate(scan, p) : rb.integrate(scan, p);
      mismatched_scans += r != rr;
      refused += r;
      reference_refused += rr;
    }
    const Differences da = compare(a, ra.map, rule), db = compare(b, rb.map, rule);
    // How many cells the second map's writes changed (in its clones).
    std::size_t cloned_cells = 0;
    for (int y = 0; y < a.geometry().height; ++y) {
      for (int x = 0; x < a.geometry().width; ++x) cloned_cells += a.cell({x, y}).visits != b.cell({x, y}).visits;
    }
    INFO("fullness " << fullness << ": refused " << refused << " (" << refused_before_share << " before the share)"
                     << ", reference " << reference_refused << ", cells changed by clones " << cloned_cells);
    CHECK(mismatched_scans == 0);
    CHECK(refused == reference_refused);
    CHECK(refused > refused_before_share);  // the pool ran out for the clones
    CHECK(cloned_cells > 1000);             // and some clones were made
    CHECK(pool.exhausted() == reference_pool.exhausted());
    CHECK(da.cells == 0);
    CHECK(db.cells == 0);
    CHECK(da.bits == 0);
    CHECK(db.bits == 0);
    CHECK(da.full > 100);
  }
}

TEST_CASE("slam map integration keeps the full-cell bits under a rule where a pass can make a cell full", "[slam_map]") {
  // Fullness -0.1 (the filter refuses it, the map does not): every visited cell is full, so
  // every pass must set its bit; the skip of integrate() must not apply.
  RoomFixture f;
  const core::FullCellRule rule{-0.1};
  core::SlamPatchPool pool;
  REQUIRE(pool.init(f.arena, 128, core::SlamCell{}, "t") == core::Status::kOk);
  core::SlamMap map;
  test_support::ReferenceSlamMap reference;
  REQUIRE(map.init(f.arena, pool, f.map_geometry(), rule) == core::Status::kOk);
  REQUIRE(reference.map.init(f.arena, pool, f.map_geometry(), "t") == core::Status::kOk);
  core::Rng rng(9);
  for (int i = 0; i < 60; ++i) {
    const core::Pose2 p{3.0 + 6.0 * rng.uniform(), 2.0 + 4.0 * rng.uniform(), 6.28 * rng.uniform()};
    const hal::LaserScan scan = f.scan_at(p);
    CHECK(map.integrate(scan, p, {}) == 0);
    CHECK(reference.integrate(scan, p) == 0);
  }
  const Differences d = compare(map, reference.map, rule);
  CHECK(d.cells == 0);
  CHECK(d.bits == 0);
  CHECK(d.full > 5000);
}
