#pragma once
// Short-horizon collision check against the latest scan: before a command is sent, the robot's
// disc is swept along the arc the command would drive for the next `horizon` seconds (at least
// the stopping distance), and every scan endpoint inside the swept area blocks the command.
//
// The check works on the raw scan, not on the map, so it also sees what the map does not hold
// yet (a person, a door that closed, an error in the estimated pose). Endpoints already inside
// the safety disc block only a motion that brings them closer, so a robot that ended up near a
// wall can still turn away from it.
#include <cmath>
#include <cstddef>
#include <span>

#include "core/control/waypoint_follower.hpp"
#include "core/math/pose2.hpp"
#include "hal/drive.hpp"
#include "hal/laser.hpp"

namespace core {

struct CollisionParams {
  double robot_radius = 0.25;  // m
  double margin = 0.02;        // m of clearance on top of the radius (the planner keeps more)
  double horizon = 1.0;        // s of motion checked ahead
  double max_decel = 0.5;      // m/s^2; the stopping distance v^2 / (2 a) is always checked
  double step = 0.05;          // m between checked poses along the arc
};

struct CollisionResult {
  bool blocked = false;
  double free_distance = 0.0;  // m along the arc before the first blocking pose

  // An obstacle point blocks after `travelled` m (negative: it does not block).
  void add(double travelled) {
    if (travelled < 0.0) return;
    if (!blocked || travelled < free_distance) free_distance = travelled;
    blocked = true;
  }
};

// Beam i's endpoint as an obstacle point, in the frame `sensor` is given in (the laser mount: the
// robot frame; the mount composed with the robot's pose: the map frame). False for a beam that
// carries no obstacle: flagged invalid, non-finite, closer than range_min, or a max-range reading
// (nothing seen).
inline bool obstacle_point(const hal::LaserScan& scan, std::size_t i, const Pose2& sensor, double& x, double& y) {
  const double r = scan.ranges[i];
  if (!scan.valid[i] || !std::isfinite(r) || r < scan.range_min || r >= scan.range_max) return false;
  const double a = sensor.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
  x = sensor.x + r * std::cos(a);
  y = sensor.y + r * std::sin(a);
  return true;
}

// The arc a command sweeps and the test of one obstacle point against it, shared by the scan
// check and the check of remembered points below.
class ArcSweep {
 public:
  ArcSweep(const hal::DriveCommand& command, const CollisionParams& p) : p_(p) {
    const double v = command.v;
    moving_ = std::abs(v) > 1e-3;  // turning on the spot sweeps no new area (round robot)
    if (!moving_) return;
    const double stopping = v * v / (2.0 * p.max_decel);
    length_ = std::fmax(std::abs(v) * p.horizon, stopping) + p.step;
    steps_ = static_cast<int>(std::ceil(length_ / p.step));
    clearance_ = p.robot_radius + p.margin;
    reach_ = length_ + clearance_;
    curvature_ = command.w / v;  // the arc is fixed by the ratio of w to v
    direction_ = v > 0 ? 1.0 : -1.0;
  }
  bool moving() const { return moving_; }
  double length() const { return length_; }

  // An obstacle point at (px, py) in the robot frame: the distance travelled before it blocks,
  // or a negative value when it does not.
  double blocking_distance(double px, double py) const {
    const double d0 = std::hypot(px, py);
    if (d0 > reach_) return -1.0;
    // Poses along the arc in the robot frame, from s = step on.
    for (int k = 1; k <= steps_; ++k) {
      const double s = direction_ * k * p_.step;
      double x, y;
      if (std::abs(curvature_) < 1e-6) {
        x = s;
        y = 0.0;
      } else {
        const double th = s * curvature_;
        x = std::sin(th) / curvature_;
        y = (1.0 - std::cos(th)) / curvature_;
      }
      const double d = std::hypot(px - x, py - y);
      if (d < clearance_ && d < d0) return (k - 1) * p_.step;
    }
    return -1.0;
  }

 private:
  CollisionParams p_;
  bool moving_ = false;
  double length_ = 0.0;
  int steps_ = 0;
  double clearance_ = 0.0;
  double reach_ = 0.0;
  double curvature_ = 0.0;
  double direction_ = 1.0;
};

// `laser_mount`: the laser's pose in the robot frame; obstacles as obstacle_point() gives them.
inline CollisionResult check_collision(const hal::LaserScan& scan, const Pose2& laser_mount,
                                       const hal::DriveCommand& command, const CollisionParams& p) {
  CollisionResult result;
  const ArcSweep sweep(command, p);
  if (!sweep.moving()) return result;
  result.free_distance = sweep.length();
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    double px = 0.0, py = 0.0;
    if (obstacle_point(scan, i, laser_mount, px, py)) result.add(sweep.blocking_distance(px, py));
  }
  return result;
}

// The same check against obstacle points in the map frame, seen earlier (the laser covers only
// the front, so a robot that turned away from an obstacle no longer sees it), at `pose`.
inline CollisionResult check_collision(std::span<const Waypoint> points, const Pose2& pose,
                                       const hal::DriveCommand& command, const CollisionParams& p) {
  CollisionResult result;
  const ArcSweep sweep(command, p);
  if (!sweep.moving()) return result;
  result.free_distance = sweep.length();
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  for (const Waypoint& q : points) {
    const double dx = q.x - pose.x, dy = q.y - pose.y;
    result.add(sweep.blocking_distance(c * dx + s * dy, -s * dx + c * dy));
  }
  return result;
}

}  // namespace core
