#pragma once
// summary.json: what a run did, how long each task took, what memory it reserved and used, and
// every fault it counted (DESIGN.md section 6). Written after the loop.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/controller/mapping_controller.hpp"
#include "core/loop/task_table.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/can/odrive_base.hpp"
#include "drivers/gpio/gpio_devices.hpp"
#include "drivers/serial/serial_laser.hpp"
#include "firmware/cli/options.hpp"
#include "sim_hal/replay/carmen_parser.hpp"
#include "sim_hal/score/explore_score.hpp"
#include "sim_hal/score/map_score.hpp"

namespace firmware {

// What only a simulated run knows: the truth.
struct SimFacts {
  double distance_m = 0.0;
  std::uint32_t collisions = 0;
  sim::MapScore score{};
  core::Pose2 true_pose{};
  core::Pose2 estimated_pose{};
  std::uint64_t truth_poses_dropped = 0;  // truth.txt: scans beyond the reserved capacity
  std::optional<sim::ExploreScore> explore;  // --mode explore
  // The same against the explorer's coverage map (with SLAM the scored map is the SLAM map's
  // best particle; this tells what exploration found from what that map kept).
  std::optional<sim::ExploreScore> explore_coverage;
};

// What only a replayed log has: its parser's counts.
struct ReplayFacts {
  std::string log;
  replay::ParserStats parser{};
  std::uint64_t out_of_order = 0;
  std::uint64_t skipped_gaps = 0;  // stretches of log time without records that were jumped over
  double skipped_s = 0.0;
};

// A transition of the controller's stop causes from none to some (--hal linux).
struct StopEvent {
  hal::TimeUs raised_us = 0;        // run time of the cycle that raised it
  std::uint32_t causes = 0;         // core::StopCause bits at that cycle
  double v_before = 0.0;            // command of the cycle before (m/s, rad/s)
  double w_before = 0.0;
  std::int32_t zero_after_cycles = -1;  // cycles from raising to a zero command written (0: same cycle)
  hal::TimeUs cleared_us = -1;      // run time at which every cause had cleared (-1: never)
};

// What only the real devices know: their fault counters (docs/drivers.md).
struct LinuxFacts {
  std::string can;
  std::string laser;
  std::string estop_source;  // gpio | file | software
  std::string gpio;
  std::vector<std::string> warnings;
  drivers::CanBusCounters bus{};
  drivers::OdriveBusCounters odrive_bus{};
  drivers::OdriveNodeCounters nodes[2]{};
  bool node_faulted[2]{};
  int node_ids[2]{};
  drivers::SerialLaserCounters laser_counters{};
  std::string laser_state;
  std::string laser_last_error;
  drivers::GpioCounters gpio_counters{};
  std::uint64_t led_cycles[4]{};  // off, solid, slow_blink, fast_blink
  std::uint64_t lag_skips = 0;
  std::uint64_t skipped_cycles = 0;
  std::vector<StopEvent> stop_events;
  std::uint64_t stop_events_dropped = 0;
};

struct RunFacts {
  const Options* options = nullptr;
  std::string source;  // world name or log path
  double simulated_s = 0.0;
  double wall_s = 0.0;
  std::uint64_t allocations_after_init = 0;
  std::string end_reason;  // "tour_complete" | "exploration_done" | "duration" | "log_end" | ...
  std::optional<SimFacts> sim;
  std::optional<ReplayFacts> replay;
  std::optional<LinuxFacts> linux_devices;
};

bool write_summary(const std::string& path, const RunFacts& facts, core::TaskTable& tasks,
                   const core::MappingController& controller, const core::Arena& arena, std::string& error);

}  // namespace firmware
