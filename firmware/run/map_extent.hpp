#pragma once
// The SLAM map's extent from the command line: a square of --map-size metres (default 102.4 m)
// centred on --map-centre (default: the start pose), rounded up to whole patches. Only the
// extent is a run-time choice; its largest value is core/config.hpp kMaxMapCellsPerAxis, and
// each particle reserves a patch-handle table of the extent's patches (4 bytes each, two per
// particle), so a larger map costs table memory, never a larger default.
#include <optional>
#include <string>

#include "core/config.hpp"
#include "core/grid/grid_geometry.hpp"
#include "core/math/pose2.hpp"

namespace firmware {

// Cells of every map the firmware builds outside the simulator (docs/parameters.md).
inline constexpr double kMapResolution = 0.05;
inline constexpr double kPatchSizeM = core::config::kPatchSide * kMapResolution;  // 1.6 m
inline constexpr double kMaxMapSizeM = core::config::kMaxMapCellsPerAxis * kMapResolution;  // 409.6 m
inline constexpr double kDefaultMapSizeM = core::config::kDefaultMapPatchesPerAxis * kPatchSizeM;  // 102.4 m

// Patches per axis for a square side of `metres`, rounded up to whole patches; nullopt when the
// value is not finite, not positive, or larger than kMaxMapSizeM.
std::optional<int> map_patches_for(double metres);

// The square map of `patches` per axis centred on (centre_x, centre_y), in the map frame.
core::GridGeometry square_map(double centre_x, double centre_y, int patches);

// "" when the start pose lies inside the map, else the start-up error to print (a --map-centre
// that leaves the start outside would map nothing).
std::string start_outside_map(const core::GridGeometry& map, const core::Pose2& start);

}  // namespace firmware
