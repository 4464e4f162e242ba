// The explorer's decisions on a crafted coverage map: a corridor whose near end opens into a small
// unexplored pocket and whose far end opens into a large unexplored hall. Each strategy's choice
// follows from its rule (thesis 3.4).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/explore/explorer.hpp"
#include "tests/support/explorer_grid.hpp"

namespace {

struct Crafted {
  test_support::ExplorerGrid grid;

  explicit Crafted(core::ExploreParams p) : grid(p, {0.0, 0.0, 0.05, 400, 160}) {  // 20 m x 8 m
    // Corridor from x = 2 to 12 m, 2 m wide, walled above and below; explored.
    grid.fill(2.0, 3.0, 12.0, 5.0, 0.0);
    grid.fill(2.0, 2.6, 12.0, 3.0, 1.0);
    grid.fill(2.0, 5.0, 12.0, 5.4, 1.0);
    // The near end (x < 2) is a 1 m deep pocket closed by an explored wall at x = 1.
    grid.fill(0.6, 2.6, 1.0, 5.4, 1.0);
    grid.fill(1.0, 2.6, 2.0, 3.0, 1.0);
    grid.fill(1.0, 5.0, 2.0, 5.4, 1.0);
    // Beyond x = 12 m lies 8 m of unexplored hall.
    hal::LaserScan none;  // marks that a scan has arrived
    grid.explorer->integrate(none, {4.0, 4.0, 0.0}, {});
  }

  // Steps decisions until the explorer has a target; returns it.
  core::Waypoint decide(const core::Pose2& pose) {
    for (int i = 0; i < 10000 && !grid.explorer->has_target() && !grid.explorer->done(); ++i) {
      (void)grid.explorer->step(i * 10'000, pose, false, false);
    }
    REQUIRE(grid.explorer->has_target());
    return grid.explorer->target();
  }
};

core::ExploreParams with(core::Strategy s, double alpha = 0.4) {
  core::ExploreParams p;
  p.selection.strategy = s;
  p.selection.alpha = alpha;
  return p;
}

}  // namespace

TEST_CASE("CL and scan counting go to the near pocket, IG to the far hall", "[explore][explorer]") {
  const core::Pose2 robot{4.0, 4.0, 0.0};
  CHECK(Crafted(with(core::Strategy::kClosest)).decide(robot).x < 3.0);
  CHECK(Crafted(with(core::Strategy::kScanCount)).decide(robot).x < 3.0);
  CHECK(Crafted(with(core::Strategy::kInfoGain)).decide(robot).x > 11.0);
}

TEST_CASE("IG_WIN keeps to its window, IG_CL's alpha moves the choice between CL and IG", "[explore][explorer]") {
  const core::Pose2 robot{4.0, 4.0, 0.0};
  CHECK(Crafted(with(core::Strategy::kInfoGainWindow)).decide(robot).x < 3.0);  // the hall is 8 m away
  CHECK(Crafted(with(core::Strategy::kInfoGainClosest, 0.0)).decide(robot).x < 3.0);
  CHECK(Crafted(with(core::Strategy::kInfoGainClosest, 1.0)).decide(robot).x > 11.0);
}

TEST_CASE("the chosen path starts at the robot, stays in the corridor and ends at the target", "[explore][explorer]") {
  Crafted c(with(core::Strategy::kInfoGain));
  const core::Waypoint t = c.decide({4.0, 4.0, 0.0});
  const auto path = c.grid.explorer->path();
  REQUIRE(!path.empty());
  CHECK(path.back().x == Approx(t.x));
  CHECK(path.back().y == Approx(t.y));
  for (const core::Waypoint& w : path) {
    CHECK(w.y > 3.3);  // robot radius + margin from the walls at 3.0 and 5.0
    CHECK(w.y < 4.7);
  }
}

TEST_CASE("the snapshot is the per-cell summary of the coverage map, partial edge blocks included", "[explore][explorer]") {
  // Odd width and height: the last planning row and column hold one coverage cell per block.
  for (const bool block_occupancy : {false, true})
  for (const core::Strategy s : {core::Strategy::kInfoGainClosest, core::Strategy::kScanCount}) {
    INFO("frontier_block_occupancy " << block_occupancy);
    core::ExploreParams p = with(s);
    p.count_n = 2;
    p.frontier_block_occupancy = block_occupancy;
    test_support::ExplorerGrid grid(p, {0.0, 0.0, 0.05, 101, 77}, std::size_t{8} << 20);
    auto& e = grid.explorer;
    const core::GridGeometry& g = grid.g;
    core::CoverageMap& m = e->coverage_for_test();
    unsigned state = 1;
    const auto next = [&] { return (state = state * 1103515245u + 12345u) >> 16; };
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const unsigned r = next() % 8;  // 0-2 unobserved, else 1..5 observations of 0, 1 or in between
        if (r < 3) continue;
        for (unsigned k = 0; k < r - 2; ++k) m.observe({x, y}, r == 7 ? 1.0 : r == 6 ? 0.4 : 0.0, 0.5 + 0.1 * k);
      }
    }
    hal::LaserScan none;
    e->integrate(none, {1.0, 1.0, 0.0}, {});
    // One step at a time until the snapshot is done (the cost map phase follows it).
    (void)e->step(0, {1.0, 1.0, 0.0}, false, false);
    for (int i = 1; i < 100 && e->stats().total_entropy == 0.0; ++i) (void)e->step(i * 10'000, {1.0, 1.0, 0.0}, false, false);
    REQUIRE(e->stats().total_entropy > 0.0);

    const core::GridGeometry& pg = e->plan_geometry();
    double entropy = 0.0;
    std::size_t explored = 0, uncertain = 0;
    for (int py = 0; py < pg.height; ++py) {
      for (int px = 0; px < pg.width; ++px) {
        double seen_max = -1.0, certain_max = -1.0;
        bool any_certain = false;
        for (int y = 2 * py; y < 2 * py + 2 && y < g.height; ++y) {
          for (int x = 2 * px; x < 2 * px + 2 && x < g.width; ++x) {
            const core::CellIndex c{x, y};
            if (m.observations(c) == 0) {
              entropy += m.max_entropy();
              continue;
            }
            const double h = m.entropy(c);
            entropy += h;
            if (h < p.entropy_threshold) ++explored; else ++uncertain;
            const bool certain = s == core::Strategy::kScanCount ? m.observations(c) >= p.count_n : h < p.entropy_threshold;
            any_certain = any_certain || certain;
            seen_max = std::max(seen_max, m.mean_coverage(c));
            if (certain) certain_max = std::max(certain_max, m.mean_coverage(c));
          }
        }
        // Explored once a cell is certain; with frontier_block_occupancy valued as the block's
        // occupancy (all its observed cells), else by its certain cells alone.
        const double value = block_occupancy ? seen_max : certain_max;
        const std::uint8_t want = any_certain ? static_cast<std::uint8_t>(std::lround(value * 200.0)) : core::kPlanUnknown;
        CHECK(e->explored_snapshot()[static_cast<std::size_t>(py * pg.width + px)] == want);
      }
    }
    CHECK(e->stats().total_entropy == entropy);
    CHECK(e->stats().explored_cells == explored);
    CHECK(e->stats().uncertain_cells == uncertain);
  }
}

