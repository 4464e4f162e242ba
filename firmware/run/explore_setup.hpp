#pragma once
// Exploration parameters for a run: core::ExploreParams' defaults (docs/exploration.md) with the
// strategy, weights and thresholds from the command line, and the robot's size.
#include "core/explore/explorer.hpp"
#include "firmware/cli/options.hpp"

namespace firmware {

core::ExploreParams explore_params(const Options& options, double robot_radius);

}  // namespace firmware
