#pragma once
// The patch pool of known-pose mapping (one occupancy and one reflection map) for a run whose
// map extent comes from the command line (--hal replay, --hal linux).
#include <string>

#include "core/controller/mapping_controller.hpp"
#include "firmware/cli/options.hpp"

namespace firmware {

// Known-pose mapping keeps one map, so a patch for every patch of its extent suffices; an extent
// of more than core::config::kMaxPatches patches (204.8 m square at 5 cm) is a start-up error.
// SLAM carves no known-pose pool (its particles share core::RbpfParams::patch_pool_size): 0.
// Returns "" or the message to print.
std::string known_pose_pool(const Options& options, core::ControllerConfig& config);

}  // namespace firmware
