// SICK LMS2xx driver against the LMS2xx emulator over a real pseudo-terminal.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <numbers>
#include <string>

#include "drivers/serial/laser_device.hpp"
#include "firmware/alloc/alloc_counter.hpp"
#include "drivers/serial/sick_laser.hpp"
#include "sim_hal/emulators/sick_emulator.hpp"
#include "tests/drivers/test_serial_support.hpp"

namespace {

using drivers::SerialLaserState;
using hal::ReadStatus;
using serial_test::next_result;
using serial_test::wait_streaming;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

drivers::SickLaserConfig default_config() {
  drivers::SickLaserConfig c;
  c.baud = 38400;
  c.fov_deg = 180;
  c.resolution_cdeg = 50;
  c.range_max = 30.0f;
  return c;
}

struct Rig {
  sim::SickEmulator emu;
  serial_test::ScriptedLaser source;
  drivers::SickLaser laser;
  hal::LaserScan scan{};
  hal::LaserScan out{};

  explicit Rig(const sim::SickEmulatorOptions& options = {}, const drivers::SickLaserConfig& config = default_config(),
               float range_max = 30.0f) {
    std::string error;
    REQUIRE(emu.open(options, error));
    emu.set_source(&source);
    // 0.5 deg source over 180 deg; whole centimetres so that cm units are exact.
    scan = serial_test::make_scan(-90.0 * kDeg, 0.5 * kDeg, 361, range_max, 500, 10, 40);
    REQUIRE(laser.open(emu.device_path(), config, 0));
  }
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

void check_matches_source(const hal::LaserScan& o, const hal::LaserScan& src, int stride) {
  for (std::size_t i = 0; i < o.beam_count; ++i) {
    const std::size_t s = i * static_cast<std::size_t>(stride);
    INFO("beam " << i);
    CHECK(o.valid[i] == src.valid[s]);
    if (o.valid[i] != 0) CHECK(o.ranges[i] == Approx(src.ranges[s]).margin(1e-5));
  }
}

}  // namespace

TEST_CASE("SICK driver: baud switch, variant, streaming with the right angles and ranges", "[sick]") {
  Rig rig;
  CHECK(rig.emu.baud() == 9600);
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  CHECK(rig.emu.baud() == 38400);
  CHECK(rig.emu.pty().line_baud() == 38400);
  CHECK(rig.laser.session_baud() == 38400);
  CHECK(rig.emu.fov_deg() == 180);
  CHECK(rig.emu.resolution_cdeg() == 50);
  CHECK(rig.emu.streaming());

  REQUIRE(rig.deliver(5000) == ReadStatus::kOk);
  const hal::LaserScan& o = rig.out;
  REQUIRE(o.beam_count == 361);
  CHECK(o.angle_min == Approx(-kPi / 2).margin(1e-6));
  CHECK(o.angle_increment == Approx(0.5 * kDeg).margin(1e-7));
  CHECK(o.range_max == Approx(30.0f));
  CHECK(o.stamp == 5000);
  check_matches_source(o, rig.scan, 1);
  int invalid = 0;
  for (std::size_t i = 0; i < o.beam_count; ++i) invalid += o.valid[i] == 0 ? 1 : 0;
  CHECK(invalid == 361 / 40);  // the source's invalid beams arrived as error codes

  for (int i = 0; i < 5; ++i) REQUIRE(rig.deliver(10'000 + i * 100'000) == ReadStatus::kOk);
  CHECK(rig.laser.counters().samples == 6);
  CHECK(rig.laser.counters().errors == 0);
  rig.laser.shutdown();
  for (int i = 0; i < 50 && rig.emu.streaming(); ++i) {
    rig.emu.poll(1'000'000);
    usleep(2000);
  }
  CHECK_FALSE(rig.emu.streaming());  // 0x20 0x25 on shutdown
}

TEST_CASE("SICK driver: 1 deg, mm units, nothing-seen, error codes and dazzle", "[sick]") {
  sim::SickEmulatorOptions options;
  options.mm_units = true;
  drivers::SickLaserConfig config = default_config();
  config.resolution_cdeg = 100;
  config.range_max = 8.0f;  // what this LMS is trusted to reach
  Rig rig(options, config, 9.0f);
  rig.scan.ranges[20] = 8.1f;  // at or beyond the driver's range_max: "nothing seen"
  rig.scan.ranges[40] = 8.5f;  // beyond the 8 m mode: the LMS reports error code 8183
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  const hal::LaserScan& o = rig.out;
  REQUIRE(o.beam_count == 181);
  CHECK(o.angle_increment == Approx(kDeg).margin(1e-7));
  CHECK(o.range_max == Approx(8.0f));
  CHECK(o.valid[10] == 1);
  CHECK(o.ranges[10] == Approx(8.0f));  // source beam 20 -> range_max, valid
  CHECK(o.valid[20] == 0);              // source beam 40 -> error code -> invalid
  hal::LaserScan expected = rig.scan;
  expected.ranges[20] = 8.0f;
  expected.valid[40] = 0;
  check_matches_source(o, expected, 2);

  rig.emu.set_dazzle_every(10);
  REQUIRE(rig.deliver(2000) == ReadStatus::kOk);
  for (std::size_t i = 0; i < o.beam_count; i += 10) CHECK(o.valid[i] == 0);
  CHECK(o.valid[1] == 1);
}

TEST_CASE("SICK driver: the sensor is found at another baud", "[sick]") {
  sim::SickEmulatorOptions options;
  options.power_on_baud = 38400;  // left there by a previous session
  Rig rig(options);
  // The probe at 9600 is ignored (the emulator sees garbage); after probe_timeout the driver
  // tries the session baud.
  REQUIRE(serial_test::step_until(rig.emu, rig.laser, 0, rig.out,
                                  [&](ReadStatus) { return rig.emu.stats().ignored_bytes > 0; }));
  CHECK(rig.laser.state() == SerialLaserState::kInitializing);
  REQUIRE(wait_streaming(rig.emu, rig.laser, 600'000, rig.out));
  CHECK(rig.emu.baud() == 38400);
  REQUIRE(rig.deliver(700'000) == ReadStatus::kOk);
}

TEST_CASE("SICK driver: 500000 baud over RS-422", "[sick]") {
  drivers::SickLaserConfig config = default_config();
  config.baud = 500000;
  Rig rig({}, config);
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  CHECK(rig.emu.baud() == 500000);
  CHECK(rig.emu.pty().line_baud() == 500000);
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
}

TEST_CASE("SICK driver: CRC failures and garbage are counted, the stream goes on", "[sick]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  REQUIRE(rig.deliver(1000) == ReadStatus::kOk);
  rig.emu.corrupt_next_scans(1);
  rig.source.push(rig.scan);
  REQUIRE(serial_test::step_until(rig.emu, rig.laser, 2000, rig.out,
                                  [&](ReadStatus) { return rig.laser.serial_counters().checksum_errors == 1; }));
  CHECK(rig.laser.counters().dropped == 1);
  REQUIRE(rig.deliver(3000) == ReadStatus::kOk);
  rig.emu.inject_garbage(500);
  REQUIRE(rig.deliver(4000) == ReadStatus::kOk);
  CHECK(rig.laser.serial_counters().garbage > 0);
  rig.emu.drop_next_scans(1);
  rig.source.push(rig.scan);
  CHECK(next_result(rig.emu, rig.laser, 5000, rig.out, 20) == ReadStatus::kNoData);
  REQUIRE(rig.deliver(6000) == ReadStatus::kOk);
  CHECK(rig.laser.counters().samples == 4);
  CHECK(rig.laser.counters().errors == 0);
}

TEST_CASE("SICK driver: an error status byte is a fault, then stall detection and recovery", "[sick]") {
  Rig rig;
  REQUIRE(wait_streaming(rig.emu, rig.laser, 0, rig.out));
  rig.emu.set_status(0x03);  // "error"
  CHECK(rig.deliver(1000) == ReadStatus::kError);
  CHECK(rig.laser.serial_counters().device_errors == 1);
  rig.emu.set_status(0x00);
  REQUIRE(rig.deliver_through_fault(2000) == ReadStatus::kOk);

  rig.emu.set_stalled(true);
  rig.source.push(rig.scan);
  CHECK(next_result(rig.emu, rig.laser, 1'400'000, rig.out, 10) == ReadStatus::kNoData);
  CHECK(next_result(rig.emu, rig.laser, 1'503'000, rig.out, 5) == ReadStatus::kError);
  CHECK(rig.laser.state() == SerialLaserState::kStalled);
  CHECK(rig.laser.serial_counters().stalls == 1);
  rig.emu.set_stalled(false);
  REQUIRE(serial_test::step_until(rig.emu, rig.laser, 3'600'000, rig.out,
                                  [&](ReadStatus) { return rig.laser.state() == SerialLaserState::kStreaming; }));
  CHECK(rig.laser.serial_counters().restarts == 1);
  REQUIRE(rig.deliver_through_fault(3'700'000) == ReadStatus::kOk);
  CHECK(rig.laser.serial_counters().stalls == 1);
}

TEST_CASE("SICK driver: invalid configurations are refused with a reason", "[sick]") {
  drivers::SickLaser laser;
  drivers::SickLaserConfig c = default_config();
  c.baud = 115200;
  CHECK_FALSE(laser.open("/dev/null", c, 0));
  CHECK(std::string(laser.last_error()).find("9600, 19200, 38400 or 500000") != std::string::npos);
  c = default_config();
  c.fov_deg = 180;
  c.resolution_cdeg = 25;
  CHECK_FALSE(laser.open("/dev/null", c, 0));
  CHECK(std::string(laser.last_error()).find("not an LMS2xx mode") != std::string::npos);
  c = default_config();
  CHECK_FALSE(laser.open("/dev/null", c, 0));
  CHECK(std::string(laser.last_error()).find("not a terminal") != std::string::npos);
}

TEST_CASE("SICK driver: the factory opens sick: device strings", "[sick]") {
  sim::SickEmulator emu;
  std::string error;
  REQUIRE(emu.open({}, error));
  drivers::SerialLaserOptions options;
  options.sick.range_max = 30.0f;
  auto laser = drivers::open_serial_laser(std::string("sick:") + emu.device_path() + "@19200", options, 0, error);
  REQUIRE(laser != nullptr);
  hal::LaserScan out{};
  REQUIRE(wait_streaming(emu, *laser, 0, out));
  CHECK(emu.baud() == 19200);
}

TEST_CASE("SICK driver and emulator allocate nothing while streaming, faults included", "[sick]") {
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
    if (i == 32) now += 1'600'000;  // past the stall timeout: the one stall
    // Past the restart period while still silent; see the SCIP twin of this test for why the
    // sensor wakes only after the first read has restarted the start-up.
    if (i == 36) now += 2'100'000;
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
