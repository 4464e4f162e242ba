#pragma once
// A constant task table: each task has a period and a time budget; the loop calls run_cycle()
// once per base tick with the current time, and due tasks run in table order (so one cycle is
// always read -> estimate -> plan -> control -> write).
//
// Execution time is measured with a monotonic clock handed in; it never influences what a task
// computes, so outputs stay bit-identical while timing statistics vary from run to run. A task
// that runs longer than its budget is counted as an overrun, never silently absorbed.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/memory/arena.hpp"
#include "core/status.hpp"
#include "hal/time.hpp"

namespace core {

// Returns true when the run did work. Idle runs (a task polled at a high rate that found nothing
// to do, such as `estimate` between scans) are counted but kept out of the timing window, so the
// median and p99 describe the work, not the polling.
using TaskFunction = bool (*)(void* context, hal::TimeUs now, hal::TimeUs period);

struct TaskSpec {
  const char* name = "";
  hal::TimeUs period = 0;  // us; a multiple of the table's base period
  hal::TimeUs budget = 0;  // us of execution time per run
  TaskFunction run = nullptr;
  void* context = nullptr;
};

struct TaskStats {
  std::uint64_t runs = 0;
  std::uint64_t busy_runs = 0;  // runs that did work; the window holds only these
  std::uint64_t overruns = 0;
  hal::TimeUs total_us = 0;
  hal::TimeUs max_us = 0;
  std::uint64_t recent_overwritten = 0;  // samples beyond the window, not in median / p99
  std::span<hal::TimeUs> recent{};      // ring of the latest execution times
  std::size_t recent_count = 0;
};

struct TaskSummary {
  hal::TimeUs median_us = 0;
  hal::TimeUs p99_us = 0;
  hal::TimeUs max_us = 0;
  double mean_us = 0.0;
};

class TaskTable {
 public:
  // `window` execution-time samples per task are kept for the median and p99.
  Status init(Arena& arena, hal::TimeUs base_period, std::size_t window);
  Status add(const TaskSpec& spec);

  // Runs every task due at `now`. Returns the number of tasks that ran.
  std::size_t run_cycle(hal::TimeUs now, hal::MonotonicClock& meter);

  std::size_t size() const { return count_; }
  const TaskSpec& spec(std::size_t i) const { return specs_[i]; }
  const TaskStats& stats(std::size_t i) const { return stats_[i]; }
  hal::TimeUs base_period() const { return base_period_; }
  std::uint64_t cycles() const { return cycles_; }
  // Cycles whose tasks took longer together than the base period (the next cycle then starts
  // late: in a paced loop, the control task's deadline slips), and the longest cycle's sum.
  std::uint64_t late_cycles() const { return late_cycles_; }
  hal::TimeUs max_cycle_us() const { return max_cycle_us_; }

  // Median / p99 of the recent window. Sorts the window in place: call after the loop.
  TaskSummary summarize(std::size_t i);

 private:
  TaskSpec specs_[config::kMaxTasks]{};
  TaskStats stats_[config::kMaxTasks]{};
  hal::TimeUs next_due_[config::kMaxTasks]{};
  std::size_t count_ = 0;
  hal::TimeUs base_period_ = 0;
  std::size_t window_ = 0;
  Arena* arena_ = nullptr;
  std::uint64_t cycles_ = 0;
  std::uint64_t late_cycles_ = 0;
  hal::TimeUs max_cycle_us_ = 0;
};

}  // namespace core
