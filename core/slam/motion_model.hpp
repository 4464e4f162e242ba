#pragma once
// The odometry motion model (Thrun, Burgard & Fox 2005, 5.4), as the thesis's filter uses it:
// the odometry motion between two readings is split into a first rotation, a translation and a
// second rotation, each perturbed by zero-mean noise whose standard deviation grows linearly with
// the motion, with GMapping's four error parameters:
//   srr: translation from translation   srt: translation from rotation
//   str: rotation from translation      stt: rotation from rotation
// Small floors keep the density finite for a robot standing still.
#include <cmath>
#include <numbers>

#include "core/math/pose2.hpp"
#include "core/math/rng.hpp"

namespace core {

struct MotionModelParams {
  double srr = 0.1;  // m/m      (GMapping default)
  double srt = 0.2;  // m/rad
  double str = 0.1;  // rad/m
  double stt = 0.2;  // rad/rad
  double min_trans_sigma = 0.002;  // m
  double min_rot_sigma = 0.002;    // rad
};

struct OdometryDelta {
  double rot1 = 0.0;
  double trans = 0.0;
  double rot2 = 0.0;
};

class OdometryMotionModel {
 public:
  explicit OdometryMotionModel(const MotionModelParams& p = {}) : p_(p) {}

  // Decomposes the motion from pose `a` to pose `b` (in one frame).
  static OdometryDelta decompose(const Pose2& a, const Pose2& b) {
    const double dx = b.x - a.x;
    const double dy = b.y - a.y;
    OdometryDelta d;
    d.trans = std::hypot(dx, dy);
    // Below a millimetre the direction of travel is noise: treat it as a pure rotation.
    d.rot1 = d.trans < 1e-3 ? 0.0 : normalize_angle(std::atan2(dy, dx) - a.theta);
    d.rot2 = normalize_angle(b.theta - a.theta - d.rot1);
    return d;
  }

  // The predicted pose: `from` moved by the odometry delta, without noise.
  static Pose2 apply(const Pose2& from, const OdometryDelta& d) {
    const double heading = from.theta + d.rot1;
    return {from.x + d.trans * std::cos(heading), from.y + d.trans * std::sin(heading),
            normalize_angle(heading + d.rot2)};
  }

  // Draws a pose from p(x_t | x_{t-1} = from, u = d).
  Pose2 sample(const Pose2& from, const OdometryDelta& d, Rng& rng) const {
    OdometryDelta n = d;
    n.rot1 += rng.gaussian(rot_sigma(d.rot1, d.trans));
    n.trans += rng.gaussian(trans_sigma(d));
    n.rot2 += rng.gaussian(rot_sigma(d.rot2, d.trans));
    return apply(from, n);
  }

  // log p(x_t = to | x_{t-1} = from, u = d), up to a constant shared by all particles.
  double log_density(const Pose2& from, const Pose2& to, const OdometryDelta& d) const {
    const OdometryDelta h = decompose(from, to);
    // A pure rotation has no defined first rotation: fold it into the second.
    const double rot1_err = d.trans < 1e-3 ? 0.0 : normalize_angle(h.rot1 - d.rot1);
    const double rot2_err = d.trans < 1e-3 ? normalize_angle(h.rot1 + h.rot2 - d.rot1 - d.rot2)
                                           : normalize_angle(h.rot2 - d.rot2);
    const double s1 = rot_sigma(d.rot1, d.trans);
    const double st = trans_sigma(d);
    const double s2 = rot_sigma(d.rot2, d.trans);
    return -0.5 * (sq(rot1_err / s1) + sq((h.trans - d.trans) / st) + sq(rot2_err / s2)) - std::log(s1 * st * s2);
  }

  // How far the position reached by motion d can lie from the odometry's prediction at `sigmas`
  // standard deviations: the translation's sigma along the travel, the first rotation's sigma
  // times the distance across it.
  double position_tolerance(const OdometryDelta& d, double sigmas) const {
    return sigmas * std::hypot(trans_sigma(d), rot_sigma(d.rot1, d.trans) * d.trans);
  }

  const MotionModelParams& params() const { return p_; }

 private:
  static double sq(double v) { return v * v; }
  double rot_sigma(double rot, double trans) const {
    return std::fmax(p_.min_rot_sigma, p_.stt * std::abs(rot) + p_.str * trans);
  }
  double trans_sigma(const OdometryDelta& d) const {
    return std::fmax(p_.min_trans_sigma, p_.srr * d.trans + p_.srt * (std::abs(d.rot1) + std::abs(d.rot2)));
  }

  MotionModelParams p_;
};

}  // namespace core
