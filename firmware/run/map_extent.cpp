#include "firmware/run/map_extent.hpp"

#include <cmath>

namespace firmware {

std::optional<int> map_patches_for(double metres) {
  if (!std::isfinite(metres) || metres <= 0.0 || metres > kMaxMapSizeM) return std::nullopt;
  // 102.4 / 1.6 is 64 only up to rounding: a relative tolerance keeps an exact multiple from
  // being rounded up to one more patch.
  const int patches = static_cast<int>(std::ceil(metres / kPatchSizeM * (1.0 - 1e-12)));
  return patches < 1 ? 1 : patches;
}

core::GridGeometry square_map(double centre_x, double centre_y, int patches) {
  const int cells = patches * core::config::kPatchSide;
  const double half = cells * kMapResolution / 2.0;
  return {centre_x - half, centre_y - half, kMapResolution, cells, cells};
}

std::string start_outside_map(const core::GridGeometry& map, const core::Pose2& start) {
  if (map.contains(map.cell_of(start.x, start.y))) return "";
  return "the start pose (" + std::to_string(start.x) + ", " + std::to_string(start.y) +
         ") lies outside the map (--map-size / --map-centre)";
}

}  // namespace firmware
