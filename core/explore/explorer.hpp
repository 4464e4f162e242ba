#pragma once
// Autonomous exploration (thesis ch. 3, travel cost of 4.2.1): integrates every scan into a
// coverage map, and whenever the robot needs a new goal, decides where to go next:
//
//   snapshot   freeze the coverage map into two planning grids: occupancy (for the travel cost)
//              and "explored" (entropy below epsilon, or seen n times for scan counting);
//   cost map   inflation by the robot's size and a Gaussian penalty near obstacles;
//   frontiers  explored free cells next to unexplored ones, grouped into regions;
//   travel     value iteration (Dijkstra) from the robot over the cost map;
//   gains      expected information gain of the candidate viewpoints (IG strategies only);
//   choose     the strategy's viewpoint, then the path by steepest descent on the travel cost.
//
// A decision runs as a state machine over several plan() calls with a fixed amount of work per
// call, so the control task keeps its deadline and the result does not depend on the machine's
// speed (the simulation stays deterministic). The robot keeps following its previous path while
// a decision runs.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/containers/fixed_vector.hpp"
#include "core/control/path_progress.hpp"
#include "core/control/waypoint_follower.hpp"
#include "core/explore/coverage_map.hpp"
#include "core/explore/gain_cache.hpp"
#include "core/explore/information_gain.hpp"
#include "core/explore/viewpoint_selection.hpp"
#include "core/memory/arena.hpp"
#include "core/plan/cost_map.hpp"
#include "core/plan/frontiers.hpp"
#include "core/plan/path_simplify.hpp"
#include "core/plan/plan_grid.hpp"
#include "core/plan/travel_cost.hpp"
#include "hal/time.hpp"

