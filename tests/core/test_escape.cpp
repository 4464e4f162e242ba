// The escape from an obstacle inside the clearance (core/control/escape.hpp), in closed loop
// with the simulated base and laser, and the explorer's re-plan after it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/control/collision_check.hpp"
#include "core/control/escape.hpp"
#include "core/control/pure_pursuit.hpp"
#include "core/control/velocity_limiter.hpp"
#include "core/explore/explorer.hpp"
#include "sim_hal/robot/diff_drive.hpp"
#include "sim_hal/robot/sim_laser.hpp"
#include "tests/support/box_world.hpp"
#include "tests/support/explorer_grid.hpp"

namespace {

// The office's trap (benchmark: office, scan counting, seed 9, t = 256 s): a 0.2 m wall across
// the map at y = 2.5 .. 2.7 with a 1.2 m door at x = 1.1 .. 2.3; below it the robot at
// (2.205, 2.265) facing 2.55 rad, 0.095 m inside the door's right jamb and 0.235 m below the
// wall: the jamb's corner 0.254 m from its centre, outside its 0.25 m body, and the laser's
// endpoints there (2.5 cm into the wall cells, 1 cm noise) at 0.27-0.32 m, at the edge of the
// collision check's 0.27 m clearance (the office: 0.272-0.32 m at bearings -90 .. -74 degrees).
test_support::BoxWorld door_world() {
  test_support::BoxWorld w(120, 100);  // 6 m x 5 m
  w.box(0, 50, 22, 54).box(46, 50, 120, 54);
  return w;
}
const core::Pose2 kTrap{2.205, 2.265, 2.55};

// The simulated base and laser, stepped at the control rate.
struct Loop {
  const test_support::BoxWorld& world;
  sim::DiffDrive base;
  sim::SimLaser laser;
  hal::LaserScan scan;
  core::VelocityLimiter limiter;
  hal::TimeUs now = 0;

  Loop(const test_support::BoxWorld& w, const core::Pose2& start) : world(w) {
    base.init(w.view(), {}, start);
    REQUIRE(laser.init(w.view(), sim::LaserSpec{}, 7, {}));
    laser.tick(now, base.pose());
    REQUIRE(laser.read(now, scan) == hal::ReadStatus::kOk);
  }
  void drive(const hal::DriveCommand& c, bool halt = false) {
    if (halt) limiter.reset();
    const hal::DriveCommand limited = halt ? hal::DriveCommand{c.stamp, 0.0, 0.0} : limiter.limit(c, 0.01);
    base.set_command(limited.v, limited.w);
    base.step(0.01);
    now += 10'000;
    laser.tick(now, base.pose());
    (void)laser.read(now, scan);
  }
  // Distance from the robot's centre to the nearest wall cell (the simulator's truth).
  double clearance() const {
    const core::Pose2& p = base.pose();
    const core::GridGeometry& g = world.g;
    double best = 1e9;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        if (!world.walls[static_cast<std::size_t>(y) * g.width + x]) continue;
        const double nx = std::clamp(p.x, g.origin_x + x * g.resolution, g.origin_x + (x + 1) * g.resolution);
        const double ny = std::clamp(p.y, g.origin_y + y * g.resolution, g.origin_y + (y + 1) * g.resolution);
        best = std::fmin(best, std::hypot(nx - p.x, ny - p.y));
      }
    return best;
  }
};

// The explorer's map of the door world: everything seen except the far end of the upper room,
// whose frontier the robot must reach through the door.
std::unique_ptr<test_support::ExplorerGrid> door_map() {
  core::ExploreParams p;
  p.selection.strategy = core::Strategy::kClosest;
  auto grid = std::make_unique<test_support::ExplorerGrid>(p, core::GridGeometry{0.0, 0.0, 0.05, 120, 100});
  grid->fill(0.0, 0.0, 6.0, 0.2, 1.0);  // the outer walls
  grid->fill(0.0, 4.8, 6.0, 5.0, 1.0);
  grid->fill(0.0, 0.0, 0.2, 5.0, 1.0);
  grid->fill(5.8, 0.0, 6.0, 5.0, 1.0);
  grid->fill(0.0, 2.5, 1.1, 2.7, 1.0);  // the wall with its door
  grid->fill(2.3, 2.5, 6.0, 2.7, 1.0);
  grid->fill(0.2, 0.2, 5.8, 2.5, 0.0);   // below the wall
  grid->fill(1.1, 2.5, 2.3, 2.7, 0.0);   // the door
  grid->fill(0.2, 2.7, 5.8, 3.6, 0.0);   // the upper room but its top left corner
  grid->fill(2.4, 3.6, 5.8, 4.8, 0.0);
  core::CoverageMap& m = grid->explorer->coverage_for_test();
  for (int y = grid->g.cell_of(0, 3.6).y; y < grid->g.cell_of(0, 4.8).y; ++y)
    for (int x = grid->g.cell_of(0.2, 0).x; x < grid->g.cell_of(2.4, 0).x; ++x) REQUIRE(m.observations({x, y}) == 0);
  return grid;
}

