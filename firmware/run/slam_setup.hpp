#pragma once
// SLAM parameters for a run: the defaults of core::RbpfParams (GMapping's, docs/parameters.md),
// the particle count and seed from the command line, and a map extent centred on the start.
#include "core/slam/rbpf.hpp"
#include "firmware/cli/options.hpp"

namespace firmware {

// The SLAM map: a square of --map-size metres (default 102.4 m: 64 patches at 5 cm) centred on
// --map-centre or else the start pose (firmware/run/map_extent.hpp); an invalid size gives an
// empty geometry, which Rbpf::init refuses. The default trajectory-node pool; the patch pool:
// the default 14500, 480 per particle for large filters, capped at kMaxSlamPatches and at what
// the arena holds beside the particles' patch-handle tables (a large map at many particles).
core::RbpfParams slam_params(const Options& options, const core::Pose2& start, double usable_range);

// Particles whose proposals (then maps) one estimate run computes, on the robot and in the
// simulator: a 30-particle update (8.4 ms on Intel, 11-31 ms at its largest exploring the three
// worlds) spans six 10 ms cycles, three for the proposals and three for the maps, at most 3.3-5 ms
// each, inside the estimate task's 8 ms budget (docs/benchmarks/slam.md, "The update in bounded
// steps"). Replay runs as fast as it can, so there an update takes one run
// (--slam-particles-per-cycle 0), and the estimate task's time per run is the time per update.
inline constexpr int kDefaultSlamParticlesPerCycle = 10;
inline std::size_t slam_particles_per_cycle(const Options& options, bool replay) {
  return static_cast<std::size_t>(options.slam_particles_per_cycle.value_or(replay ? 0 : kDefaultSlamParticlesPerCycle));
}

// Arena bytes kept for every SLAM carve except the patch pool and the patch-handle tables:
// trajectory nodes 2.75 MiB, matcher cache 0.2 MiB, task table 0.6 MiB, Rbpf's scratch (one byte
// per patch of the map: 64 KiB at 409.6 m): 3.7 MiB at the defaults, 3.8 MiB at most.
inline constexpr std::size_t kSlamArenaReserveBytes = std::size_t{5} << 20;

}  // namespace firmware
