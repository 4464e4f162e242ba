#include "core/control/escape.hpp"

#include <cmath>
#include <numbers>

namespace core {

void Escape::note_pose(const Pose2& pose) {
  if (attempts_ > 0 && std::hypot(pose.x - anchor_.x, pose.y - anchor_.y) > params_.reset_distance) attempts_ = 0;
}

bool Escape::start(hal::TimeUs now, const Pose2& pose, const hal::LaserScan& scan, const Pose2& laser_mount) {
  if (!is_finite(pose)) return false;
  // The nearest endpoint of the scan, from the robot's centre.
  double nearest = 1e9;
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    double px = 0.0, py = 0.0;
    if (obstacle_point(scan, i, laser_mount, px, py)) nearest = std::fmin(nearest, std::hypot(px, py));
  }
  if (!(nearest < params_.trigger_distance)) return false;
  if (attempts_ >= params_.max_attempts) {
    ++stats_.refused;
    return false;
  }
  ++attempts_;
  ++stats_.attempts;
  anchor_ = {pose.x, pose.y};
  points_.clear();
  tried_ = 0;
  tries_ = 0;
  heading_ = pose.theta;
  started_ = now;
  still_since_ = now;
  last_scan_ = -1;
  phase_ = Phase::kLook;
  return true;
}

void Escape::remember(const hal::LaserScan& scan, const Pose2& pose, const Pose2& laser_mount) {
  if (scan.stamp == last_scan_) return;
  last_scan_ = scan.stamp;
  const double keep = params_.clear_distance + params_.max_distance;
  const Pose2 sensor = compose(pose, laser_mount);
  // Squared distances from the robot of the points held, and the farthest of them, so that a
  // full store costs one pass of comparisons per replaced point and no square roots (at most
  // beams x kMaxPoints comparisons per scan). Which point is replaced is the same as finding the
  // farthest by distance each time: the first of the farthest.
  double d2[kMaxPoints];
  std::size_t far = 0;
  for (std::size_t k = 0; k < points_.size(); ++k) {
    const double dx = points_[k].x - pose.x, dy = points_[k].y - pose.y;
    d2[k] = dx * dx + dy * dy;
    if (d2[k] > d2[far]) far = k;
  }
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    Waypoint p{};
    if (!obstacle_point(scan, i, sensor, p.x, p.y)) continue;
    const double dx = p.x - pose.x, dy = p.y - pose.y;
    const double d = dx * dx + dy * dy;
    if (d > keep * keep) continue;
    const std::size_t at = points_.size();
    if (points_.push_back(p)) {
      d2[at] = d;
      if (d > d2[far]) far = at;
      continue;
    }
    // Full: the point replaces the farthest one, if it is nearer.
    ++stats_.points_dropped;
    if (d >= d2[far]) continue;
    points_[far] = p;
    d2[far] = d;
    far = 0;
    for (std::size_t k = 1; k < points_.size(); ++k) {
      if (d2[k] > d2[far]) far = k;
    }
  }
}

double Escape::nearest_point(const Pose2& pose) const {
  double nearest = 1e9;
  for (const Waypoint& p : points_) nearest = std::fmin(nearest, std::hypot(p.x - pose.x, p.y - pose.y));
  return nearest;
}

bool Escape::choose_heading(const Pose2& pose) {
  if (tries_ >= kMaxTries) return false;
  const double clearance = collision_.robot_radius + collision_.margin;
  // Headings that reach clear_distance plus a margin are equally good: then the smaller turn
  // wins, and the robot does not turn about for a few centimetres more.
  const double enough = params_.clear_distance + 0.1;
  int best = -1;
  long best_score = 0;
  double best_turn = 0.0;
  for (int k = 0; k < kHeadings; ++k) {
    if (tried_ & (1u << k)) continue;
    const double h = k * (2.0 * std::numbers::pi / kHeadings);
    const double ux = std::cos(h), uy = std::sin(h);
    // How far the robot can drive straight along h before a remembered point blocks it (the
    // collision check's rule: a point inside the clearance blocks only a motion towards it).
    double free = params_.max_distance;
    for (const Waypoint& p : points_) {
      const double qx = p.x - pose.x, qy = p.y - pose.y;
      const double along = ux * qx + uy * qy;
      if (along <= 0.0) continue;  // behind the motion: only gets farther
      const double d0 = std::hypot(qx, qy);
      if (d0 < clearance) {
        free = 0.0;
        break;
      }
      const double side2 = d0 * d0 - along * along;
      if (side2 < clearance * clearance) free = std::fmin(free, std::fmax(0.0, along - std::sqrt(clearance * clearance - side2)));
    }
    if (free < params_.min_distance) continue;
    // The distance to the nearest remembered point at the end of that drive.
    double reached = 1e9;
    for (const Waypoint& p : points_) reached = std::fmin(reached, std::hypot(p.x - pose.x - free * ux, p.y - pose.y - free * uy));
    const long score = std::lround(std::fmin(reached, enough) * 100.0);  // cm: near-ties go to the smaller turn
    const double turn = std::abs(normalize_angle(h - pose.theta));
    if (best < 0 || score > best_score || (score == best_score && turn < best_turn)) {
      best = k;
      best_score = score;
      best_turn = turn;
    }
  }
  if (best < 0) return false;
  tried_ |= 1u << best;
  ++tries_;
  heading_ = best * (2.0 * std::numbers::pi / kHeadings);
  heading_open_ = true;
  return true;
}