// The explorer's next path from `pose` (a fresh decision).
std::vector<core::Waypoint> plan_from(core::Explorer& e, const core::Pose2& pose, hal::TimeUs& t) {
  hal::LaserScan none;
  e.integrate(none, pose, {});
  for (int i = 0; i < 10000 && !e.take_new_path(); ++i) (void)e.step(t += 10'000, pose, false, false);
  REQUIRE(e.has_target());
  return {e.path().begin(), e.path().end()};
}

// What the controller does with a path (MappingController::explore_command without the escape):
// pure pursuit behind the collision check, turning on the spot to face the path when the arc is
// blocked. Returns false when it stops blocked while facing its path, true at the path's end.
bool follow(Loop& loop, core::PurePursuit& pursuit, const core::CollisionParams& collision) {
  for (int i = 0; i < 6000 && !pursuit.done(); ++i) {
    pursuit.advance(loop.base.pose());
    if (pursuit.done()) break;
    const hal::DriveCommand wanted = loop.limiter.limit(pursuit.command(loop.base.pose(), loop.now), 0.01);
    if (!core::check_collision(loop.scan, {}, wanted, collision).blocked) {
      loop.drive(wanted);
      continue;
    }
    if (std::abs(pursuit.heading_error(loop.base.pose())) <= 0.1) return false;
    loop.limiter.reset();
    loop.drive(pursuit.turn_command(loop.base.pose(), loop.now));
  }
  return pursuit.done();
}

}  // namespace

TEST_CASE("a robot with a door jamb inside its clearance escapes, and then drives through the door", "[control][escape]") {
  const test_support::BoxWorld world = door_world();
  Loop loop(world, kTrap);
  const core::CollisionParams collision;
  auto grid = door_map();
  hal::TimeUs t = 0;

  // Without the escape: a path that leaves the trap through the door as the office's did (its
  // first vertex up and to the left beyond the door, 144 degrees from the robot here, 142 there;
  // the robot facing it, the jamb's corner at its right and slightly ahead) stops the robot while
  // it faces its path, and a new plan from the same pose leaves from there again: in the office
  // all 24 targets' paths.
  // (On this map the planner's own path from the trap first steps to a vertex below the robot;
  // the office's, on the map that robot had built, went straight for the door.)
  const std::vector<core::Waypoint> trapped = {{1.4, 2.85}, {1.4, 3.6}};
  (void)plan_from(*grid->explorer, loop.base.pose(), t);
  REQUIRE(grid->explorer->target().y > 3.0);  // the frontier of the upper room's unseen corner
  {
    Loop again(world, kTrap);
    core::PurePursuit pursuit;
    pursuit.set_path(trapped, again.base.pose());
    REQUIRE(std::abs(pursuit.heading_error(again.base.pose())) < 0.1);  // facing it
    CHECK_FALSE(follow(again, pursuit, collision));
    CHECK(again.base.collisions() == 0);
    CHECK(std::hypot(again.base.pose().x - kTrap.x, again.base.pose().y - kTrap.y) < 0.05);
  }

  // The escape: out of the clearance without touching anything.
  core::Escape escape;
  const core::EscapeParams params;
  escape.set_params(params, collision);
  const double start_clearance = loop.clearance();
  REQUIRE(start_clearance < collision.robot_radius + collision.margin);
  REQUIRE(escape.start(loop.now, loop.base.pose(), loop.scan, {}));
  core::EscapeOutput out;
  double least = start_clearance;
  bool turned = false;
  for (int i = 0; i < 3000; ++i) {
    out = escape.step(loop.now, loop.base.pose(), loop.scan, {});
    if (out.status != core::EscapeStatus::kRunning) break;
    if (out.command.v == 0.0 && std::abs(out.command.w) > 0.0) turned = true;
    CHECK(out.command.v >= 0.0);  // never backwards into what the laser cannot see
    loop.drive(out.command, out.halt);
    least = std::fmin(least, loop.clearance());
  }
  REQUIRE(out.status == core::EscapeStatus::kSucceeded);
  CHECK(turned);
  CHECK(loop.base.collisions() == 0);
  CHECK(least >= start_clearance - 0.005);  // it never came nearer to any wall than it started
  // Clear of every wall by the planner's clearance and a planning cell (cell-centred distances).
  CHECK(loop.clearance() >= params.clear_distance - 0.03);
  CHECK(std::hypot(loop.base.pose().x - kTrap.x, loop.base.pose().y - kTrap.y) <= params.max_distance + 0.02);
  CHECK(escape.stats().succeeded == 1);

  // Re-planned from where it now stands, the path leads through the door to the target.
  grid->explorer->replan();
  const std::vector<core::Waypoint> freed = plan_from(*grid->explorer, loop.base.pose(), t);
  CHECK(grid->explorer->stats().escape_replans == 1);
  CHECK(grid->explorer->stats().blocked_replans == 0);
  core::PurePursuit pursuit;
  pursuit.set_path(freed, loop.base.pose());
  CHECK(follow(loop, pursuit, collision));
  CHECK(loop.base.collisions() == 0);
  CHECK(loop.base.pose().y > 2.7);  // through the door
}

