#pragma once
// Drives a differential-drive robot through a list of waypoints: rotate in place while the
// heading error is large, otherwise drive forward with a proportional heading correction and
// slow down on the approach. A scripted tour for mapping with known poses; the exploration
// planner will hand it paths instead.
#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>

#include "core/math/pose2.hpp"
#include "hal/drive.hpp"

namespace core {

struct Waypoint {
  double x = 0.0;
  double y = 0.0;
};

struct FollowerParams {
  double reach_radius = 0.25;                        // m; a waypoint counts as reached inside it
  double rotate_in_place = std::numbers::pi / 4.0;   // rad; larger heading errors turn on the spot
  double heading_gain = 1.5;                         // (rad/s) per rad
  double cruise_v = 0.6;                             // m/s
  double approach_distance = 0.8;                    // m; slow down inside it
  // us the robot may stand blocked by the collision check, with no escape left to try, before
  // the tour gives the waypoint up and goes on to the next: a waypoint still blocked after the
  // escapes cannot be reached on a straight leg from here (a door jamb seen through a pose
  // estimate a decimetre off), and standing in front of it for the rest of the run maps nothing.
  hal::TimeUs give_up_after = 30'000'000;
};

class WaypointFollower {
 public:
  void set_route(std::span<const Waypoint> route) {
    route_ = route;
    next_ = 0;
    skipped_ = 0;
  }
  void set_params(const FollowerParams& p) { params_ = p; }

  // Planning rate: moves past every waypoint the robot has reached.
  void advance(const Pose2& pose) {
    while (next_ < route_.size() && distance_to(pose, route_[next_]) < params_.reach_radius) ++next_;
  }

  // Control rate: the wanted velocity towards the current waypoint (zero when the route is done).
  hal::DriveCommand command(const Pose2& pose, hal::TimeUs now) const {
    if (done()) return {now, 0.0, 0.0};
    const Waypoint& goal = route_[next_];
    const double bearing = std::atan2(goal.y - pose.y, goal.x - pose.x);
    const double error = normalize_angle(bearing - pose.theta);
    const double w = params_.heading_gain * error;
    if (std::abs(error) > params_.rotate_in_place) return {now, 0.0, w};
    // Slow for the last waypoint only: intermediate ones are passed at cruise speed.
    const bool last = next_ + 1 == route_.size();
    const double d = distance_to(pose, goal);
    const double scale = last ? std::fmin(1.0, d / params_.approach_distance) : 1.0;
    return {now, params_.cruise_v * scale * std::cos(error), w};
  }

  // Gives up the current waypoint (counted in skipped()).
  void skip() {
    if (done()) return;
    ++next_;
    ++skipped_;
  }

  bool done() const { return next_ >= route_.size(); }
  std::size_t skipped() const { return skipped_; }
  std::size_t next_index() const { return next_; }
  std::size_t size() const { return route_.size(); }

 private:
  static double distance_to(const Pose2& p, const Waypoint& w) { return std::hypot(w.x - p.x, w.y - p.y); }
  std::span<const Waypoint> route_{};
  std::size_t next_ = 0;
  std::size_t skipped_ = 0;
  FollowerParams params_{};
};

}  // namespace core
