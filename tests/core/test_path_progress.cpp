// Progress along a path (core/control/path_progress.hpp) and the explorer's "no progress" rule
// built on it: a robot that follows a detour is not giving up its target.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <vector>

#include "core/control/path_progress.hpp"
#include "core/explore/explorer.hpp"
#include "tests/support/explorer_grid.hpp"

TEST_CASE("the remaining path length falls along a detour whose target gets no nearer", "[explore][path]") {
  // Up 3 m, across 1 m, down 3 m: the target (1, 0) is 1 m from the start in a straight line.
  const core::Waypoint path[] = {{0.0, 3.0}, {1.0, 3.0}, {1.0, 0.0}};
  core::PathProgress p;
  p.reset(path, 0.0, 0.0);
  CHECK(p.remaining(0.0, 0.0) == Approx(7.0));
  CHECK(p.remaining(0.0, 2.0) == Approx(5.0));  // 2 m driven, the target now 2.2 m away
  CHECK(p.remaining(0.5, 3.0) == Approx(3.5));
  CHECK(p.remaining(1.0, 1.0) == Approx(1.0));
  CHECK(p.remaining(1.0, 0.0) == Approx(0.0));
}

TEST_CASE("a later leg of the path that passes close by does not count as progress", "[explore][path]") {
  // A loop: out 2 m along x, up, and back past the start 0.4 m above it.
  const core::Waypoint path[] = {{2.0, 0.0}, {2.0, 0.4}, {-1.0, 0.4}};
  core::PathProgress p;
  p.reset(path, 0.0, 0.0);
  // At the start the last leg is 0.4 m away; the robot has not driven the loop yet.
  CHECK(p.remaining(0.0, 0.0) == Approx(2.0 + 0.4 + 3.0));
  CHECK(p.remaining(0.1, 0.05) > 5.0);
  CHECK(p.remaining(0.0, 0.0) == Approx(5.4));
  CHECK(p.remaining(2.0, 0.2) == Approx(3.2));  // on the second leg: it only moves forward
  CHECK(p.remaining(0.0, 0.4) == Approx(1.0));
}

TEST_CASE("a robot following a detour keeps its target, one standing still gives it up, unless held", "[explore][explorer]") {
  // An explored room 0.5 .. 7.5 m x 0.5 .. 5.5 m, split by a wall at x = 3.8 .. 4.2 from the bottom
  // to y = 4 m; the bottom wall of the right half was never seen (a frontier along y = 0.5). The robot
  // at (2, 1) must drive up around the wall's end and down again: along its path the straight-line
  // distance to the target grows for the first metres.
  // held: standing while the controller says it moves the robot for another reason (an escape).
  for (const auto& [moving, held] : {std::pair{true, false}, std::pair{false, false}, std::pair{false, true}}) {
    INFO("moving " << moving << " held " << held);
    core::ExploreParams p;
    p.selection.strategy = core::Strategy::kClosest;
    test_support::ExplorerGrid grid(p, {0.0, 0.0, 0.05, 160, 120});  // 8 m x 6 m
    auto& e = grid.explorer;
    grid.fill(0.1, 0.1, 0.5, 5.9, 1.0);  // left, top and right walls
    grid.fill(0.1, 5.5, 7.9, 5.9, 1.0);
    grid.fill(7.5, 0.1, 7.9, 5.9, 1.0);
    grid.fill(0.1, 0.1, 4.2, 0.5, 1.0);  // the bottom wall's left half only
    grid.fill(0.5, 0.5, 7.5, 5.5, 0.0);
    grid.fill(3.8, 0.1, 4.2, 4.0, 1.0);  // the dividing wall
    hal::LaserScan none;
    const core::Pose2 start{2.0, 1.0, M_PI / 2};
    e->integrate(none, start, {});
    hal::TimeUs t = 0;
    for (int i = 0; i < 10000 && !e->has_target(); ++i) (void)e->step(t += 10'000, start, false, false);
    REQUIRE(e->has_target());
    const core::Waypoint target = e->target();
    REQUIRE(target.x > 4.2);
    REQUIRE(target.y < 2.0);
    // 12 s at 0.25 m/s along the path (3 m: up beside the wall, still short of its end), or standing.
    std::vector<core::Waypoint> route(e->path().begin(), e->path().end());
    core::Pose2 pose = start;
    std::size_t next = 0;
    double farthest = 0.0;
    for (int i = 0; i < 1200; ++i) {
      if (moving && next < route.size()) {
        const double dx = route[next].x - pose.x, dy = route[next].y - pose.y;
        const double d = std::hypot(dx, dy), step = 0.0025;
        if (d <= step) {
          pose.x = route[next].x;
          pose.y = route[next].y;
          ++next;
        } else {
          pose.x += dx / d * step;
          pose.y += dy / d * step;
        }
      }
      farthest = std::max(farthest, std::hypot(target.x - pose.x, target.y - pose.y));
      t += 10'000;
      if (held) e->hold_progress(t);
      (void)e->step(t, pose, false, false);
    }
    if (moving) {
      // The detour took the robot farther from the target than where it started.
      CHECK(farthest > std::hypot(target.x - start.x, target.y - start.y) + 0.3);
      CHECK(e->stats().no_progress_replans == 0);
    } else {
      CHECK(e->stats().no_progress_replans == (held ? 0u : 1u));
    }
  }
}
