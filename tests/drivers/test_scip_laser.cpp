// Hokuyo SCIP 2.0 driver against the SCIP emulator over a real pseudo-terminal.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "drivers/serial/laser_device.hpp"
#include "firmware/alloc/alloc_counter.hpp"
#include "drivers/serial/scip_laser.hpp"
#include "sim_hal/emulators/scip_emulator.hpp"
#include "tests/drivers/test_serial_support.hpp"

namespace {

using drivers::SerialLaserState;
using hal::ReadStatus;
using serial_test::next_result;
using serial_test::wait_streaming;

constexpr double kPi = std::numbers::pi;

struct Rig {
  sim::ScipEmulator emu;
  serial_test::ScriptedLaser source;
  drivers::ScipLaser laser;
  hal::LaserScan scan{};
  hal::LaserScan out{};

  explicit Rig(const sim::ScipEmulatorOptions& options = {}, const drivers::ScipLaserConfig& config = {}) {
    std::string error;
    REQUIRE(emu.open(options, error));
    emu.set_source(&source);
    // The source covers the sensor's steps exactly: one beam per step.
    const auto& m = options.model;
    const double k = 2.0 * kPi / m.ares;
    scan = serial_test::make_scan((static_cast<double>(m.amin) - m.afrt) * k, k,
                                  static_cast<int>(m.amax - m.amin + 1), static_cast<float>(m.dmax) / 1000.0f, 500, 3,
                                  50);
    REQUIRE(laser.open(emu.device_path(), config, 0));
  }
  // Pushes the scan and steps until the driver returns something.
  ReadStatus deliver(hal::TimeUs now) {
    source.push(scan);
    return next_result(emu, laser, now, out);
  }
  // The same, while a fault is active: reads before the scan arrives still report the fault.
  ReadStatus deliver_through_fault(hal::TimeUs now) {
    source.push(scan);
    return next_result(emu, laser, now, out, 400, /*until_ok=*/true);
  }
};

}  // namespace

