// The measurement at a viewpoint (core/control/look_around.hpp) in closed loop with the simulated
// base, and the explorer waiting for it (ExploreParams::measurement = kAtViewpoints).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/control/look_around.hpp"
#include "core/control/velocity_limiter.hpp"
#include "core/explore/explorer.hpp"
#include "sim_hal/robot/diff_drive.hpp"
#include "tests/support/box_world.hpp"
#include "tests/support/explorer_grid.hpp"

namespace {

// Control at 100 Hz, a scan every 100 ms; returns the headings of the scans the look took.
std::vector<double> run_look(core::LookAround& look, sim::DiffDrive& base, int max_cycles,
                             std::vector<double>* turn_rates = nullptr) {
  core::VelocityLimiter limiter;
  std::vector<double> taken;
  look.start(0, base.pose());
  for (int i = 0; i < max_cycles && look.active(); ++i) {
    const hal::TimeUs now = static_cast<hal::TimeUs>(i) * 10'000;
    if (i % 10 == 0 && look.take_scan(now)) taken.push_back(base.pose().theta);
    const hal::DriveCommand c = limiter.limit(look.command(now, base.pose()), 0.01);
    if (turn_rates != nullptr && i % 10 == 0) turn_rates->push_back(c.w);
    base.set_command(c.v, c.w);
    base.step(0.01);
  }
  return taken;
}

}  // namespace

TEST_CASE("a look takes one scan standing at each of its headings, half a turn apart", "[control][look]") {
  const test_support::BoxWorld world(200, 200);
  sim::DiffDrive base;
  const core::Pose2 start{5.0, 5.0, 0.7};
  base.init(world.view(), {}, start);
  core::LookAround look;
  std::vector<double> rates;
  const std::vector<double> taken = run_look(look, base, 3000, &rates);
  CHECK_FALSE(look.active());
  REQUIRE(taken.size() == 2);
  CHECK(look.scans() == 2);
  CHECK(std::abs(core::normalize_angle(taken[0] - start.theta)) < 0.01);
  CHECK(std::abs(core::normalize_angle(taken[1] - start.theta - std::numbers::pi)) < 0.05);
  // Turned in place: the robot is where it started.
  CHECK(std::hypot(base.pose().x - start.x, base.pose().y - start.y) < 1e-9);
  // No scan was taken while turning: the robot had stood for the settle time at each heading.
  CHECK(*std::max_element(rates.begin(), rates.end()) > 0.5);
}

TEST_CASE("a look with four headings sees the quarter turns, one that cannot turn ends at its timeout", "[control][look]") {
  const test_support::BoxWorld world(200, 200);
  sim::DiffDrive base;
  const core::Pose2 start{5.0, 5.0, -3.0};
  base.init(world.view(), {}, start);
  core::LookAround look;
  core::LookAroundParams p;
  p.headings = 4;
  look.set_params(p);
  const std::vector<double> taken = run_look(look, base, 5000);
  REQUIRE(taken.size() == 4);
  for (std::size_t k = 0; k < taken.size(); ++k) {
    CHECK(std::abs(core::normalize_angle(taken[k] - start.theta - static_cast<double>(k) * std::numbers::pi / 2)) < 0.05);
  }

  // A robot whose wheels do not move: the first scan (already at its heading), then nothing until
  // the timeout ends the look.
  core::LookAround stuck;
  p.headings = 2;
  p.timeout = 5'000'000;
  stuck.set_params(p);
  stuck.start(0, start);
  int scans = 0;
  hal::TimeUs now = 0;
  for (; now < 20'000'000 && stuck.active(); now += 10'000) {
    (void)stuck.command(now, start);
    if (now % 100'000 == 0 && stuck.take_scan(now)) ++scans;
  }
  CHECK_FALSE(stuck.active());
  CHECK(scans == 1);
  CHECK(now <= 5'100'000);
}

TEST_CASE("with measurements at viewpoints the explorer decides only after each measurement", "[explore][explorer][look]") {
  core::ExploreParams p;
  p.selection.strategy = core::Strategy::kClosest;
  p.measurement = core::Measurement::kAtViewpoints;
  test_support::ExplorerGrid grid(p, {0.0, 0.0, 0.05, 200, 100});  // 10 m x 5 m
  grid.fill(0.0, 0.0, 4.0, 5.0, 0.0);  // the left part explored free, the right part unknown
  core::Explorer& e = *grid.explorer;
  const core::Pose2 robot{2.0, 2.5, 0.0};
  hal::TimeUs t = 0;
  // No scan yet, and still the explorer asks: the first scans are the measurement's.
  CHECK(e.step(t += 10'000, robot, false, false));
  CHECK(e.measurement_wanted());
  for (int i = 0; i < 100; ++i) (void)e.step(t += 10'000, robot, false, false);
  CHECK(e.measurement_wanted());
  CHECK_FALSE(e.has_target());
  CHECK(e.stats().decisions == 0);
  e.measurement_taken();
  CHECK_FALSE(e.measurement_wanted());
  for (int i = 0; i < 10000 && !e.has_target(); ++i) (void)e.step(t += 10'000, robot, false, false);
  REQUIRE(e.has_target());
  CHECK(e.stats().measurements == 1);
  CHECK(e.stats().decisions == 1);
  // Driving: nothing is wanted until the path ends; then the next measurement comes first.
  (void)e.step(t += 10'000, robot, false, false);
  CHECK_FALSE(e.measurement_wanted());
  (void)e.step(t += 10'000, {e.target().x, e.target().y, 0.0}, true, false);
  CHECK(e.measurement_wanted());
  CHECK(e.stats().arrivals == 1);
  CHECK(e.stats().decisions == 1);
  // Taken out of turn (not waiting), a measurement counts nothing.
  core::ExploreParams q = p;
  q.measurement = core::Measurement::kContinuous;
  test_support::ExplorerGrid continuous(q, {0.0, 0.0, 0.05, 200, 100});
  continuous.explorer->measurement_taken();
  CHECK(continuous.explorer->stats().measurements == 0);
}
