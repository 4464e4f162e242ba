#include "firmware/run/slam_setup.hpp"

#include <algorithm>

#include "core/config.hpp"

namespace firmware {

core::RbpfParams slam_params(const Options& o, const core::Pose2& start, double usable_range) {
  core::RbpfParams p;
  p.particles = static_cast<std::size_t>(o.particles);
  p.seed = o.seed;
  p.start = start;
  p.matcher.usable_range = usable_range;
  p.beams.usable_range = usable_range;
  const int cells = core::config::kMaxMapCellsPerAxis;
  const double res = 0.05;
  p.map_geometry = {start.x - cells * res / 2.0, start.y - cells * res / 2.0, res, cells, cells};
  // Right after resampling every particle clones the ~150 patches a scan touches, on top of the
  // maps: about 350 patches per particle at the peak (Intel and CSAIL). The 30-particle default
  // keeps the default pool (under 64 MiB reserved); larger filters get what they need, up to the
  // compile-time cap.
  const std::size_t wanted = 350 * p.particles;
  if (wanted > p.patch_pool_size) p.patch_pool_size = std::min(wanted, core::config::kMaxSlamPatches);
  return p;
}

}  // namespace firmware
