#include "firmware/run/task_plan.hpp"

namespace firmware {

core::Status build_task_table(core::Arena& arena, core::MappingController& controller, core::TaskTable& table) {
  using C = core::MappingController;
  const core::TaskSpec specs[] = {
      {"sense", 10'000, 1'000, &C::sense_task, &controller},
      {"estimate", 10'000, 8'000, &C::estimate_task, &controller},
      // 10 ms: an exploration decision runs in bounded steps, one per cycle (core/explore).
      {"plan", 10'000, 3'000, &C::plan_task, &controller},
      {"control", 10'000, 1'000, &C::control_task, &controller},
      {"actuate", 10'000, 1'000, &C::actuate_task, &controller},
  };
  core::Status s = table.init(arena, kBasePeriodUs, kTimingWindow);
  for (const core::TaskSpec& spec : specs) {
    if (s != core::Status::kOk) break;
    s = table.add(spec);
  }
  return s;
}

}  // namespace firmware
