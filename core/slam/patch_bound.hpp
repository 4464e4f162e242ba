#pragma once
// A cheap upper bound on the map patches one scan writes, for the SLAM update's capacity check
// (Rbpf::enough_capacity()): when even this many patches would fit in the pool, the exact count,
// which traces every beam at every particle's pose, is not needed.
#include <cstddef>
#include <span>

#include "core/grid/grid_geometry.hpp"
#include "core/map/beam_model.hpp"
#include "core/math/pose2.hpp"
#include "hal/laser.hpp"

namespace core {

// At least the number of distinct patches (cells of `patch_grid`) the scan's beam segments
// (beam_segment()) cross from each of `poses`, summed over the poses; one sine and cosine per
// pose.
std::size_t touched_patches_bound(const hal::LaserScan& scan, std::span<const Pose2> poses, const BeamModelParams& beams,
                                  const GridGeometry& patch_grid);

}  // namespace core