namespace core {

// When the coverage map takes scans. kContinuous: every scan, also while driving (a robot whose
// laser runs all the time). kAtViewpoints: only the measurement the robot takes before each
// decision, standing (thesis ch. 3's model, in which a strategy pays for every measurement;
// core/control/look_around.hpp).
enum class Measurement : std::uint8_t { kContinuous, kAtViewpoints };

constexpr const char* to_string(Measurement m) {
  return m == Measurement::kAtViewpoints ? "viewpoints" : "continuous";
}

struct ExploreParams {
  SelectionParams selection{};
  Measurement measurement = Measurement::kContinuous;
  CoverageParams coverage{};
  GainParams gain{.rays = 36, .max_range = 8.0};  // 10 degree rays: a quarter of a decision's gain time at 72
  CostParams cost{.robot_radius = 0.25, .safety_margin = 0.10};  // the collision check keeps 0.02 m
  FrontierParams frontier{};
  double entropy_threshold = 1.0;  // nats; a cell is explored below it (epsilon)
  // Beams are integrated into the coverage map up to this range (m): cells up to it are
  // observed as passed, a farther endpoint is not used. The firmware sets it to the gain's ray
  // range when exploring with the SLAM estimate (docs/exploration.md, "With SLAM").
  double coverage_range = 1e9;
  // The frontiers' value of a planning block: its occupancy (every observed cell) instead of the
  // highest coverage of its explored cells alone. With SLAM a misplaced scan crosses a wall's
  // surface and leaves certain free cells beside observed occupied ones in the same block, which
  // made free frontier cells inside the wall. Not with the true pose: there the block's weakly
  // observed cells at the edge of the seen area cut the frontier into several times more regions
  // (150-250 instead of 30-80 on the 40 m benchmark map), and the decisions ran into the
  // candidate capacity. The firmware turns it on when exploring with the SLAM estimate.
  bool frontier_block_occupancy = false;
  int count_n = 1;                 // scan counting: explored after this many observations
  double candidate_spacing = 1.0;  // m between evaluated viewpoints along one frontier region
  double viewpoint_search = 1.0;   // m; an unreachable frontier is viewed from the cheapest reachable cell this close that sees it (no obstacle between)
  double blacklist_radius = 0.5;   // m around a failed or visited target
  // "No longer changing", per frontier cell: when the robot arrives at a viewpoint for a frontier
  // cell it cannot stand on, and that cell was in the laser's field of view and is still a
  // frontier cell, the cells of its frontier region within look_range of it have been looked at
  // once more; after settle_looks looks a cell is settled, no longer a target, and does not keep
  // the map from counting as explored. With SLAM such frontiers lie under the surface of a wall
  // or outside the building, where a misplaced scan crossed the wall (docs/exploration.md).
  // 2 m: twice viewpoint_search, the distance from a viewpoint to the frontier cell it looks at.
  double look_range = 2.0;
  int settle_looks = 1;
  int max_blocked = 3;             // collision-check stops before a target is given up
  hal::TimeUs no_progress_timeout = 10'000'000;  // us without `progress_distance` less path to drive (PathProgress)
  double progress_distance = 0.3;  // m
  // The last resort of "no longer changing": the map's total entropy fell by less than
  // `stall_fraction` of itself within `stall_period` of exploring. Five minutes, not one: the
  // total counts every never-observed cell, so a minute's drive through mapped space to a far
  // frontier (90 s for the corridor world's 45 m) could fire it (corridor with SLAM ended at
  // 18.6 % that way); the frontier rules above end the runs, this only stops a robot that keeps
  // finding new targets without learning.
  hal::TimeUs stall_period = 300'000'000;
  double stall_fraction = 1e-4;
  // Planning-grid cells are blocks of plan_block x plan_block coverage cells (10 cm at 5 cm):
  // the travel cost and the frontiers do not need the map's resolution, and a block costs a
  // quarter of the time per decision.
  int plan_block = 2;
  // Work per plan() call (rows of the planning grid, Dijkstra expansions, gain evaluations).
  int rows_per_step = 48;
  std::size_t expansions_per_step = 30000;
  int gains_per_step = 6;
};

// kMeasuring (kAtViewpoints only): the next decision waits for the controller's measurement.
enum class ExploreState : std::uint8_t { kWaiting, kMeasuring, kDeciding, kDriving, kDone };

enum class Termination : std::uint8_t { kNone, kExplored, kNoReachableTarget, kEntropyNotChanging };

constexpr const char* to_string(Termination t) {
  switch (t) {
    case Termination::kNone: return "none";
    case Termination::kExplored: return "explored";  // no frontier left: every reachable cell below epsilon
    case Termination::kNoReachableTarget: return "no_reachable_target";
    case Termination::kEntropyNotChanging: return "entropy_not_changing";
  }
  return "unknown";
}

struct ExploreStats {
  std::uint64_t decisions = 0;
  std::uint64_t measurements = 0;        // kAtViewpoints: measurements taken (measurement_taken())
  std::uint64_t coverage_scans = 0;      // scans integrated into the coverage map
  std::uint64_t arrivals = 0;
  std::uint64_t blocked_replans = 0;     // the collision check stopped the robot
  std::uint64_t escape_replans = 0;      // the robot got out of an obstacle's clearance (replan())
  std::uint64_t no_progress_replans = 0;
  std::uint64_t explored_replans = 0;    // the target became explored on the way
  std::uint64_t no_path_replans = 0;     // a chosen target had no extractable path
  std::uint64_t blacklisted = 0;
  std::uint64_t blacklist_overwritten = 0;
  std::uint64_t candidates_dropped = 0;  // beyond kMaxExploreCandidates
  std::uint64_t frontier_cells_dropped = 0;
  std::uint64_t path_truncated = 0;      // a path longer than the waypoint capacity was cut
  std::uint64_t decision_times_dropped = 0;
  std::size_t last_frontier_cells = 0;
  std::size_t last_frontier_regions = 0;
  std::size_t settled_frontier_cells = 0;  // of last_frontier_cells (see ExploreParams::look_range)
  std::uint64_t looks = 0;                 // looks at frontier cells after arrivals (settle_after_arrival)
  std::size_t last_candidates = 0;
  std::size_t explored_cells = 0;        // entropy below epsilon, at the last snapshot
  std::size_t uncertain_cells = 0;       // observed, entropy at or above epsilon
  double total_entropy = 0.0;            // nats over the whole grid, at the last snapshot
  Termination termination = Termination::kNone;
};

class Explorer {
 public:
  // `meter` (optional) measures the decisions' execution time for the statistics; decisions
  // never depend on it.
  Status init(Arena& arena, const GridGeometry& geometry, const ExploreParams& params,
              hal::MonotonicClock* meter);

  // Estimate rate: one scan at the estimated pose (with kAtViewpoints, the measurement's scans only).
  void integrate(const hal::LaserScan& scan, const Pose2& pose, const BeamModelParams& beams);

  // kAtViewpoints: the explorer waits for a measurement at the robot's pose before it decides.
  // The controller takes it (integrate() with the measurement's scans), then reports it done;
  // a measurement covers the full circle around the robot.
  bool measurement_wanted() const { return state_ == ExploreState::kMeasuring; }
  void measurement_taken();

  // Plan rate. `path_done`: the follower reached the end of the current path. `blocked`: the
  // collision check stopped the robot this cycle. Returns true when it did work.
  bool step(hal::TimeUs now, const Pose2& pose, bool path_done, bool blocked);

  // The controller moved the robot out of a pose too close to an obstacle (core/control/
  // escape.hpp): decide again from where it stands, a decision under way included (it started
  // from the old pose). Not a blocked attempt: the block was the pose's fault, not the target's.
  void replan();

  // The controller is moving the robot for another reason (an escape): the time it takes does
  // not count against the target's no-progress timeout.
  void hold_progress(hal::TimeUs now) { last_progress_ = now; }

  // A new path is ready (once per decision); the follower takes it with path().
  bool take_new_path() {
    const bool n = new_path_;
    new_path_ = false;
    return n;
  }
  std::span<const Waypoint> path() const { return path_.span(); }
  bool has_target() const { return state_ == ExploreState::kDriving; }
  bool done() const { return state_ == ExploreState::kDone; }
  ExploreState state() const { return state_; }
  Waypoint target() const { return target_; }

