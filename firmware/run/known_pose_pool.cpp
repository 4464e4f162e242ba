#include "firmware/run/known_pose_pool.hpp"

#include "core/config.hpp"

namespace firmware {

std::string known_pose_pool(const Options& o, core::ControllerConfig& cc) {
  if (cc.estimator == core::Estimator::kRbpfSlam) {
    cc.patch_pool_size = 0;
    return "";
  }
  const std::size_t patches = static_cast<std::size_t>(cc.map_geometry.width / core::config::kPatchSide) *
                              static_cast<std::size_t>(cc.map_geometry.height / core::config::kPatchSide);
  if (patches > core::config::kMaxPatches) {
    return std::string(o.map_size_m ? "--map-size: " : "") + "a known-pose map of " + std::to_string(patches) +
           " patches exceeds the pool capacity of " + std::to_string(core::config::kMaxPatches) +
           " (core/config.hpp kMaxPatches: 204.8 m square at 5 cm; --mode slam allows up to the compile-time extent)";
  }
  cc.patch_pool_size = patches;
  return "";
}

}  // namespace firmware
