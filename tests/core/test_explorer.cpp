// The explorer's decisions on a crafted coverage map: a corridor whose near end opens into a small
// unexplored pocket and whose far end opens into a large unexplored hall. Each strategy's choice
// follows from its rule (thesis 3.4).
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <vector>

#include "core/explore/explorer.hpp"

namespace {

struct Crafted {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{40} << 20);
  core::Arena arena{buffer};
  std::unique_ptr<core::Explorer> explorer = std::make_unique<core::Explorer>();
  core::GridGeometry g{0.0, 0.0, 0.05, 400, 160};  // 20 m x 8 m

  explicit Crafted(core::ExploreParams p) {
    REQUIRE(explorer->init(arena, g, p, nullptr) == core::Status::kOk);
    core::CoverageMap& m = explorer->coverage_for_test();
    const auto fill = [&](double x0, double y0, double x1, double y1, double coverage) {
      for (int y = g.cell_of(0, y0).y; y < g.cell_of(0, y1).y; ++y)
        for (int x = g.cell_of(x0, 0).x; x < g.cell_of(x1, 0).x; ++x)
          for (int k = 0; k < 6; ++k) m.observe({x, y}, coverage, 1.0);
    };
    // Corridor from x = 2 to 12 m, 2 m wide, walled above and below; explored.
    fill(2.0, 3.0, 12.0, 5.0, 0.0);
    fill(2.0, 2.6, 12.0, 3.0, 1.0);
    fill(2.0, 5.0, 12.0, 5.4, 1.0);
    // The near end (x < 2) is a 1 m deep pocket closed by an explored wall at x = 1.
    fill(0.6, 2.6, 1.0, 5.4, 1.0);
    fill(1.0, 2.6, 2.0, 3.0, 1.0);
    fill(1.0, 5.0, 2.0, 5.4, 1.0);
    // Beyond x = 12 m lies 8 m of unexplored hall.
    hal::LaserScan none;  // marks that a scan has arrived
    explorer->integrate(none, {4.0, 4.0, 0.0}, {});
  }

  // Steps decisions until the explorer has a target; returns it.
  core::Waypoint decide(const core::Pose2& pose) {
    for (int i = 0; i < 10000 && !explorer->has_target() && !explorer->done(); ++i) {
      (void)explorer->step(i * 10'000, pose, false, false);
    }
    REQUIRE(explorer->has_target());
    return explorer->target();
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

TEST_CASE("IG_WIN keeps to its window; IG_CL's alpha moves the choice between CL and IG", "[explore][explorer]") {
  const core::Pose2 robot{4.0, 4.0, 0.0};
  CHECK(Crafted(with(core::Strategy::kInfoGainWindow)).decide(robot).x < 3.0);  // the hall is 8 m away
  CHECK(Crafted(with(core::Strategy::kInfoGainClosest, 0.0)).decide(robot).x < 3.0);
  CHECK(Crafted(with(core::Strategy::kInfoGainClosest, 1.0)).decide(robot).x > 11.0);
}

TEST_CASE("the chosen path starts at the robot, stays in the corridor and ends at the target", "[explore][explorer]") {
  Crafted c(with(core::Strategy::kInfoGain));
  const core::Waypoint t = c.decide({4.0, 4.0, 0.0});
  const auto path = c.explorer->path();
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
  for (const core::Strategy s : {core::Strategy::kInfoGainClosest, core::Strategy::kScanCount}) {
    core::ExploreParams p = with(s);
    p.count_n = 2;
    std::vector<std::byte> buffer(std::size_t{8} << 20);
    core::Arena arena{buffer};
    auto e = std::make_unique<core::Explorer>();
    const core::GridGeometry g{0.0, 0.0, 0.05, 101, 77};
    REQUIRE(e->init(arena, g, p, nullptr) == core::Status::kOk);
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
        double certain_max = -1.0;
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
            if (certain && m.mean_coverage(c) > certain_max) certain_max = m.mean_coverage(c);
          }
        }
        const std::uint8_t want = certain_max < 0.0 ? core::kPlanUnknown : static_cast<std::uint8_t>(std::lround(certain_max * 200.0));
        CHECK(e->explored_snapshot()[static_cast<std::size_t>(py * pg.width + px)] == want);
      }
    }
    CHECK(e->stats().total_entropy == entropy);
    CHECK(e->stats().explored_cells == explored);
    CHECK(e->stats().uncertain_cells == uncertain);
  }
}
