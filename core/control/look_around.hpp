#pragma once
// A measurement at a viewpoint (thesis ch. 3's model of exploration: the robot travels to a
// viewpoint and measures there; the expected gain of eq. 3.16-3.18 is that of a 360-degree scan).
// A laser with less than a full circle of view covers it by standing at `headings` evenly spaced
// headings in turn: turn in place to the next heading, stand until the robot is still, and take
// the first scan that starts after that. Turning in place cannot hit anything (the robot is a
// disc). Bounded: a look that has not finished after `timeout` ends with the scans it has.
//
// The caller feeds every scan to take_scan(); only the look's scans go into the maps it measures.
#include <cmath>
#include <numbers>

#include "core/math/pose2.hpp"
#include "hal/drive.hpp"
#include "hal/time.hpp"

namespace core {

struct LookAroundParams {
  int headings = 2;                   // a 180-degree laser at two headings sees the full circle
  double tolerance = 0.03;            // rad: close enough to a heading to stop turning
  double turn_gain = 2.0;             // rad/s per rad of heading error (the limiter caps it)
  double min_turn_rate = 0.1;         // rad/s, so the last few hundredths of a radian still close
  hal::TimeUs settle = 300'000;       // us standing before a scan counts: the limiter's ramp to 0
  hal::TimeUs timeout = 30'000'000;   // us for the whole look
};

class LookAround {
 public:
  void set_params(const LookAroundParams& p) { p_ = p; }
  const LookAroundParams& params() const { return p_; }

  void start(hal::TimeUs now, const Pose2& pose) {
    active_ = true;
    first_heading_ = pose.theta;
    heading_ = 0;
    scans_ = 0;
    started_ = now;
    standing_since_ = -1;
  }
  bool active() const { return active_; }
  // Scans taken by the look in progress (or the last one).
  int scans() const { return scans_; }

  // Control rate: turn towards the current heading, or stand at it.
  hal::DriveCommand command(hal::TimeUs now, const Pose2& pose) {
    if (!active_) return {now, 0.0, 0.0};
    if (now - started_ > p_.timeout) {
      active_ = false;
      return {now, 0.0, 0.0};
    }
    const double error = normalize_angle(target() - pose.theta);
    if (std::abs(error) > p_.tolerance && standing_since_ < 0) {
      const double w = p_.turn_gain * error;
      const double floor = std::copysign(p_.min_turn_rate, error);
      return {now, 0.0, std::abs(w) < p_.min_turn_rate ? floor : w};
    }
    if (standing_since_ < 0) standing_since_ = now;
    return {now, 0.0, 0.0};
  }

  // Estimate rate, for every scan: true when this scan is one of the look's (the robot has stood
  // at the current heading for `settle` before the scan began). Moves on to the next heading.
  bool take_scan(hal::TimeUs scan_stamp) {
    if (!active_ || standing_since_ < 0 || scan_stamp < standing_since_ + p_.settle) return false;
    ++scans_;
    ++heading_;
    standing_since_ = -1;
    if (heading_ >= p_.headings) active_ = false;
    return true;
  }

 private:
  double target() const {
    return normalize_angle(first_heading_ + 2.0 * std::numbers::pi * heading_ / (p_.headings < 1 ? 1 : p_.headings));
  }

  LookAroundParams p_{};
  bool active_ = false;
  double first_heading_ = 0.0;
  int heading_ = 0;
  int scans_ = 0;
  hal::TimeUs started_ = 0;
  hal::TimeUs standing_since_ = -1;  // at the current heading since (-1: turning)
};

}  // namespace core
