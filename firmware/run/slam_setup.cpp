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
  // maps: at 50 particles the peak was 292 patches per particle on Intel and 384 on CSAIL's
  // 361-beam scans, so 500 per particle leaves a margin. The 30-particle default
  // keeps the default pool (under 64 MiB reserved); larger filters get what they need, up to the
  // compile-time cap.
  const std::size_t wanted = 500 * p.particles;
  if (wanted > p.patch_pool_size) p.patch_pool_size = std::min(wanted, core::config::kMaxSlamPatches);
  return p;
}

}  // namespace firmware
