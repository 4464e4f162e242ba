// GPIO devices behind the DigitalInput / DigitalOutput seam (no GPIO chips on this machine): the
// e-stop debouncer, the LED patterns, the e-stop and LED devices with fake lines, the file seam,
// the gpiod open failure path; and the safety supervisor's odometry-fault stop cause.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "core/controller/mapping_controller.hpp"
#include "drivers/gpio/gpio_devices.hpp"
#include "drivers/gpio/gpiod_backend.hpp"
#include "tests/support/run_binary.hpp"

namespace {

class FakeInput final : public drivers::DigitalInput {
 public:
  int level = 1;
  int get() override { return level; }
};

class FakeOutput final : public drivers::DigitalOutput {
 public:
  std::vector<int> writes;
  bool fail = false;
  int set(int level) override {
    if (fail) return -1;
    writes.push_back(level);
    return 0;
  }
};

}  // namespace

TEST_CASE("e-stop debouncer: a press counts at once, a release after release_time", "[gpio]") {
  drivers::EStopDebouncer d({0, 50'000});
  CHECK(d.asserted());                 // starts pressed
  CHECK(d.update(0, false));           // released, not yet long enough
  CHECK(d.update(40'000, false));
  CHECK_FALSE(d.update(50'000, false));  // 50 ms released: released
  CHECK(d.update(60'000, true));       // a press (or a bounce) stops at once
  CHECK(d.update(61'000, false));      // bouncing back: still pressed
  CHECK(d.update(100'000, false));
  CHECK_FALSE(d.update(111'000, false));  // 50 ms after the last bounce
  // A press debounce delays presses too.
  drivers::EStopDebouncer slow({20'000, 0});
  CHECK_FALSE(slow.update(0, false));
  CHECK_FALSE(slow.update(10'000, true));
  CHECK_FALSE(slow.update(29'000, true));
  CHECK(slow.update(30'000, true));
}

TEST_CASE("LED patterns from now: solid, 1 Hz slow, 5 Hz fast, off", "[gpio]") {
  using P = hal::LedPattern;
  for (hal::TimeUs t = 0; t < 3'000'000; t += 10'000) {
    CHECK(drivers::led_level(P::kSolid, t));
    CHECK_FALSE(drivers::led_level(P::kOff, t));
    CHECK(drivers::led_level(P::kSlowBlink, t) == ((t / 500'000) % 2 == 0));
    CHECK(drivers::led_level(P::kFastBlink, t) == ((t / 100'000) % 2 == 0));
  }
}

TEST_CASE("GPIO e-stop: active low, debounced, a read failure is kError and pressed", "[gpio]") {
  FakeInput line;
  drivers::GpioCounters counters;
  drivers::EStopConfig config;  // active low, release after 50 ms
  drivers::GpioEStop estop(line, config, counters);
  bool asserted = false;
  line.level = 1;  // released (pull-up)
  REQUIRE(estop.read(0, asserted) == hal::ReadStatus::kOk);
  CHECK(asserted);
  REQUIRE(estop.read(60'000, asserted) == hal::ReadStatus::kOk);
  CHECK_FALSE(asserted);
  line.level = 0;  // pressed: low
  REQUIRE(estop.read(70'000, asserted) == hal::ReadStatus::kOk);
  CHECK(asserted);
  CHECK(counters.presses == 1);
  line.level = -1;  // the line cannot be read
  asserted = false;
  CHECK(estop.read(80'000, asserted) == hal::ReadStatus::kError);
  CHECK(asserted);
  CHECK(counters.read_errors == 1);
  line.level = 1;
  REQUIRE(estop.read(90'000, asserted) == hal::ReadStatus::kOk);
  CHECK(asserted);  // must read released for 50 ms first
  REQUIRE(estop.read(140'000, asserted) == hal::ReadStatus::kOk);
  CHECK_FALSE(asserted);
  CHECK(counters.releases == 2);
  CHECK(counters.reads == 6);
}

TEST_CASE("GPIO LED: the pattern's level, written only on change, failures counted", "[gpio]") {
  FakeOutput line;
  drivers::GpioCounters counters;
  drivers::GpioLed led(line, counters);
  for (hal::TimeUs t = 0; t < 1'000'000; t += 10'000) REQUIRE(led.write(t, hal::LedPattern::kFastBlink) == hal::WriteStatus::kOk);
  // 5 Hz for 1 s: on, off, ... = 10 level changes (the first write included).
  CHECK(line.writes.size() == 10);
  CHECK(line.writes.front() == 1);
  line.writes.clear();
  for (hal::TimeUs t = 1'000'000; t < 2'000'000; t += 10'000) led.write(t, hal::LedPattern::kSolid);
  CHECK(line.writes.size() <= 1);
  CHECK(led.level() == 1);
  line.fail = true;
  CHECK(led.write(2'000'000, hal::LedPattern::kOff) == hal::WriteStatus::kError);
  CHECK(counters.led_errors == 1);
  line.fail = false;
  CHECK(led.write(2'010'000, hal::LedPattern::kOff) == hal::WriteStatus::kOk);
  CHECK(led.level() == 0);
}

TEST_CASE("file e-stop seam: '1' pressed, anything else or no file released", "[gpio]") {
  const std::string dir = test_support::temp_dir("estopfile");
  const std::string path = dir + "/estop";
  drivers::FileInputLine line(path.c_str());
  CHECK(line.get() == 0);  // missing
  auto put = [&](const char* text) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text, f);
    std::fclose(f);
  };
  put("1\n");
  CHECK(line.get() == 1);
  put("0");
  CHECK(line.get() == 0);
  put("");
  CHECK(line.get() == 0);
  drivers::FileInputLine dir_line(dir.c_str());  // a directory: read fails
  CHECK(dir_line.get() == -1);
  ::unlink(path.c_str());
  ::rmdir(dir.c_str());
}

TEST_CASE("gpiod: opening a missing chip fails with a clear message", "[gpio]") {
  std::string error;
  CHECK(drivers::GpiodChip::open("gpiochip77", error) == nullptr);
  CHECK(error.find("gpio 'gpiochip77': cannot open chip (gpiod_chip_open_lookup: ") == 0);
  error.clear();
  CHECK(drivers::GpiodChip::open("", error) == nullptr);
  CHECK(error.find("empty chip name") != std::string::npos);
}

namespace {

// Scripted devices for the safety supervisor test.
class ScriptedOdometry final : public hal::WheelOdometry {
 public:
  hal::ReadStatus next = hal::ReadStatus::kOk;
  bool served = false;
  hal::ReadStatus read(hal::TimeUs now, hal::OdometrySample& out) override {
    if (next == hal::ReadStatus::kOk) {
      if (served) return hal::ReadStatus::kNoData;
      served = true;
      out = {now, 0, 0, 0, 0, 0};
    }
    return next;
  }
  const hal::DeviceCounters& counters() const override { return c_; }
  hal::DeviceCounters c_{};
};
class EveryCycleLaser final : public hal::LaserScanner {
 public:
  hal::ReadStatus read(hal::TimeUs now, hal::LaserScan& out) override {
    out.stamp = now;
    out.beam_count = 0;
    return hal::ReadStatus::kOk;
  }
  const hal::DeviceCounters& counters() const override { return c_; }
  hal::DeviceCounters c_{};
};
class Drive final : public hal::DriveOutput {
 public:
  hal::DriveCommand last{};
  hal::WriteStatus write(hal::TimeUs, const hal::DriveCommand& cmd) override {
    last = cmd;
    return hal::WriteStatus::kOk;
  }
  const hal::DeviceCounters& counters() const override { return c_; }
  hal::DeviceCounters c_{};
};
class Released final : public hal::EStopInput {
 public:
  hal::ReadStatus read(hal::TimeUs, bool& a) override {
    a = false;
    return hal::ReadStatus::kOk;
  }
};

}  // namespace

TEST_CASE("safety supervisor: an odometry kError (a faulted CAN node) stops in the same cycle", "[gpio][safety]") {
  std::vector<std::byte> buffer(std::size_t{64} << 20);
  core::Arena arena{buffer};
  ScriptedOdometry odom;
  EveryCycleLaser laser;
  Drive drive;
  Released estop;
  core::ControllerConfig cc;
  cc.pose_source = core::PoseSource::kOdometry;
  cc.stop_on_odometry_error = true;
  cc.map_geometry = {-5.0, -5.0, 0.05, 256, 256};
  cc.patch_pool_size = 64;
  const core::Waypoint route[] = {{3.0, 0.0}};
  core::MappingController c;
  REQUIRE(c.init(arena, cc, {&odom, &laser, &drive, &estop, nullptr, nullptr}, route) == core::Status::kOk);
  hal::TimeUs t = 0;
  auto cycle = [&] {
    t += 10'000;
    c.sense(t);
    c.estimate(t);
    c.plan(t);
    c.control(t, 10'000);
    c.actuate(t);
  };
  for (int i = 0; i < 20; ++i) {
    odom.served = false;
    cycle();
  }
  REQUIRE(c.stop_causes() == core::kStopNone);
  REQUIRE(drive.last.v > 0.0);
  odom.next = hal::ReadStatus::kError;
  cycle();
  CHECK((c.stop_causes() & core::kStopOdometryFault) != 0);
  CHECK(drive.last.v == 0.0);
  CHECK(drive.last.w == 0.0);
  odom.next = hal::ReadStatus::kNoData;  // still no good sample: the cause holds
  cycle();
  CHECK((c.stop_causes() & core::kStopOdometryFault) != 0);
  odom.next = hal::ReadStatus::kOk;
  odom.served = false;
  cycle();
  CHECK(c.stop_causes() == core::kStopNone);
  odom.served = false;
  cycle();
  CHECK(drive.last.v > 0.0);
  CHECK((c.stats().faults_seen & core::kStopOdometryFault) != 0);
}
