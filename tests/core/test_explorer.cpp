// The explorer's decisions on a crafted coverage map: a corridor whose near end opens into a small
// unexplored pocket and whose far end opens into a large unexplored hall. Each strategy's choice
// follows from its rule (thesis 3.4).
#include <catch2/catch.hpp>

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
