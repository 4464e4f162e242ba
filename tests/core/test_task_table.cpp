#include <catch2/catch.hpp>

#include <vector>

#include "core/loop/task_table.hpp"

namespace {
// A fake meter: each call advances by `step` us, so every task "takes" step us.
struct FakeMeter final : hal::MonotonicClock {
  hal::TimeUs t = 0;
  hal::TimeUs step = 100;
  hal::TimeUs now() override { return t += step; }
};
struct Recorder {
  std::vector<int> order;
};
bool task_a(void* c, hal::TimeUs, hal::TimeUs) {
  static_cast<Recorder*>(c)->order.push_back(1);
  return true;
}
bool task_b(void* c, hal::TimeUs, hal::TimeUs) {
  static_cast<Recorder*>(c)->order.push_back(2);
  return false;  // idle: counted, not timed
}
// A 10 ms table with a busy task every cycle ("fast") and an idle one every third ("slow").
struct TwoTasks {
  std::vector<std::byte> buffer = std::vector<std::byte>(1 << 16);
  core::Arena arena{buffer};
  core::TaskTable table;
  Recorder rec;
  TwoTasks(hal::TimeUs fast_budget, hal::TimeUs slow_budget) {
    REQUIRE(table.init(arena, 10'000, 64) == core::Status::kOk);
    REQUIRE(table.add({"fast", 10'000, fast_budget, &task_a, &rec}) == core::Status::kOk);
    REQUIRE(table.add({"slow", 30'000, slow_budget, &task_b, &rec}) == core::Status::kOk);
  }
};
}  // namespace

TEST_CASE("task table runs due tasks in table order at their rates and counts overruns", "[loop]") {
  TwoTasks t(1'000, 50);
  core::TaskTable& table = t.table;
  const Recorder& rec = t.rec;
  FakeMeter meter;
  for (hal::TimeUs now = 0; now < 90'000; now += 10'000) table.run_cycle(now, meter);
  CHECK(table.stats(0).runs == 9);
  CHECK(table.stats(1).runs == 3);
  CHECK(rec.order[0] == 1);
  CHECK(rec.order[1] == 2);  // same cycle, table order
  CHECK(table.stats(0).overruns == 0);
  CHECK(table.stats(1).overruns == 3);  // 100 us against a 50 us budget
  CHECK(table.stats(1).busy_runs == 0);
  CHECK(table.summarize(1).median_us == 0);  // idle runs stay out of the window
  CHECK(table.stats(0).busy_runs == 9);
  const core::TaskSummary s = table.summarize(0);
  CHECK(s.median_us == 100);
  CHECK(s.max_us == 100);
}

TEST_CASE("task table counts the cycles whose tasks together outlast the base period", "[loop]") {
  TwoTasks t(8'000, 8'000);
  core::TaskTable& table = t.table;
  FakeMeter meter;
  meter.step = 6'000;  // every run takes 6 ms: within each task's budget, but two exceed a cycle
  for (hal::TimeUs now = 0; now < 90'000; now += 10'000) table.run_cycle(now, meter);
  CHECK(table.stats(0).overruns == 0);
  CHECK(table.stats(1).overruns == 0);
  CHECK(table.cycles() == 9);
  CHECK(table.late_cycles() == 3);  // the cycles in which "slow" runs too
  CHECK(table.max_cycle_us() == 12'000);
}

TEST_CASE("task table rejects periods off the base tick, and overflow of the table", "[loop]") {
  std::vector<std::byte> buffer(1 << 20);
  core::Arena arena(buffer);
  core::TaskTable table;
  REQUIRE(table.init(arena, 10'000, 8) == core::Status::kOk);
  Recorder rec;
  CHECK(table.add({"odd", 15'000, 1'000, &task_a, &rec}) == core::Status::kInvalidArgument);
  CHECK(table.add({"null", 10'000, 1'000, nullptr, &rec}) == core::Status::kInvalidArgument);
  for (std::size_t i = 0; i < core::config::kMaxTasks; ++i) {
    CHECK(table.add({"t", 10'000, 1'000, &task_a, &rec}) == core::Status::kOk);
  }
  CHECK(table.add({"t", 10'000, 1'000, &task_a, &rec}) == core::Status::kCapacityExceeded);
}
