#include "firmware/run/explore_setup.hpp"

namespace firmware {

static core::Strategy strategy_of(const std::string& name) {
  if (name == "cl") return core::Strategy::kClosest;
  if (name == "ig") return core::Strategy::kInfoGain;
  if (name == "ig_win") return core::Strategy::kInfoGainWindow;
  if (name == "count") return core::Strategy::kScanCount;
  return core::Strategy::kInfoGainClosest;
}

core::ExploreParams explore_params(const Options& o, double robot_radius) {
  core::ExploreParams p;
  p.selection.strategy = strategy_of(o.strategy);
  p.selection.alpha = o.alpha;
  p.count_n = o.count_n;
  p.measurement = o.measure == "viewpoints" ? core::Measurement::kAtViewpoints : core::Measurement::kContinuous;
  p.entropy_threshold = o.entropy_threshold;
  p.cost.robot_radius = robot_radius;
  // With the SLAM estimate, far beams are cut at the gain's ray range, and a block is free for
  // the frontiers only if all its observed cells are (docs/exploration.md, "With SLAM").
  if (o.explore_pose == "slam") {
    p.coverage_range = p.gain.max_range;
    p.frontier_block_occupancy = true;
  }
  return p;
}

}  // namespace firmware