TEST_CASE("a frontier behind a wall is not viewed through the wall", "[explore][explorer]") {
  // A closed, explored room (x, y in 2 .. 6 m, walls 0.4 m thick) and, outside its right wall, a
  // strip of free cells next to unknown space: what a misplaced SLAM scan leaves behind a wall.
  // The strip is a frontier no reachable cell can see, so exploration ends instead of sending
  // the robot to the wall's near side.
  for (const core::Strategy s : {core::Strategy::kClosest, core::Strategy::kInfoGainClosest}) {
    INFO(core::to_string(s));
    test_support::ExplorerGrid grid(with(s), {0.0, 0.0, 0.05, 200, 160});
    auto& e = grid.explorer;
    grid.fill(1.6, 1.6, 6.4, 6.4, 1.0);  // walls, then the room's inside over them
    grid.fill(2.0, 2.0, 6.0, 6.0, 0.0);
    grid.fill(6.4, 2.0, 6.6, 6.0, 0.0);  // the strip behind the right wall
    hal::LaserScan none;
    e->integrate(none, {4.0, 4.0, 0.0}, {});
    for (int i = 0; i < 10000 && !e->has_target() && !e->done(); ++i) (void)e->step(i * 10'000, {4.0, 4.0, 0.0}, false, false);
    CHECK(e->stats().last_frontier_cells > 0);
    CHECK(e->done());
    CHECK(e->stats().termination == core::Termination::kNoReachableTarget);
  }
}

TEST_CASE("a frontier looked at from its target and still there is settled: exploration ends", "[explore][explorer]") {
  // An explored room (x, y in 2 .. 6 m) whose right wall has a 0.6 m gap to unknown space: a gap
  // the robot (0.7 m with its margin) cannot pass. The test integrates no beams, so the unknown
  // beyond the gap never resolves, like the inside of a wall whose surface a misplaced SLAM scan
  // crossed. After the robot arrives at the gap's viewpoint facing it, the gap's frontier cells
  // are settled and exploration ends as explored; without settling (settle_looks out of reach),
  // the same arrival leaves them targets.
  for (const int settle_looks : {1, 255}) {
    INFO("settle_looks " << settle_looks);
    core::ExploreParams p = with(core::Strategy::kClosest);
    p.settle_looks = settle_looks;
    test_support::ExplorerGrid grid(p, {0.0, 0.0, 0.05, 200, 160});
    auto& e = grid.explorer;
    grid.fill(1.6, 1.6, 6.4, 6.4, 1.0);
    grid.fill(2.0, 2.0, 6.0, 6.0, 0.0);
    grid.fill(6.0, 3.7, 6.4, 4.3, 0.0);  // the gap
    // A scan whose beams carry nothing: it sets the laser's field of view (180 degrees).
    hal::LaserScan scan;
    scan.angle_min = static_cast<float>(-M_PI / 2);
    scan.angle_increment = static_cast<float>(M_PI / 180);
    scan.range_max = 30.0f;
    scan.beam_count = 181;
    e->integrate(scan, {4.0, 4.0, 0.0}, {});
    hal::TimeUs t = 0;
    const auto decide = [&](const core::Pose2& pose) {
      for (int i = 0; i < 10000 && e->state() == core::ExploreState::kDeciding; ++i) (void)e->step(t += 10'000, pose, false, false);
    };
    (void)e->step(t, {4.0, 4.0, 0.0}, false, false);
    decide({4.0, 4.0, 0.0});
    REQUIRE(e->has_target());
    const core::Waypoint target = e->target();
    CHECK(target.x > 5.0);
    // Arrive facing the gap.
    const core::Pose2 there{target.x, target.y, 0.0};
    e->integrate(scan, there, {});
    (void)e->step(t += 10'000, there, true, false);
    decide(there);
    if (settle_looks == 1) {
      CHECK(e->stats().looks > 0);
      CHECK(e->stats().settled_frontier_cells == e->stats().last_frontier_cells);
      CHECK(e->done());
      CHECK(e->stats().termination == core::Termination::kExplored);
    } else {
      CHECK(e->stats().settled_frontier_cells == 0);
      CHECK(e->stats().termination != core::Termination::kExplored);
    }
  }
}

TEST_CASE("beams enter the coverage map up to coverage_range: nearer cells passed, no far endpoint", "[explore][explorer]") {
  for (const double range : {1e9, 8.0}) {
    INFO("coverage_range " << range);
    core::ExploreParams p = with(core::Strategy::kClosest);
    p.coverage_range = range;
    test_support::ExplorerGrid grid(p, {0.0, 0.0, 0.05, 400, 160});  // 20 m x 8 m
    auto& e = grid.explorer;
    const core::GridGeometry& g = grid.g;
    hal::LaserScan scan;
    scan.angle_min = 0.0f;
    scan.angle_increment = 0.1f;
    scan.range_max = 30.0f;
    scan.beam_count = 2;
    scan.ranges[0] = 12.0f;  // along y = 4 to x = 13
    scan.ranges[1] = 5.0f;   // at 0.1 rad: ends near (5.98, 4.50)
    scan.valid[0] = scan.valid[1] = 1;
    core::BeamModelParams beams;
    e->integrate(scan, {1.0, 4.0, 0.0}, beams);
    const core::CoverageMap& m = e->coverage();
    CHECK(m.observations(g.cell_of(7.0, 4.0)) == 1);  // passed either way
    CHECK(m.mean_coverage(g.cell_of(7.0, 4.0)) < 0.5);
    const core::CellIndex near_end = g.cell_of(1.0 + 5.0 * std::cos(0.1), 4.0 + 5.0 * std::sin(0.1));
    CHECK(m.observations(near_end) == 1);
    CHECK(m.mean_coverage(near_end) > 0.5);  // the near endpoint is kept
    if (range < 100.0) {
      CHECK(m.observations(g.cell_of(10.0, 4.0)) == 0);  // beyond 8 m: nothing
      CHECK(m.observations(g.cell_of(13.02, 4.0)) == 0);  // the far endpoint is dropped
    } else {
      CHECK(m.observations(g.cell_of(10.0, 4.0)) == 1);
      CHECK(m.mean_coverage(g.cell_of(13.02, 4.0)) > 0.5);
    }
  }
}