TEST_CASE("SCIP driver: start-up sequence and scans with the PP geometry", "[scip]") {
  Rig rig;
  CHECK(rig.laser.state() == SerialLaserState::kInitializing);
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  CHECK(rig.emu.scip2());
  CHECK(rig.emu.laser_on());
  CHECK(rig.emu.streaming());
  CHECK(std::string(rig.emu.last_command()) == "MD0044072501000");
  CHECK(rig.laser.params().ares == 1024);

  REQUIRE(rig.deliver(10'000) == ReadStatus::kOk);
  const hal::LaserScan& o = rig.out;
  REQUIRE(o.beam_count == 682);
  const double k = 2.0 * kPi / 1024.0;
  CHECK(o.angle_min == Approx((44.0 - 384.0) * k).margin(1e-6));
  CHECK(o.angle_increment == Approx(k).margin(1e-7));
  CHECK(o.range_min == Approx(0.02f));
  CHECK(o.range_max == Approx(5.6f));
  CHECK(o.stamp == 10'000);
  int invalid = 0;
  for (std::size_t i = 0; i < o.beam_count; ++i) {
    INFO("beam " << i);
    CHECK(o.valid[i] == rig.scan.valid[i]);  // the source's invalid beams became error codes
    if (o.valid[i] != 0) CHECK(o.ranges[i] == Approx(rig.scan.ranges[i]).margin(1e-6));
    invalid += o.valid[i] == 0 ? 1 : 0;
  }
  CHECK(invalid == 682 / 50);
  CHECK(rig.laser.counters().samples == 1);
  CHECK(rig.laser.counters().errors == 0);

  // Ten more scans, each returned once.
  for (int i = 0; i < 10; ++i) REQUIRE(rig.deliver(20'000 + i * 100'000) == ReadStatus::kOk);
  CHECK(rig.laser.serial_counters().scans == 11);
  CHECK(rig.laser.serial_counters().checksum_errors == 0);
  rig.laser.shutdown();
  rig.emu.poll(1'200'000);
  for (int i = 0; i < 50 && rig.emu.streaming(); ++i) {
    usleep(2000);
    rig.emu.poll(1'200'000);
  }
  CHECK(std::string(rig.emu.last_command()) == "QT");
  CHECK_FALSE(rig.emu.streaming());
  CHECK(rig.laser.read(1'300'000, rig.out) == ReadStatus::kError);  // closed
}

TEST_CASE("SCIP driver: UTM-30LX geometry, a window, clusters, nothing-seen and error codes", "[scip]") {
  sim::ScipEmulatorOptions options;
  options.model = sim::scip_frames::DeviceModel::utm_30lx();
  drivers::ScipLaserConfig config;
  config.first_step = 180;  // -90 deg .. +90 deg
  config.last_step = 900;
  config.cluster = 2;
  Rig rig(options, config);
  // A few beams at the source's range_max (nothing seen) and a close one (< DMIN).
  rig.scan.ranges[500] = rig.scan.range_max;
  rig.scan.ranges[501] = rig.scan.range_max;
  rig.scan.ranges[600] = 0.010f;
  rig.scan.ranges[601] = 0.010f;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  CHECK(std::string(rig.emu.last_command()) == "MD0180090002000");
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  const hal::LaserScan& o = rig.out;
  REQUIRE(o.beam_count == 361);
  const double k = 2.0 * kPi / 1440.0;
  CHECK(o.angle_min == Approx(-kPi / 2).margin(1e-6));
  CHECK(o.angle_increment == Approx(2 * k).margin(1e-7));
  CHECK(o.range_max == Approx(60.0f));
  // Beam 160 = steps 500, 501: nothing seen -> range_max, valid.
  CHECK(o.valid[160] == 1);
  CHECK(o.ranges[160] == Approx(60.0f));
  // Beam 210 = steps 600, 601: too close -> an error code -> invalid.
  CHECK(o.valid[210] == 0);
  // A cluster reports the nearer of its two steps.
  const std::size_t b = 10;  // steps 200, 201
  CHECK(o.ranges[b] == Approx(std::min(rig.scan.ranges[200], rig.scan.ranges[201])).margin(1e-6));
}

TEST_CASE("SCIP driver: corrupted checksums and dropped scans are counted, the stream goes on", "[scip]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  rig.emu.corrupt_next_scans(2);
  hal::TimeUs now = 2000;
  for (int i = 0; i < 2; ++i) {
    rig.source.push(rig.scan);
    serial_test::step_until(rig.emu, rig.laser, now, rig.out, [&](ReadStatus) {
      return rig.laser.serial_counters().checksum_errors == static_cast<std::uint32_t>(i + 1);
    });
    now += 1000;
  }
  CHECK(rig.laser.serial_counters().checksum_errors == 2);
  CHECK(rig.laser.counters().dropped == 2);
  REQUIRE(rig.deliver(now) == ReadStatus::kOk);
  rig.emu.inject_garbage(300);
  REQUIRE(rig.deliver(now + 1000) == ReadStatus::kOk);  // noise before the frame is skipped
  CHECK(rig.laser.serial_counters().garbage > 0);
  CHECK(rig.laser.counters().samples == 3);
  CHECK(rig.laser.counters().errors == 0);
}

TEST_CASE("SCIP driver: a sensor that stops talking is detected, and recovery follows", "[scip]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  CHECK(rig.laser.stall_timeout() == 500'000);  // 5 scan periods at 600 rpm
  rig.emu.set_stalled(true);
  rig.source.push(rig.scan);
  CHECK(next_result(rig.emu, rig.laser, 400'000, rig.out, 20) == ReadStatus::kNoData);  // within the timeout
  CHECK(next_result(rig.emu, rig.laser, 502'000, rig.out, 5) == ReadStatus::kError);
  CHECK(rig.laser.state() == SerialLaserState::kStalled);
  CHECK(rig.laser.serial_counters().stalls == 1);
  CHECK(rig.laser.counters().errors == 1);
  CHECK(std::string(rig.laser.last_error()).find("no scan") != std::string::npos);
  // Still stalled a while later: still an error, still one episode.
  CHECK(next_result(rig.emu, rig.laser, 900'000, rig.out, 5) == ReadStatus::kError);
  CHECK(rig.laser.counters().errors == 1);
  // The sensor comes back; the driver's restart (after restart_period) re-runs the start-up.
  rig.emu.set_stalled(false);
  hal::TimeUs now = 1'600'000;
  REQUIRE(serial_test::step_until(rig.emu, rig.laser, now, rig.out, [&](ReadStatus) {
    return rig.laser.state() == SerialLaserState::kStreaming;
  }));
  CHECK(rig.laser.serial_counters().restarts >= 1);
  REQUIRE(rig.deliver_through_fault(now + 1000) == ReadStatus::kOk);
  CHECK(rig.laser.state() == SerialLaserState::kStreaming);
  CHECK(rig.laser.serial_counters().stalls == 1);
  CHECK(rig.laser.counters().errors == 1);
  CHECK(next_result(rig.emu, rig.laser, now + 2000, rig.out, 5) == ReadStatus::kNoData);  // fault cleared
}

TEST_CASE("SCIP driver: a SCIP 1.1 sensor is switched to 2.0", "[scip]") {
  sim::ScipEmulatorOptions options;
  options.start_in_scip11 = true;
  Rig rig(options);
  CHECK_FALSE(rig.emu.scip2());
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  CHECK(rig.emu.scip2());
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
}

TEST_CASE("SCIP driver: hardware-error status while streaming is a fault", "[scip]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  rig.emu.error_status_next_scans(1, "50");
  CHECK(rig.deliver(1000) == ReadStatus::kError);
  CHECK(rig.laser.serial_counters().device_errors == 1);
  CHECK(rig.laser.counters().errors == 1);
  REQUIRE(rig.deliver_through_fault(2000) == ReadStatus::kOk);  // the next good scan clears the fault
  CHECK(next_result(rig.emu, rig.laser, 3000, rig.out, 5) == ReadStatus::kNoData);
}

TEST_CASE("SCIP driver: no sensor at all fails the start-up, counted once per attempt", "[scip]") {
  Rig rig;
  rig.emu.set_stalled(true);
  hal::TimeUs now = 0;
  ReadStatus st = ReadStatus::kNoData;
  // QT (no answer is fine), then SCIP2.0 three times one second apart.
  for (int i = 0; i < 6 && st != ReadStatus::kError; ++i) {
    st = next_result(rig.emu, rig.laser, now, rig.out, 3);
    now += 1'000'001;
  }
  CHECK(st == ReadStatus::kError);
  CHECK(rig.laser.state() == SerialLaserState::kFailed);
  CHECK(rig.laser.serial_counters().init_failures == 1);
  CHECK(std::string(rig.laser.last_error()).find("no answer to SCIP2.0") != std::string::npos);
  // It retries on its own and succeeds once the sensor answers.
  rig.emu.set_stalled(false);
  REQUIRE(serial_test::step_until(rig.emu, rig.laser, now + 2'000'000, rig.out, [&](ReadStatus) {
    return rig.laser.state() == SerialLaserState::kStreaming;
  }));
}

TEST_CASE("SCIP driver: the factory opens scip: device strings", "[scip]") {
  sim::ScipEmulator emu;
  std::string error;
  REQUIRE(emu.open({}, error));
  auto laser = drivers::open_serial_laser(std::string("scip:") + emu.device_path() + "@19200", {}, 0, error);
  REQUIRE(laser != nullptr);
  hal::LaserScan out{};
  REQUIRE(wait_streaming(emu, *laser, 0, out));
  CHECK(emu.pty().line_baud() == 19200);
}

TEST_CASE("SCIP driver and emulator allocate nothing while streaming, faults included", "[scip]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  int ok = 0;
  int errors = 0;
  hal::TimeUs now = 2000;
  const alloc_counter::Scope scope;
  for (int i = 0; i < 60; ++i) {
    if (i == 10) rig.emu.corrupt_next_scans(1);
    if (i == 20) rig.emu.inject_garbage(200);
    if (i == 30) rig.emu.set_stalled(true);
    if (i == 32) now += 600'000;  // past the stall timeout: the one stall
    // Past the restart period while still silent, so the first read below restarts the start-up
    // whatever the scheduler does; the sensor wakes after it and answers. Waking it before the jump
    // would race a scan against a second, legitimate stall (the driver saw 1.1 s without scans).
    if (i == 36) now += 1'100'000;
    rig.source.push(rig.scan);
    for (int k = 0; k < 50; ++k) {
      rig.emu.poll(now);
      rig.laser.wait_readable(2);
      const ReadStatus st = rig.laser.read(now, rig.out);
      if (i == 36 && k == 0) rig.emu.set_stalled(false);
      if (st == ReadStatus::kOk) {
        ++ok;
        break;
      }
      if (st == ReadStatus::kError) ++errors;
    }
    now += 1000;
  }
  const std::uint64_t allocations = scope.allocations();
  CHECK(allocations == 0);
  CHECK(ok >= 50);
  CHECK(errors > 0);
  CHECK(rig.laser.serial_counters().stalls == 1);
  CHECK(rig.laser.serial_counters().restarts == 1);
}
