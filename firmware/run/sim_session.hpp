#pragma once
// One simulated robot with its controller and task table, composed exactly as the onboard binary
// runs it. The binary drives it to the end of the run; tests drive it cycle by cycle.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/controller/mapping_controller.hpp"
#include "core/loop/task_table.hpp"
#include "drivers/clock/linux_monotonic_clock.hpp"
#include "firmware/cli/options.hpp"
#include "firmware/run/scenario.hpp"
#include "sim_hal/robot/sim_robot.hpp"
#include "sim_hal/score/explore_score.hpp"
#include "sim_hal/score/map_score.hpp"

namespace firmware {

// The simulated run's length: --duration, else 1800 s exploring and 300 s otherwise.
inline double sim_duration_s(const Options& o) { return o.duration_s.value_or(o.mode == Mode::kExplore ? 1800.0 : 300.0); }

class SimSession {
 public:
  // Loads the world and carves every buffer from `arena`, which is sealed on success.
  // Returns "" or the message for exit status 2.
  std::string init(const Options& options, core::Arena& arena);

  // One base tick: physics step, then one task-table cycle at the new simulated time.
  void cycle();
  // The tour is complete and the robot has come to rest.
  bool tour_complete() const;

  hal::TimeUs now() const { return robot_.now(); }
  // The estimator's map scored against the world (SLAM: the best particle's map).
  sim::MapScore score() const;
  // --mode explore: how much of the reachable free space the map holds (after the loop).
  sim::ExploreScore explore_score() const;
  // The same with the coverage map as the map: a cell is free when its entropy is below the
  // threshold and its mean coverage below 0.25 (the frontiers' free test).
  sim::ExploreScore coverage_explore_score() const;

  // The true pose at every scan's stamp (truth.txt), up to the capacity reserved at init for
  // the run's duration; scans beyond it are counted.
  static constexpr std::size_t kMaxTruthPoses = std::size_t{1} << 20;
  std::span<const core::StampedPose> truth() const { return truth_; }
  std::uint64_t truth_dropped() const { return truth_dropped_; }

  sim::SimRobot& robot() { return robot_; }
  core::MappingController& controller() { return controller_; }
  core::TaskTable& tasks() { return tasks_; }
  const Scenario& scenario() const { return scenario_; }

 private:
  // The estimator's map as cell classes (SLAM: the best particle's).
  std::function<core::CellClass(core::CellIndex)> classifier() const;

  void record_truth();

  Scenario scenario_;
  std::vector<core::StampedPose> truth_;
  std::uint64_t truth_casts_ = 0, truth_dropped_ = 0;
  std::vector<std::uint8_t> seen_;
  sim::SimRobot robot_;
  core::MappingController controller_;
  core::TaskTable tasks_;
  drivers::LinuxMonotonicClock wall_;
};

}  // namespace firmware
