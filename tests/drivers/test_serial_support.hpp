#pragma once
// Shared by the serial laser tests: a scripted scan source for the emulators, and the loop that
// steps an emulator and a driver against each other over a real pseudo-terminal.
//
// Time is simulated (`now` only moves when a test moves it); the loop only waits on the real
// clock for the kernel to carry bytes across the pty (a few ms at most per step), so timeouts
// in the drivers never fire by accident.
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "drivers/serial/serial_laser.hpp"
#include "hal/laser.hpp"

namespace serial_test {

// A hal::LaserScanner that returns each pushed scan once.
class ScriptedLaser final : public hal::LaserScanner {
 public:
  void push(const hal::LaserScan& scan) {
    scan_ = scan;
    fresh_ = true;
  }
  hal::ReadStatus read(hal::TimeUs now, hal::LaserScan& out) override {
    if (!fresh_) return hal::ReadStatus::kNoData;
    fresh_ = false;
    out = scan_;
    out.stamp = now;
    ++counters_.samples;
    return hal::ReadStatus::kOk;
  }
  const hal::DeviceCounters& counters() const override { return counters_; }

 private:
  hal::LaserScan scan_{};
  bool fresh_ = false;
  hal::DeviceCounters counters_{};
};

// A scan covering [angle_min, angle_min + (n-1) inc] whose ranges are whole millimetres,
// range(i) = (base_mm + step_mm * (i % 997)) / 1000, with every `invalid_every`-th beam invalid.
inline hal::LaserScan make_scan(double angle_min, double inc, int n, float range_max, int base_mm, int step_mm,
                                int invalid_every) {
  hal::LaserScan s{};
  s.angle_min = static_cast<float>(angle_min);
  s.angle_increment = static_cast<float>(inc);
  s.range_min = 0.02f;
  s.range_max = range_max;
  s.beam_count = static_cast<std::uint16_t>(n);
  for (int i = 0; i < n; ++i) {
    s.ranges[static_cast<std::size_t>(i)] = static_cast<float>(base_mm + step_mm * (i % 997)) / 1000.0f;
    s.valid[static_cast<std::size_t>(i)] = (invalid_every > 0 && i % invalid_every == invalid_every - 1) ? 0 : 1;
  }
  return s;
}

// Steps emulator and driver until `done` holds or `max_steps` steps passed. Returns whether
// `done` held. `on_read` sees every read() result.
template <typename Emulator>
bool step_until(Emulator& emu, drivers::SerialLaser& laser, hal::TimeUs now, hal::LaserScan& out,
                const std::function<bool(hal::ReadStatus)>& done, int max_steps = 400) {
  for (int i = 0; i < max_steps; ++i) {
    emu.poll(now);
    laser.wait_readable(2);
    const hal::ReadStatus st = laser.read(now, out);
    if (done(st)) return true;
  }
  return false;
}

template <typename Emulator>
bool wait_streaming(Emulator& emu, drivers::SerialLaser& laser, hal::TimeUs now, hal::LaserScan& out) {
  return step_until(emu, laser, now, out,
                    [&](hal::ReadStatus) { return laser.state() == drivers::SerialLaserState::kStreaming; });
}

// Steps until a read returns something other than kNoData (or, with `until_ok`, until it returns
// kOk) and returns the last result. `until_ok` is for the reads after a fault: the driver keeps
// answering kError on every read that brings no fresh scan (the fault stays active until a good
// scan clears it), so how many kError reads come first depends on how the kernel splits the frame
// across reads.
template <typename Emulator>
hal::ReadStatus next_result(Emulator& emu, drivers::SerialLaser& laser, hal::TimeUs now, hal::LaserScan& out,
                            int max_steps = 400, bool until_ok = false) {
  hal::ReadStatus last = hal::ReadStatus::kNoData;
  step_until(
      emu, laser, now, out,
      [&](hal::ReadStatus st) {
        last = st;
        return until_ok ? st == hal::ReadStatus::kOk : st != hal::ReadStatus::kNoData;
      },
      max_steps);
  return last;
}

}  // namespace serial_test
