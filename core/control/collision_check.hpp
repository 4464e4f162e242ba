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
};

// `laser_mount`: the laser's pose in the robot frame. Beams flagged invalid or non-finite and
// max-range readings (nothing seen) carry no obstacle.
inline CollisionResult check_collision(const hal::LaserScan& scan, const Pose2& laser_mount,
                                       const hal::DriveCommand& command, const CollisionParams& p) {
  CollisionResult result;
  const double v = command.v;
  if (!(std::abs(v) > 1e-3)) return result;  // turning on the spot sweeps no new area (round robot)
  const double stopping = v * v / (2.0 * p.max_decel);
  const double length = std::fmax(std::abs(v) * p.horizon, stopping) + p.step;
  const int steps = static_cast<int>(std::ceil(length / p.step));
  const double clearance = p.robot_radius + p.margin;
  const double reach = length + clearance;
  const double curvature = command.w / v;  // the arc is fixed by the ratio of w to v
  const double direction = v > 0 ? 1.0 : -1.0;
  result.free_distance = length;
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = scan.ranges[i];
    if (!scan.valid[i] || !std::isfinite(r) || r < scan.range_min || r >= scan.range_max) continue;
    const double a = laser_mount.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const double px = laser_mount.x + r * std::cos(a);
    const double py = laser_mount.y + r * std::sin(a);
    const double d0 = std::hypot(px, py);
    if (d0 > reach) continue;
    // Poses along the arc in the robot frame, from s = step on.
    for (int k = 1; k <= steps; ++k) {
      const double s = direction * k * p.step;
      double x, y;
      if (std::abs(curvature) < 1e-6) {
        x = s;
        y = 0.0;
      } else {
        const double th = s * curvature;
        x = std::sin(th) / curvature;
        y = (1.0 - std::cos(th)) / curvature;
      }
      const double d = std::hypot(px - x, py - y);
      if (d < clearance && d < d0) {
        const double travelled = (k - 1) * p.step;
        if (!result.blocked || travelled < result.free_distance) result.free_distance = travelled;
        result.blocked = true;
        break;
      }
    }
  }
  return result;
}

}  // namespace core
