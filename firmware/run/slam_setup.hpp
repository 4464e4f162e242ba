#pragma once
// SLAM parameters for a run: the defaults of core::RbpfParams (GMapping's, docs/parameters.md),
// the particle count and seed from the command line, and a map extent centred on the start.
#include "core/slam/rbpf.hpp"
#include "firmware/cli/options.hpp"

namespace firmware {

// The default SLAM map: 100 m x 100 m (kMaxMapCellsPerAxis cells rounded to 64 patches at 5 cm is
// 102.4 m) centred on the start pose; the default trajectory-node pool; the default patch pool,
// raised to 350 patches per particle (capped at kMaxSlamPatches) for large filters.
core::RbpfParams slam_params(const Options& options, const core::Pose2& start, double usable_range);

}  // namespace firmware
