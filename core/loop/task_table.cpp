#include "core/loop/task_table.hpp"

#include <algorithm>

namespace core {

Status TaskTable::init(Arena& arena, hal::TimeUs base_period, std::size_t window) {
  if (base_period <= 0 || window == 0) return Status::kInvalidArgument;
  arena_ = &arena;
  base_period_ = base_period;
  window_ = window;
  count_ = 0;
  return Status::kOk;
}

Status TaskTable::add(const TaskSpec& spec) {
  if (arena_ == nullptr) return Status::kNotInitialized;
  if (count_ == config::kMaxTasks) return Status::kCapacityExceeded;
  if (spec.run == nullptr || spec.period <= 0 || spec.period % base_period_ != 0 || spec.budget <= 0) {
    return Status::kInvalidArgument;
  }
  TaskStats stats;
  stats.recent = arena_->carve<hal::TimeUs>(window_, "task_table");
  if (stats.recent.empty()) return Status::kCapacityExceeded;
  specs_[count_] = spec;
  stats_[count_] = stats;
  next_due_[count_] = 0;
  ++count_;
  return Status::kOk;
}

std::size_t TaskTable::run_cycle(hal::TimeUs now, hal::MonotonicClock& meter) {
  ++cycles_;
  std::size_t ran = 0;
  hal::TimeUs cycle_us = 0;  // the tasks' execution times summed
  for (std::size_t i = 0; i < count_; ++i) {
    if (now < next_due_[i]) continue;
    const TaskSpec& t = specs_[i];
    // Keep the phase fixed: a late cycle does not shift the schedule of later runs.
    next_due_[i] = next_due_[i] == 0 ? now + t.period : next_due_[i] + t.period;
    if (next_due_[i] <= now) next_due_[i] = now + t.period;
    const hal::TimeUs start = meter.now();
    const bool busy = t.run(t.context, now, t.period);
    const hal::TimeUs took = meter.now() - start;
    cycle_us += took;
    TaskStats& s = stats_[i];
    ++s.runs;
    s.max_us = std::max(s.max_us, took);
    if (took > t.budget) ++s.overruns;
    if (busy) {
      s.total_us += took;
      if (s.recent_count < s.recent.size()) {
        s.recent[s.recent_count++] = took;
      } else {
        s.recent[s.busy_runs % s.recent.size()] = took;
        ++s.recent_overwritten;
      }
      ++s.busy_runs;
    }
    ++ran;
  }
  max_cycle_us_ = std::max(max_cycle_us_, cycle_us);
  if (cycle_us > base_period_) ++late_cycles_;
  return ran;
}

TaskSummary TaskTable::summarize(std::size_t i) {
  TaskStats& s = stats_[i];
  TaskSummary out;
  out.max_us = s.max_us;
  if (s.busy_runs == 0) return out;
  out.mean_us = static_cast<double>(s.total_us) / static_cast<double>(s.busy_runs);
  const std::span<hal::TimeUs> w = s.recent.first(s.recent_count);
  std::sort(w.begin(), w.end());
  out.median_us = w[w.size() / 2];
  out.p99_us = w[std::min(w.size() - 1, (w.size() * 99) / 100)];
  return out;
}

}  // namespace core
