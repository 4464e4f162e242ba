#pragma once
// A recorded CARMEN log played through the same controller and task table as the robot: log time
// is the loop's time, advanced one base tick per cycle. There are no actuators: drive commands go
// to a sink, and the e-stop input reads "released" (a log cannot be stopped).
//
// A stretch of more than kMaxIdleLogTime without any record is jumped over (counted in
// skipped_gaps()): one cycle per 10 ms of it would take hours for a logger pause, and forever for
// a corrupt stamp (MIT Killian's corrected log jumps from -0.4 s to 4.29e9 s).
#include <cstdint>
#include <string>

#include "core/controller/mapping_controller.hpp"
#include "core/loop/task_table.hpp"
#include "drivers/clock/linux_monotonic_clock.hpp"
#include "firmware/cli/options.hpp"
#include "sim_hal/replay/replay_hal.hpp"

namespace firmware {

class ReplaySession {
 public:
  std::string init(const Options& options, core::Arena& arena);
  void cycle();
  bool finished() const { return hal_.done(); }
  hal::TimeUs now() const { return now_; }
  hal::TimeUs elapsed() const { return now_ - start_; }
  std::uint64_t skipped_gaps() const { return skipped_gaps_; }
  hal::TimeUs skipped_time() const { return skipped_time_; }
  static constexpr hal::TimeUs kMaxIdleLogTime = 60'000'000;

  core::MappingController& controller() { return controller_; }
  core::TaskTable& tasks() { return tasks_; }
  replay::ReplayHal& hal() { return hal_; }

 private:
  class DriveSink final : public hal::DriveOutput {
   public:
    hal::WriteStatus write(hal::TimeUs, const hal::DriveCommand&) override {
      ++counters_.samples;
      return hal::WriteStatus::kOk;
    }
    const hal::DeviceCounters& counters() const override { return counters_; }

   private:
    hal::DeviceCounters counters_{};
  };
  class Released final : public hal::EStopInput {
   public:
    hal::ReadStatus read(hal::TimeUs, bool& asserted) override {
      asserted = false;
      return hal::ReadStatus::kOk;
    }
  };

  replay::ReplayHal hal_;
  DriveSink drive_;
  Released estop_;
  core::MappingController controller_;
  core::TaskTable tasks_;
  drivers::LinuxMonotonicClock wall_;
  hal::TimeUs now_ = 0;
  hal::TimeUs start_ = 0;
  std::uint64_t skipped_gaps_ = 0;
  hal::TimeUs skipped_time_ = 0;
};

}  // namespace firmware
