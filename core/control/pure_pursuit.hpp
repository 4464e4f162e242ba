#pragma once
// Pure-pursuit path follower for the differential drive (Coulter 1992), steering along the arc
// that meets the path one look-ahead distance ahead. The look-ahead point never passes the end
// of the current segment: the planner's path is a polyline whose straight segments are known to
// be free for the robot's centre, and cutting a corner would leave them. Where the path turns
// more than `rotate_in_place`, the robot slows down into the corner and turns on the spot.
//
// The follower only shapes the wanted velocity; VelocityLimiter applies speed and acceleration
// limits and SafetyGate the stops, so every planner shares one safety path.
#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>

#include "core/control/waypoint_follower.hpp"
#include "core/math/pose2.hpp"
#include "hal/drive.hpp"

namespace core {

struct PursuitParams {
  double lookahead = 0.4;                          // m
  double corner_radius = 0.1;                      // m; an intermediate vertex counts as passed inside it
  double goal_radius = 0.2;                        // m; the path is done inside it of the last point
  double rotate_in_place = std::numbers::pi / 4.0; // rad; larger heading errors turn on the spot
  double turn_gain = 1.5;                          // (rad/s) per rad while turning on the spot
  double cruise_v = 0.5;                           // m/s
  double approach_distance = 0.6;                  // m; slow down inside it of the goal or a sharp turn
  double min_v = 0.08;                             // m/s; the approach never crawls slower
};

class PurePursuit {
 public:
  void set_params(const PursuitParams& p) { params_ = p; }
  // The path starts where the robot stands now: the first segment runs from `from` to path[0].
  void set_path(std::span<const Waypoint> path, const Pose2& from) {
    path_ = path;
    origin_ = {from.x, from.y};
    segment_ = 0;
    done_ = path.empty();
  }
  void clear() {
    path_ = {};
    done_ = true;
  }

  // Moves past the vertices the robot has reached and detects the goal.
  void advance(const Pose2& pose) {
    while (!done_) {
      const bool last = segment_ + 1 == path_.size();
      const Waypoint& end = path_[segment_];
      const double d = std::hypot(end.x - pose.x, end.y - pose.y);
      if (last) {
        if (d < params_.goal_radius) done_ = true;
        return;
      }
      if (d >= params_.corner_radius && projection(pose, start_of(segment_), end) < 1.0) return;
      ++segment_;
    }
  }

  hal::DriveCommand command(const Pose2& pose, hal::TimeUs now) const {
    if (done_) return {now, 0.0, 0.0};
    const Waypoint& b = path_[segment_];
    const Waypoint target = lookahead_point(pose);
    const double dx = target.x - pose.x;
    const double dy = target.y - pose.y;
    const double error = normalize_angle(std::atan2(dy, dx) - pose.theta);
    if (std::abs(error) > params_.rotate_in_place) return {now, 0.0, params_.turn_gain * error};
    // Slow into the goal and into corners the robot must turn on the spot.
    const double to_end = std::hypot(b.x - pose.x, b.y - pose.y);
    double scale = 1.0;
    if (segment_ + 1 == path_.size() || sharp_turn_after(segment_)) {
      scale = std::fmax(params_.min_v / params_.cruise_v, std::fmin(1.0, to_end / params_.approach_distance));
    }
    const double v = params_.cruise_v * scale;
    // Curvature of the arc through the look-ahead point: kappa = 2 sin(error) / distance.
    const double distance = std::fmax(std::hypot(dx, dy), 1e-3);
    const double kappa = 2.0 * std::sin(error) / distance;
    return {now, v * std::cos(error), v * kappa};
  }

  // Heading error towards the look-ahead point (0 when done).
  double heading_error(const Pose2& pose) const {
    if (done_) return 0.0;
    const Waypoint target = lookahead_point(pose);
    return normalize_angle(std::atan2(target.y - pose.y, target.x - pose.x) - pose.theta);
  }
  // Turning on the spot towards the look-ahead point: what the robot can still do when the arc
  // towards the path is blocked (a round robot sweeps no new area turning).
  hal::DriveCommand turn_command(const Pose2& pose, hal::TimeUs now) const {
    return {now, 0.0, params_.turn_gain * heading_error(pose)};
  }

  bool done() const { return done_; }
  std::size_t size() const { return path_.size(); }
  std::size_t segment() const { return segment_; }

 private:
  Waypoint lookahead_point(const Pose2& pose) const {
    const Waypoint a = start_of(segment_);
    const Waypoint& b = path_[segment_];
    const double t = projection(pose, a, b);
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const double ahead = len > 0.0 ? std::fmin(1.0, t + params_.lookahead / len) : 1.0;
    return {a.x + ahead * (b.x - a.x), a.y + ahead * (b.y - a.y)};
  }
  Waypoint start_of(std::size_t i) const { return i == 0 ? origin_ : path_[i - 1]; }
  bool sharp_turn_after(std::size_t i) const {
    if (i + 1 >= path_.size()) return false;
    const Waypoint a = start_of(i);
    const Waypoint& b = path_[i];
    const Waypoint& c = path_[i + 1];
    const double turn = normalize_angle(std::atan2(c.y - b.y, c.x - b.x) - std::atan2(b.y - a.y, b.x - a.x));
    return std::abs(turn) > params_.rotate_in_place;
  }
  static double projection(const Pose2& p, const Waypoint& a, const Waypoint& b) {
    const double ex = b.x - a.x, ey = b.y - a.y;
    const double len2 = ex * ex + ey * ey;
    if (len2 <= 0.0) return 1.0;
    const double t = ((p.x - a.x) * ex + (p.y - a.y) * ey) / len2;
    return t < 0.0 ? 0.0 : t;
  }

  std::span<const Waypoint> path_{};
  Waypoint origin_{};
  std::size_t segment_ = 0;
  bool done_ = true;
  PursuitParams params_{};
};

}  // namespace core
