// Pure pursuit and the scan-based collision check, on hand-made paths and scans.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/control/collision_check.hpp"
#include "core/control/pure_pursuit.hpp"

namespace {
// A 360-beam scan that sees nothing, except beams whose direction lies within `half_width` of
// `bearing`, which see an obstacle at `range`.
hal::LaserScan scan_with_obstacle(double bearing, double half_width, double range) {
  hal::LaserScan s;
  s.beam_count = 360;
  s.angle_min = static_cast<float>(-std::numbers::pi);
  s.angle_increment = static_cast<float>(2.0 * std::numbers::pi / 360.0);
  s.range_min = 0.05f;
  s.range_max = 30.0f;
  for (int i = 0; i < 360; ++i) {
    const double a = s.angle_min + static_cast<double>(i) * s.angle_increment;
    const bool hit = std::abs(core::normalize_angle(a - bearing)) <= half_width;
    s.ranges[static_cast<std::size_t>(i)] = hit ? static_cast<float>(range) : 30.0f;
    s.valid[static_cast<std::size_t>(i)] = 1;
  }
  return s;
}
}  // namespace

TEST_CASE("pure pursuit drives a straight path forward and stops at its end", "[control][pursuit]") {
  core::PurePursuit pp;
  const std::vector<core::Waypoint> path = {{1.0, 0.0}, {3.0, 0.0}};
  pp.set_path(path, {0.0, 0.0, 0.0});
  core::Pose2 pose{0.0, 0.0, 0.0};
  const hal::DriveCommand c = pp.command(pose, 0);
  CHECK(c.v > 0.3);
  CHECK(std::abs(c.w) < 1e-9);
  // Simulate the unicycle until done.
  for (int i = 0; i < 2000 && !pp.done(); ++i) {
    pp.advance(pose);
    const hal::DriveCommand k = pp.command(pose, 0);
    pose.x += k.v * std::cos(pose.theta) * 0.01;
    pose.y += k.v * std::sin(pose.theta) * 0.01;
    pose.theta += k.w * 0.01;
  }
  CHECK(pp.done());
  CHECK(std::hypot(pose.x - 3.0, pose.y) < 0.25);
  CHECK(pp.command(pose, 0).v == 0.0);
}

TEST_CASE("pure pursuit turns on the spot when the path lies behind", "[control][pursuit]") {
  core::PurePursuit pp;
  const std::vector<core::Waypoint> path = {{-2.0, 0.1}};
  pp.set_path(path, {0.0, 0.0, 0.0});
  const hal::DriveCommand c = pp.command({0.0, 0.0, 0.0}, 0);
  CHECK(c.v == 0.0);
  CHECK(std::abs(c.w) > 0.5);
}

TEST_CASE("pure pursuit follows an L-shaped path around its corner", "[control][pursuit]") {
  core::PurePursuit pp;
  const std::vector<core::Waypoint> path = {{2.0, 0.0}, {2.0, 2.0}};
  pp.set_path(path, {0.0, 0.0, 0.0});
  core::Pose2 pose{0.0, 0.0, 0.0};
  double worst = 0.0;
  for (int i = 0; i < 4000 && !pp.done(); ++i) {
    pp.advance(pose);
    const hal::DriveCommand k = pp.command(pose, 0);
    pose.x += k.v * std::cos(pose.theta) * 0.01;
    pose.y += k.v * std::sin(pose.theta) * 0.01;
    pose.theta += k.w * 0.01;
    // Distance from the polyline: the robot never strays far from it.
    const double d = pose.y < 0.0 || pose.x < 2.0 ? std::fmin(std::abs(pose.y) + (pose.x > 2.0 ? pose.x - 2.0 : 0.0),
                                                              std::abs(pose.x - 2.0) + std::fmax(0.0, -pose.y))
                                                  : std::abs(pose.x - 2.0);
    worst = std::fmax(worst, d);
  }
  CHECK(pp.done());
  CHECK(worst < 0.3);
}

TEST_CASE("the collision check blocks an obstacle ahead and nothing else", "[control][collision]") {
  core::CollisionParams p;  // radius 0.25 + 0.05, horizon 1 s
  const core::Pose2 mount{};
  SECTION("a wall 0.5 m ahead blocks driving at 0.5 m/s, not driving away or turning") {
    const hal::LaserScan s = scan_with_obstacle(0.0, 0.3, 0.5);
    const core::CollisionResult ahead = core::check_collision(s, mount, {0, 0.5, 0.0}, p);
    CHECK(ahead.blocked);
    CHECK(ahead.free_distance == Approx(0.2).margin(0.06));  // 0.5 - 0.3 clearance
    CHECK_FALSE(core::check_collision(s, mount, {0, -0.2, 0.0}, p).blocked);
    CHECK_FALSE(core::check_collision(s, mount, {0, 0.0, 1.0}, p).blocked);
  }
  SECTION("a wall 2 m ahead is outside a 1 s horizon at 0.5 m/s") {
    CHECK_FALSE(core::check_collision(scan_with_obstacle(0.0, 0.3, 2.0), mount, {0, 0.5, 0.0}, p).blocked);
  }
  SECTION("an obstacle beside the robot inside the safety disc does not block moving along it") {
    const hal::LaserScan s = scan_with_obstacle(std::numbers::pi / 2.0, 0.05, 0.28);
    CHECK_FALSE(core::check_collision(s, mount, {0, 0.5, 0.0}, p).blocked);
  }
  SECTION("an arc that curves into an obstacle is blocked; the straight line past it is not") {
    const hal::LaserScan s = scan_with_obstacle(std::numbers::pi / 4.0, 0.05, 0.6);  // front left
    CHECK(core::check_collision(s, mount, {0, 0.5, 0.8}, p).blocked);
    CHECK_FALSE(core::check_collision(s, mount, {0, 0.5, -0.8}, p).blocked);
  }
  SECTION("invalid, NaN and max-range beams carry no obstacle") {
    hal::LaserScan s = scan_with_obstacle(0.0, 0.3, 0.5);
    for (std::size_t i = 0; i < s.beam_count; ++i) {
      if (s.ranges[i] < 1.0f) s.valid[i] = 0;
    }
    s.ranges[180] = std::numeric_limits<float>::quiet_NaN();
    s.valid[180] = 1;
    CHECK_FALSE(core::check_collision(s, mount, {0, 0.5, 0.0}, p).blocked);
  }
}
