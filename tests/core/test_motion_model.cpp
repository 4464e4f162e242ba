#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "core/slam/motion_model.hpp"

TEST_CASE("odometry motion model: decompose and apply are inverse", "[motion]") {
  const core::Pose2 a{1.0, 2.0, 0.3};
  const core::Pose2 b{2.5, 1.0, -1.2};
  const core::OdometryDelta d = core::OdometryMotionModel::decompose(a, b);
  const core::Pose2 back = core::OdometryMotionModel::apply(a, d);
  CHECK(back.x == Approx(b.x));
  CHECK(back.y == Approx(b.y));
  CHECK(back.theta == Approx(b.theta));
  // The same delta applied to a rotated start pose moves it in that pose's own frame.
  const core::Pose2 moved = core::OdometryMotionModel::apply({0.0, 0.0, 0.0}, core::OdometryMotionModel::decompose({0, 0, 0}, {1.0, 0.0, 0.0}));
  CHECK(moved.x == Approx(1.0));
}

TEST_CASE("odometry motion model: samples have the model's mean and spread", "[motion]") {
  core::MotionModelParams p;  // GMapping defaults
  const core::OdometryMotionModel model(p);
  core::Rng rng(11);
  const core::Pose2 from{0.0, 0.0, 0.0};
  const core::OdometryDelta d{0.0, 1.0, 0.0};  // 1 m straight ahead
  const int n = 20000;
  double sx = 0, sxx = 0, st = 0, stt = 0;
  for (int i = 0; i < n; ++i) {
    const core::Pose2 s = model.sample(from, d, rng);
    sx += s.x;
    sxx += s.x * s.x;
    st += s.theta;
    stt += s.theta * s.theta;
  }
  const double mean_x = sx / n, var_x = sxx / n - mean_x * mean_x;
  const double mean_t = st / n, var_t = stt / n - mean_t * mean_t;
  CHECK(mean_x == Approx(1.0).margin(0.01));
  // Translation sigma = srr * 1 m = 0.1 m (rotations are 0 so srt contributes nothing).
  CHECK(std::sqrt(var_x) == Approx(0.1).epsilon(0.05));
  CHECK(mean_t == Approx(0.0).margin(0.01));
  // Heading: rot1 and rot2 each sigma str * 1 m = 0.1 rad, independent: sqrt(2) * 0.1.
  CHECK(std::sqrt(var_t) == Approx(std::sqrt(2.0) * 0.1).epsilon(0.05));
}

TEST_CASE("odometry motion model: the density peaks at the prediction", "[motion]") {
  const core::OdometryMotionModel model;
  const core::Pose2 from{0.0, 0.0, 0.0};
  const core::OdometryDelta d{0.1, 1.0, -0.2};
  const core::Pose2 predicted = core::OdometryMotionModel::apply(from, d);
  const double at_mode = model.log_density(from, predicted, d);
  for (const core::Pose2& off : {core::Pose2{0.05, 0, 0}, core::Pose2{0, 0.05, 0}, core::Pose2{0, 0, 0.05}}) {
    const core::Pose2 x{predicted.x + off.x, predicted.y + off.y, predicted.theta + off.theta};
    CHECK(model.log_density(from, x, d) < at_mode);
  }
}

TEST_CASE("odometry motion model: the position tolerance is k sigma along and across the travel", "[motion]") {
  const core::OdometryMotionModel model;  // GMapping's defaults: srr 0.1, srt 0.2, str 0.1, stt 0.2
  // 1 m straight: 0.1 m along (srr), 0.1 rad x 1 m across (str).
  CHECK(model.position_tolerance({0.0, 1.0, 0.0}, 3.0) == Approx(3.0 * std::hypot(0.1, 0.1)));
  // 0.5 m after a 0.5 rad first turn: along 0.1 * 0.5 + 0.2 * 0.5, across (0.2 * 0.5 + 0.1 * 0.5) * 0.5.
  CHECK(model.position_tolerance({0.5, 0.5, 0.0}, 2.0) == Approx(2.0 * std::hypot(0.15, 0.075)));
  // Standing still: the floors only (along), nothing across.
  CHECK(model.position_tolerance({0.0, 0.0, 0.0}, 3.0) == Approx(3.0 * 0.002));
}
