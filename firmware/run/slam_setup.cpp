#include "firmware/run/slam_setup.hpp"

#include <algorithm>

#include "core/config.hpp"
#include "firmware/run/map_extent.hpp"

namespace firmware {

core::RbpfParams slam_params(const Options& o, const core::Pose2& start, double usable_range) {
  core::RbpfParams p;
  p.particles = static_cast<std::size_t>(o.particles);
  p.seed = o.seed;
  p.start = start;
  p.matcher.usable_range = usable_range;
  p.beams.usable_range = usable_range;
  p.observation_gain = o.observation_gain;
  p.matcher.min_endpoint_spacing = o.match_spacing;
  p.plausible_sigmas = o.match_bound;
  using Guide = core::RbpfParams::HeadingGuide;
  p.heading_guide = o.heading_guide == "none" ? Guide::kNone : o.heading_guide == "best" ? Guide::kBest : Guide::kLineage;
  p.follower_match = o.follower_match == "align" ? core::RbpfParams::FollowerMatch::kAlign
                                                 : core::RbpfParams::FollowerMatch::kSearch;
  p.proposal_samples = o.proposal_samples == "split" ? core::RbpfParams::ProposalSamples::kSplit
                                                     : core::RbpfParams::ProposalSamples::kGrid;
  if (o.start_heading == "climb") {
    // Measured together: the climbed start alone lost a Killian seed through a failed match.
    p.matcher.climb_start_heading = true;
    p.matcher.min_matched_fraction = 0.05;
  }
  if (o.fallback_noise) {
    const std::array<double, 4>& f = *o.fallback_noise;
    p.fallback_motion.srr = f[0];
    p.fallback_motion.srt = f[1];
    p.fallback_motion.str = f[2];
    p.fallback_motion.stt = f[3];
  }
  const int patches = o.map_size_m ? map_patches_for(*o.map_size_m).value_or(0) : core::config::kDefaultMapPatchesPerAxis;
  const auto [cx, cy] = o.map_centre.value_or(std::make_pair(start.x, start.y));
  p.map_geometry = square_map(cx, cy, patches);
  // Right after resampling every particle clones the ~150 patches a scan touches, on top of the
  // maps: at 50 particles the peak was 292 patches per particle on Intel and 384 on CSAIL's
  // 361-beam scans, so 480 per particle leaves a margin. The 30-particle default
  // keeps the default pool (14500, under 64 MiB reserved); larger filters get what they need, up
  // to the compile-time cap.
  // A map larger than the default holds more of the building, and the lineages keep their own
  // copies of the long stretches since they last merged: the patches needed grow with the extra
  // extent and faster than the particle count. MIT Killian on its 272 m map peaked at 24119
  // patches with 30 particles and 72010-103044 with 80 (observation gain 3). So the extra
  // extent's patches times (particles / 40) x (particles / 30): three quarters of them at 30
  // particles (33003 on Killian), the cap at 80. The pool is carved and zeroed at init, so what
  // it reserves is resident. The default extent adds nothing.
  const std::size_t map_patches = static_cast<std::size_t>(patches) * static_cast<std::size_t>(patches);
  const std::size_t default_patches =
      static_cast<std::size_t>(core::config::kDefaultMapPatchesPerAxis) * core::config::kDefaultMapPatchesPerAxis;
  const std::size_t extra =
      map_patches > default_patches ? (map_patches - default_patches) * p.particles * p.particles / 1200 : 0;
  const std::size_t wanted = 480 * p.particles + extra;
  if (wanted > p.patch_pool_size) p.patch_pool_size = std::min(wanted, core::config::kMaxSlamPatches);
  // Each particle carves two patch-handle tables of the map's extent (4 bytes per patch): 0.9 MiB
  // at the default 30 particles and 102.4 m, 17.6 MiB at 80 particles and 272 m, 64 MiB at 128
  // particles and the largest map. Where pool and tables would not fit the arena, the pool takes
  // what is left, so the run starts with fewer patches (an update that could exhaust them is
  // refused and counted) instead of failing at init.
  const std::size_t tables = 2 * p.particles * map_patches * sizeof(core::PatchHandle);
  // Per pool patch: its cells, full-cell bits, reference count and free-list entry, and Rbpf's
  // one clone-count byte.
  const std::size_t per_patch = core::SlamPatchPool::bytes_per_patch() + 1;
  const std::size_t room = core::config::kArenaBytes - kSlamArenaReserveBytes;
  const std::size_t fits = tables < room ? (room - tables) / per_patch : 0;
  p.patch_pool_size = std::min(p.patch_pool_size, fits);
  return p;
}

}  // namespace firmware