TEST_CASE("an escape that finds its best heading closed after turning tries the next one", "[control][escape]") {
  // A pocket 0.7 m deep: the robot 0.26 m below its top wall, facing it; behind, out of the
  // laser's view, the bottom wall 0.44 m away. The heading away from the top wall is straight
  // down; turned that way the laser sees the bottom wall too near to drive, so the robot turns
  // again, along the pocket.
  test_support::BoxWorld world(120, 60);
  world.box(0, 0, 120, 20).box(0, 34, 120, 60);  // free y = 1.0 .. 1.7
  const core::Pose2 start{3.0, 1.44, 1.5708};
  Loop loop(world, start);
  core::Escape escape;
  const core::CollisionParams collision;
  escape.set_params({}, collision);
  const double start_clearance = loop.clearance();
  REQUIRE(escape.start(loop.now, loop.base.pose(), loop.scan, {}));
  core::EscapeOutput out;
  double least = start_clearance;
  std::vector<double> headings;
  for (int i = 0; i < 3000; ++i) {
    out = escape.step(loop.now, loop.base.pose(), loop.scan, {});
    if (out.status != core::EscapeStatus::kRunning) break;
    if (headings.empty() || headings.back() != escape.heading()) headings.push_back(escape.heading());
    loop.drive(out.command, out.halt);
    least = std::fmin(least, loop.clearance());
  }
  INFO("final pose " << loop.base.pose().x << ", " << loop.base.pose().y << ", " << loop.base.pose().theta);
  CHECK(headings.size() >= 2);  // the first heading did not do
  CHECK(loop.base.collisions() == 0);
  CHECK(least >= start_clearance - 0.005);
  // There is no pose 0.45 m from both walls; whatever the robot gained, it lost nothing.
  CHECK(out.status != core::EscapeStatus::kRunning);
}

TEST_CASE("escapes are bounded: none without an obstacle inside the trigger distance, at most three near one place", "[control][escape]") {
  const test_support::BoxWorld world = door_world();
  core::Escape escape;
  escape.set_params({}, {});
  SECTION("a robot 1 m from every wall has nothing to escape from") {
    Loop loop(world, {3.0, 1.2, 0.0});
    CHECK_FALSE(escape.start(loop.now, loop.base.pose(), loop.scan, {}));
    CHECK(escape.stats().attempts == 0);
  }
  SECTION("three attempts near one place, then refused until the robot has been 1 m away") {
    Loop loop(world, kTrap);
    for (int k = 0; k < 3; ++k) {
      REQUIRE(escape.start(loop.now, kTrap, loop.scan, {}));
      escape.cancel();
    }
    CHECK_FALSE(escape.start(loop.now, kTrap, loop.scan, {}));
    CHECK(escape.stats().refused == 1);
    escape.note_pose({kTrap.x - 0.5, kTrap.y - 0.5, 0.0});  // 0.7 m away: still near
    CHECK_FALSE(escape.start(loop.now, kTrap, loop.scan, {}));
    escape.note_pose({kTrap.x, kTrap.y - 1.1, 0.0});
    CHECK(escape.start(loop.now, kTrap, loop.scan, {}));
    CHECK(escape.stats().attempts == 4);
  }
  SECTION("an attempt that runs over its time fails, the robot standing") {
    Loop loop(world, kTrap);
    REQUIRE(escape.start(loop.now, loop.base.pose(), loop.scan, {}));
    // The scan never refreshes (a stalled laser): the robot waits for one taken standing still.
    const hal::LaserScan stale = loop.scan;
    core::EscapeOutput out;
    for (hal::TimeUs t = 0; t <= core::EscapeParams{}.timeout + 20'000; t += 10'000) {
      out = escape.step(t, loop.base.pose(), stale, {});
      if (out.status != core::EscapeStatus::kRunning) break;
      CHECK(out.command.v == 0.0);
      CHECK(out.command.w == 0.0);
    }
    CHECK(out.status == core::EscapeStatus::kFailed);
    CHECK(out.command.v == 0.0);
    CHECK_FALSE(escape.active());
  }
}

TEST_CASE("the remembered-points check blocks only motion towards a point inside the clearance", "[control][collision]") {
  const core::CollisionParams p;
  const std::vector<core::Waypoint> behind = {{-0.2, 0.0}};  // 0.2 m behind a robot at the origin facing +x
  const core::Pose2 origin{0.0, 0.0, 0.0};
  CHECK_FALSE(core::check_collision(behind, origin, {0, 0.15, 0.0}, p).blocked);
  CHECK(core::check_collision(behind, origin, {0, -0.15, 0.0}, p).blocked);
  // The same point seen from a robot turned about: now ahead.
  CHECK(core::check_collision(behind, {0.0, 0.0, 3.14159}, {0, 0.15, 0.0}, p).blocked);
  const std::vector<core::Waypoint> far = {{1.0, 0.0}};
  CHECK_FALSE(core::check_collision(far, origin, {0, 0.15, 0.0}, p).blocked);
}
