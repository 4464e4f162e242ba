#pragma once
// The one place where every capacity of the onboard controller is fixed at compile time.
//
// A run-time configuration may ask for less than these limits, never more: asking for more is a
// start-up error (see firmware/cli). All storage sized from these constants is carved once at init
// from the arena (core/memory/arena.hpp); nothing is allocated after that.
#include <cstddef>
#include <cstdint>

namespace core::config {

// --- Laser ---------------------------------------------------------------------------------------
// Hokuyo UTM-30LX streams 1081 beams; SICK LMS2xx at most 721; both fit.
inline constexpr std::size_t kMaxBeams = 1081;

// --- Grid maps -----------------------------------------------------------------------------------
// Maps are tiled into square patches; a map is a table of patch handles (copy-on-write in SLAM).
inline constexpr int kPatchSideLog2 = 5;  // 32 x 32 cells per patch
inline constexpr int kPatchSide = 1 << kPatchSideLog2;
inline constexpr int kPatchCells = kPatchSide * kPatchSide;
// Largest map extent in patches per axis: 256 * 32 = 8192 cells = 409.6 m at 5 cm (MIT Killian
// Court spans 234 m x 206 m). Only a bound: what a map reserves (its patch-handle table, 4 bytes
// per patch of its extent) follows the run-time extent, so raising this costs nothing by default.
inline constexpr int kMaxMapPatchesPerAxis = 256;
inline constexpr int kMaxMapCellsPerAxis = kMaxMapPatchesPerAxis * kPatchSide;
// The SLAM map's extent when the command line names none: 64 patches = 102.4 m at 5 cm.
inline constexpr int kDefaultMapPatchesPerAxis = 64;
// Patches in the pool of one known-pose map: every patch of a 128 x 128-patch extent (204.8 m
// square at 5 cm). Known-pose pools are sized to their map's extent, so a larger one is refused.
inline constexpr std::size_t kMaxPatches = 16384;

// --- Particle filter (issue 3) -------------------------------------------------------------------
inline constexpr std::size_t kMaxParticles = 128;
// Patches shared by all particles' maps (4232 bytes each): the default run uses 14500
// (docs/memory.md); larger filters and maps take more up to this cap (firmware/run/slam_setup.cpp).
// MIT Killian at 80 particles on its 272 m map peaks at 72010 (observation gain 3; at 65536 it
// refused 1113-1471 of its updates).
inline constexpr std::size_t kMaxSlamPatches = 131072;
// Poses evaluated around the matched mode for the improved proposal: at most 5 per axis.
inline constexpr int kMaxProposalStepsPerSide = 2;
inline constexpr std::size_t kMaxProposalSamples = 125;

// --- Trajectory and route ------------------------------------------------------------------------
// Poses logged for trajectory.txt: one per processed scan; 10 Hz for about 3.6 hours.
inline constexpr std::size_t kMaxLoggedPoses = 131072;
inline constexpr std::size_t kMaxWaypoints = 256;

// --- Exploration (issue 5) ---------------------------------------------------------------------
// Coverage histograms (thesis 3.2): at most this many coverage bins per cell (11 by default).
inline constexpr int kMaxCoverageBins = 16;
// Dense grids of exploration (coverage map, planning snapshot, cost map, travel cost): at most
// 1024 x 1024 cells = 51.2 m x 51.2 m at 5 cm. Larger maps are refused at init, never truncated.
inline constexpr std::size_t kMaxExploreCells = std::size_t{1} << 20;
// Frontier cells kept per decision (the rest are counted as dropped) and regions they form.
inline constexpr std::size_t kMaxFrontierCells = 65536;
inline constexpr std::size_t kMaxFrontierRegions = 1024;
// Candidate viewpoints per decision (one per frontier region at least), and of those the ones
// whose expected information gain is evaluated (ray casting is the costly part of a decision).
inline constexpr std::size_t kMaxExploreCandidates = 256;
inline constexpr std::size_t kMaxGainCandidates = 64;
// Cells of one planned path (steepest descent), and targets remembered as unreachable.
inline constexpr std::size_t kMaxPathCells = 8192;
inline constexpr std::size_t kMaxBlacklist = 128;

// --- Control loop --------------------------------------------------------------------------------
inline constexpr std::size_t kMaxTasks = 8;

// --- Memory --------------------------------------------------------------------------------------
// The arena from which all core storage is carved at init. Virtual until touched on Linux.
// 640 MiB: room for 80-particle SLAM on a 272 m map (88008 patches, 355 MiB, and 18 MiB of
// patch-handle tables: 377 MiB reserved for MIT Killian). Only what a configuration carves is
// ever touched (the default: 63 MiB).
inline constexpr std::size_t kArenaBytes = std::size_t{640} << 20;
inline constexpr std::size_t kMaxArenaModules = 16;

}  // namespace core::config