hal::DriveCommand Escape::drive_command(hal::TimeUs now, const Pose2& pose) const {
  return {now, params_.speed, params_.turn_gain * normalize_angle(heading_ - pose.theta)};
}

bool Escape::blocked(const hal::LaserScan& scan, const Pose2& laser_mount, const Pose2& pose,
                     const hal::DriveCommand& command) const {
  return check_collision(scan, laser_mount, command, collision_).blocked ||
         check_collision(points_.span(), pose, command, collision_).blocked;
}

EscapeOutput Escape::finish(EscapeStatus status, hal::TimeUs now) {
  phase_ = Phase::kIdle;
  if (status == EscapeStatus::kSucceeded) ++stats_.succeeded;
  else ++stats_.failed;
  return {status, {now, 0.0, 0.0}, true};
}

EscapeOutput Escape::step(hal::TimeUs now, const Pose2& pose, const hal::LaserScan& scan, const Pose2& laser_mount) {
  if (phase_ == Phase::kIdle) return {EscapeStatus::kIdle, {now, 0.0, 0.0}, false};
  if (now - started_ > params_.timeout || !is_finite(pose)) return finish(EscapeStatus::kFailed, now);
  const EscapeOutput still{EscapeStatus::kRunning, {now, 0.0, 0.0}, false};
  switch (phase_) {
    case Phase::kIdle: break;
    case Phase::kLook: {
      if (scan.stamp < still_since_ + params_.settle) return still;
      remember(scan, pose, laser_mount);
      // Facing a chosen heading: drive it if the scan taken here shows it free.
      if (tries_ > 0 && heading_open_ && !blocked(scan, laser_mount, pose, drive_command(now, pose))) {
        phase_ = Phase::kDrive;
        drive_from_ = pose;
        return {EscapeStatus::kRunning, drive_command(now, pose), false};
      }
      if (!choose_heading(pose)) return finish(EscapeStatus::kFailed, now);
      phase_ = Phase::kTurn;
      return still;
    }
    case Phase::kTurn: {
      const double error = normalize_angle(heading_ - pose.theta);
      if (std::abs(error) < params_.heading_tolerance) {
        phase_ = Phase::kLook;
        still_since_ = now;
        return still;
      }
      double w = params_.turn_gain * error;
      if (std::abs(w) < params_.min_turn_rate) w = std::copysign(params_.min_turn_rate, error);
      return {EscapeStatus::kRunning, {now, 0.0, w}, false};
    }
    case Phase::kDrive: {
      remember(scan, pose, laser_mount);
      const double driven = std::hypot(pose.x - drive_from_.x, pose.y - drive_from_.y);
      if (nearest_point(pose) >= params_.clear_distance || driven >= params_.max_distance) {
        return finish(EscapeStatus::kSucceeded, now);
      }
      const hal::DriveCommand command = drive_command(now, pose);
      if (!blocked(scan, laser_mount, pose, command)) return {EscapeStatus::kRunning, command, false};
      // Blocked on the way: whatever was gained counts; blocked at once, the next heading.
      if (driven >= params_.min_distance) return finish(EscapeStatus::kSucceeded, now);
      heading_open_ = false;
      phase_ = Phase::kLook;
      still_since_ = now;
      return {EscapeStatus::kRunning, {now, 0.0, 0.0}, true};
    }
  }
  return still;
}

}  // namespace core