  const CoverageMap& coverage() const { return coverage_; }
  // For tests that craft a map cell by cell (CoverageMap::observe); the loop uses integrate().
  CoverageMap& coverage_for_test() { return coverage_; }
  // The last decision's planning state (for tests and figures).
  const CostMap& cost_map() const { return cost_map_; }
  const TravelCost& travel() const { return travel_; }
  const FrontierFinder& frontiers() const { return frontiers_; }
  std::span<const std::uint8_t> explored_snapshot() const { return explored_cells_; }
  const GridGeometry& plan_geometry() const { return plan_; }
  std::span<const Candidate> candidates() const { return candidates_.span(); }
  const ExploreStats& stats() const { return stats_; }
  const ExploreParams& params() const { return params_; }
  // Execution time of each finished decision (us), in order; at most the window's capacity.
  std::span<const hal::TimeUs> decision_times() const { return decision_us_.first(decision_count_); }

 private:
  enum class Phase : std::uint8_t { kSnapshot, kCostMap, kFrontiers, kTravel, kCandidates, kGains, kChoose };

  // Starts a decision, or with kAtViewpoints first asks for the measurement it decides on.
  void decide();
  void start_decision();
  void run_phase(const Pose2& pose);
  void snapshot_rows();
  bool certain(CellIndex c) const;
  bool certain(int observations, double entropy) const;  // the same, from the cell's values
  bool block_explored(int px, int py) const;
  void settle_after_arrival();
  bool settled(int plan_cell) const { return looks_[static_cast<std::size_t>(plan_cell)] >= params_.settle_looks; }
  void collect_candidates(const Pose2& pose);
  bool add_candidate(int cell, const Pose2& pose);
  int cheapest_cell(const FrontierRegion& r, bool skip_blacklisted) const;
  int reachable_viewpoint_near(int cell) const;
  void finish_decision(const Pose2& pose);
  bool blacklisted(double x, double y) const;
  void blacklist(double x, double y);
  bool target_explored() const;
  void record_decision_time();
  double cell_x(int index) const;
  double cell_y(int index) const;

  ExploreParams params_{};
  GridGeometry plan_{};  // the planning grid's geometry
  hal::MonotonicClock* meter_ = nullptr;
  CoverageMap coverage_;
  std::span<std::uint8_t> occupancy_cells_{};  // snapshot for the cost map
  std::span<std::uint8_t> explored_cells_{};   // snapshot for the frontiers
  std::span<std::uint8_t> looks_{};            // per planning cell: times looked at while a frontier (saturating)
  // plan_block rows of the coverage map, read in bulk by the snapshot (CoverageMap::read_row).
  std::span<std::uint8_t> row_observations_{};
  std::span<float> row_entropy_{};
  std::span<float> row_mean_{};
  PlanGrid occupancy_grid_{};
  PlanGrid explored_grid_{};
  CostMap cost_map_;
  TravelCost travel_;
  FrontierFinder frontiers_;
  FixedVector<Candidate, config::kMaxExploreCandidates> candidates_;
  GainCache gain_cache_;
  int frontier_of_[config::kMaxExploreCandidates]{};  // the frontier cell each candidate views
  PlanPath path_cells_;
  FixedVector<Waypoint, config::kMaxWaypoints> path_;
  std::span<int> simplified_{};
  FixedVector<Waypoint, config::kMaxBlacklist> blacklist_;
  std::size_t blacklist_next_ = 0;
  std::span<hal::TimeUs> decision_us_{};
  std::size_t decision_count_ = 0;
  double checkpoint_entropy_ = -1.0;  // total entropy at checkpoint_time_ (-1: none yet)
  hal::TimeUs checkpoint_time_ = 0;

  ExploreState state_ = ExploreState::kWaiting;
  Phase phase_ = Phase::kSnapshot;
  int snapshot_row_ = 0;
  std::size_t next_gain_ = 0;
  double snapshot_entropy_ = 0.0;
  std::size_t snapshot_explored_ = 0;
  std::size_t snapshot_uncertain_ = 0;
  hal::TimeUs decision_elapsed_ = 0;
  bool new_path_ = false;
  bool have_scan_ = false;
  // The laser at the last integrated scan, and its field of view (relative to its heading).
  Pose2 sensor_{};
  double fov_min_ = 0.0;
  double fov_max_ = -1.0;  // empty until a scan with beams arrives
  bool look_pending_ = false;  // an arrival: settle_after_arrival() at the next frontier phase
  Pose2 look_sensor_{};        // the laser at the arrival
  int looked_frontier_ = -1;   // the frontier cell the arrival's target was chosen for

  Waypoint target_{};
  int target_cell_ = -1;
  int target_frontier_ = -1;
  bool path_truncated_ = false;
  int blocked_count_ = 0;
  double best_distance_ = 0.0;  // least remaining path length so far (progress_)
  PathProgress progress_;
  hal::TimeUs last_progress_ = 0;
  hal::TimeUs now_ = 0;
  ExploreStats stats_{};
};

}  // namespace core
