// The simulated laser's schedule on the simulator's fixed physics steps.
#include <catch2/catch.hpp>

#include <vector>

#include "sim_hal/robot/sim_laser.hpp"
#include "tests/support/box_world.hpp"

namespace {
// Scans taken when the laser is ticked every 10 ms for one second, and their stamps.
std::vector<hal::TimeUs> scan_stamps(double rate_hz) {
  test_support::BoxWorld room(200, 200);  // 10 m x 10 m, walls all round
  sim::LaserSpec spec = sim::LaserSpec::sick_lms();
  spec.rate_hz = rate_hz;
  spec.dropout_probability = 0.0;
  sim::SimLaser laser;
  REQUIRE(laser.init(room.view(), spec, 1, {}));
  std::vector<hal::TimeUs> stamps;
  for (hal::TimeUs t = 0; t < 1'000'000; t += 10'000) {
    laser.tick(t, {5.0, 5.0, 0.0});
    hal::LaserScan scan;
    if (laser.read(t, scan) == hal::ReadStatus::kOk) stamps.push_back(scan.stamp);
  }
  return stamps;
}
}  // namespace

TEST_CASE("sim laser: a period that is not a whole number of steps keeps its mean rate", "[sim][laser]") {
  // 10 Hz: every tenth step, exactly.
  const std::vector<hal::TimeUs> ten = scan_stamps(10.0);
  REQUIRE(ten.size() == 10);
  for (std::size_t i = 0; i < ten.size(); ++i) CHECK(ten[i] == static_cast<hal::TimeUs>(i) * 100'000);
  // 40 Hz on 10 ms steps: 40 scans a second, 20 or 30 ms apart (scheduled from the tick that
  // took the scan it would be 30 ms every time, 33 a second).
  const std::vector<hal::TimeUs> forty = scan_stamps(40.0);
  CHECK(forty.size() == 40);
  for (std::size_t i = 1; i < forty.size(); ++i) {
    const hal::TimeUs gap = forty[i] - forty[i - 1];
    CHECK((gap == 20'000 || gap == 30'000));
  }
  // 75 Hz: 75 scans, none closer than a step.
  const std::vector<hal::TimeUs> fast = scan_stamps(75.0);
  CHECK(fast.size() == 75);
  for (std::size_t i = 1; i < fast.size(); ++i) CHECK(fast[i] - fast[i - 1] >= 10'000);
}
