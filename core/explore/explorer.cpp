#include "core/explore/explorer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace core {
namespace {

// Finished decisions whose execution time is kept for the statistics (about 2 h at one per s).
constexpr std::size_t kMaxDecisionTimes = 8192;

}  // namespace

Status Explorer::init(Arena& arena, const GridGeometry& geometry, const ExploreParams& params,
                      hal::MonotonicClock* meter) {
  if (geometry.width <= 0 || geometry.height <= 0) return Status::kInvalidArgument;
  const std::size_t cells = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  if (cells > config::kMaxExploreCells) return Status::kCapacityExceeded;
  if (params.count_n < 1 || params.count_n > 255 || !(params.entropy_threshold > 0.0) ||
      params.rows_per_step < 1 || params.expansions_per_step < 1 || params.gains_per_step < 1 ||
      params.stall_period <= 0 || !(params.candidate_spacing > 0.0) || !(params.blacklist_radius >= 0.0) ||
      !(params.coverage_range > 0.0) || !(params.look_range >= 0.0) || params.settle_looks < 1 ||
      params.settle_looks > 255) {
    return Status::kInvalidArgument;
  }
  params_ = params;
  meter_ = meter;
  // The planning grid: blocks of plan_block x plan_block coverage cells, aligned with the map.
  const int f = params.plan_block;
  if (f < 1 || f > 8) return Status::kInvalidArgument;
  plan_ = {geometry.origin_x, geometry.origin_y, geometry.resolution * f, (geometry.width + f - 1) / f,
           (geometry.height + f - 1) / f};
  Status s = coverage_.init(arena, geometry, params.coverage);
  if (s != Status::kOk) return s;
  const std::size_t plan_cells = static_cast<std::size_t>(plan_.width) * static_cast<std::size_t>(plan_.height);
  occupancy_cells_ = arena.carve<std::uint8_t>(plan_cells, "explore_snapshot");
  explored_cells_ = arena.carve<std::uint8_t>(plan_cells, "explore_snapshot");
  looks_ = arena.carve<std::uint8_t>(plan_cells, "frontiers");
  if (looks_.empty()) return Status::kCapacityExceeded;
  std::fill(looks_.begin(), looks_.end(), std::uint8_t{0});
  const std::size_t block_rows = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(f);
  row_observations_ = arena.carve<std::uint8_t>(block_rows, "explore_snapshot");
  row_entropy_ = arena.carve<float>(block_rows, "explore_snapshot");
  row_mean_ = arena.carve<float>(block_rows, "explore_snapshot");
  if (row_observations_.empty() || row_entropy_.empty() || row_mean_.empty()) return Status::kCapacityExceeded;
  simplified_ = arena.carve<int>(config::kMaxWaypoints + 1, "explore_path");
  decision_us_ = arena.carve<hal::TimeUs>(kMaxDecisionTimes, "explore_path");
  if (occupancy_cells_.empty() || explored_cells_.empty() || simplified_.empty() || decision_us_.empty()) {
    return Status::kCapacityExceeded;
  }
  occupancy_grid_ = {plan_.width, plan_.height, plan_.resolution, occupancy_cells_};
  explored_grid_ = {plan_.width, plan_.height, plan_.resolution, explored_cells_};
  if ((s = cost_map_.init(arena, plan_cells)) != Status::kOk) return s;
  if ((s = travel_.init(arena, plan_cells)) != Status::kOk) return s;
  if (needs_gain(params.selection.strategy) && (s = gain_cache_.init(arena, params.gain.rays)) != Status::kOk) return s;
  return frontiers_.init(arena, plan_cells);
}

void Explorer::integrate(const hal::LaserScan& scan, const Pose2& pose, const BeamModelParams& beams) {
  // A far endpoint placed with a slightly wrong heading lands beside its wall, and the beam
  // before it crosses the wall: cut where that error stays small (coverage_range).
  BeamModelParams b = beams;
  if (b.usable_range > params_.coverage_range) b.usable_range = params_.coverage_range;
  if (b.max_clear_range > params_.coverage_range) b.max_clear_range = params_.coverage_range;
  coverage_.integrate(scan, pose, b);
  ++stats_.coverage_scans;
  have_scan_ = true;
  sensor_ = compose(pose, beams.laser_mount);
  if (scan.beam_count > 0) {
    fov_min_ = static_cast<double>(scan.angle_min);
    fov_max_ = fov_min_ + static_cast<double>(scan.angle_increment) * static_cast<double>(scan.beam_count - 1);
  }
}

double Explorer::cell_x(int index) const { return plan_.cell_center_x(index % plan_.width); }
double Explorer::cell_y(int index) const { return plan_.cell_center_y(index / plan_.width); }

bool Explorer::step(hal::TimeUs now, const Pose2& pose, bool path_done, bool blocked) {
  now_ = now;
  switch (state_) {
    case ExploreState::kDone: return false;
    case ExploreState::kWaiting:
      // With kAtViewpoints the first scans come from the measurement this asks for.
      if (!have_scan_ && params_.measurement == Measurement::kContinuous) return false;
      decide();
      break;
    case ExploreState::kDriving: {
      // Progress along the path, not towards the target: a path through a door behind the
      // robot first leads away from the target (office, IG_CL: 6-7 of 32-38 decisions ended as
      // "no progress" that way, and their targets were blacklisted).
      const double d = progress_.remaining(pose.x, pose.y);
      if (d < best_distance_ - params_.progress_distance) {
        best_distance_ = d;
        last_progress_ = now;
      }
      if (path_done) {
        ++stats_.arrivals;
        // The robot stood on the target and saw what can be seen from there: never again. (A
        // truncated path ends short of its target, which stays a candidate.)
        if (!path_truncated_) blacklist(target_.x, target_.y);
        look_pending_ = true;
        look_sensor_ = sensor_;
        // Only a frontier cell viewed from another cell (the robot cannot stand on it) can be
        // settled: one the robot stood on but still sees unknown beside it is behind the laser
        // or under the robot, and the blacklist already keeps the robot from standing there again.
        looked_frontier_ = target_cell_ != target_frontier_ ? target_frontier_ : -1;
        decide();
      } else if (blocked) {
        ++stats_.blocked_replans;
        if (++blocked_count_ >= params_.max_blocked) blacklist(target_.x, target_.y);
        decide();
      } else if (now - last_progress_ > params_.no_progress_timeout) {
        ++stats_.no_progress_replans;
        blacklist(target_.x, target_.y);
        decide();
      } else if (!needs_gain(params_.selection.strategy) && target_explored()) {
        ++stats_.explored_replans;
        decide();
      } else {
        return false;
      }
      break;
    }
    case ExploreState::kMeasuring: return false;
    case ExploreState::kDeciding: break;
  }
  // decide() asked for a measurement first (kAtViewpoints): the decision starts once it is taken.
  if (state_ == ExploreState::kMeasuring) return true;
  const hal::TimeUs t0 = meter_ != nullptr ? meter_->now() : 0;
  run_phase(pose);
  if (meter_ != nullptr) decision_elapsed_ += meter_->now() - t0;
  if (state_ != ExploreState::kDeciding) record_decision_time();
  return true;
}

void Explorer::replan() {
  if (state_ != ExploreState::kDriving && state_ != ExploreState::kDeciding) return;
  ++stats_.escape_replans;
  decide();
}

void Explorer::decide() {
  if (params_.measurement == Measurement::kContinuous) {
    start_decision();
    return;
  }
  state_ = ExploreState::kMeasuring;
}

void Explorer::measurement_taken() {
  if (state_ != ExploreState::kMeasuring) return;
  ++stats_.measurements;
  // The measurement looked all around: any frontier cell was in view (settle_after_arrival).
  fov_min_ = -std::numbers::pi;
  fov_max_ = std::numbers::pi;
  start_decision();
}

void Explorer::start_decision() {
  state_ = ExploreState::kDeciding;
  phase_ = Phase::kSnapshot;
  snapshot_row_ = 0;
  snapshot_entropy_ = 0.0;
  snapshot_explored_ = 0;
  snapshot_uncertain_ = 0;
  decision_elapsed_ = 0;
}

void Explorer::run_phase(const Pose2& pose) {
  switch (phase_) {
    case Phase::kSnapshot:
      snapshot_rows();
      if (snapshot_row_ >= plan_.height) {
        stats_.total_entropy = snapshot_entropy_;
        stats_.explored_cells = snapshot_explored_;
        stats_.uncertain_cells = snapshot_uncertain_;
        (void)cost_map_.begin(occupancy_grid_, params_.cost);
        phase_ = Phase::kCostMap;
      }
      return;
    case Phase::kCostMap:
      if (cost_map_.step(params_.rows_per_step)) phase_ = Phase::kFrontiers;
      return;
    case Phase::kFrontiers: {
      (void)frontiers_.find(explored_grid_, params_.frontier);
      stats_.last_frontier_cells = frontiers_.cells().size();
      stats_.last_frontier_regions = frontiers_.regions().size();
      stats_.frontier_cells_dropped += frontiers_.dropped_cells();
      if (look_pending_) settle_after_arrival();
      stats_.settled_frontier_cells = 0;
      for (const int c : frontiers_.cells()) stats_.settled_frontier_cells += settled(c) ? 1u : 0u;
      const CellIndex start = plan_.cell_of(pose.x, pose.y);
      const int start_index = plan_.contains(start) ? start.y * plan_.width + start.x : -1;
      // A robot inside the inflated ring plans from the nearest passable cell (TravelCost::begin).
      if (start_index >= 0) (void)travel_.begin(cost_map_, start_index);
      if (start_index < 0 || travel_.start() < 0) {
        // No passable cell near the robot: nothing is reachable from here.
        candidates_.clear();
        phase_ = Phase::kChoose;
        return;
      }
      phase_ = Phase::kTravel;
      return;
    }
    case Phase::kTravel:
      if (travel_.step(params_.expansions_per_step)) phase_ = Phase::kCandidates;
      return;
    case Phase::kCandidates:
      collect_candidates(pose);
      next_gain_ = 0;
      phase_ = needs_gain(params_.selection.strategy) ? Phase::kGains : Phase::kChoose;
      return;
    case Phase::kGains:
      for (int i = 0; i < params_.gains_per_step && next_gain_ < candidates_.size(); ++i, ++next_gain_) {
        Candidate& c = candidates_[next_gain_];
        // The viewpoint is the centre of c.cell: the record's evaluation was at the same point.
        c.gain = expected_information_gain(coverage_, c.x, c.y, params_.gain, &gain_cache_.record(c.cell));
      }
      if (next_gain_ >= candidates_.size()) phase_ = Phase::kChoose;
      return;
    case Phase::kChoose: finish_decision(pose); return;
  }
}

bool Explorer::certain(CellIndex c) const { return certain(coverage_.observations(c), coverage_.entropy(c)); }

bool Explorer::certain(int observations, double entropy) const {
  if (params_.selection.strategy == Strategy::kScanCount) return observations >= params_.count_n;
  return observations > 0 && entropy < params_.entropy_threshold;
}

// A planning cell summarises its block of coverage cells conservatively: occupancy is the
// highest mean coverage among the observed cells (unknown if none is observed). For the
// frontiers, the block is explored as soon as one of its cells is, so a wall seen from one side
// (its far cells never observed) does not turn into a frontier; its value is the highest mean
// coverage among the explored cells, or with frontier_block_occupancy the block's occupancy.
void Explorer::snapshot_rows() {
  const GridGeometry& g = coverage_.geometry();
  const int f = params_.plan_block;
  const double max_entropy = coverage_.max_entropy();
  const double threshold = params_.entropy_threshold;
  const std::size_t gw = static_cast<std::size_t>(g.width);
  const int end = snapshot_row_ + params_.rows_per_step < plan_.height ? snapshot_row_ + params_.rows_per_step
                                                                        : plan_.height;
  for (int py = snapshot_row_; py < end; ++py) {
    // The block row's coverage cells, read once (the values of observations(), entropy() and
    // mean_coverage(), so the result is that of reading them cell by cell).
    const int y0 = py * f;
    const int rows = y0 + f <= g.height ? f : g.height - y0;
    for (int r = 0; r < rows; ++r) {
      const std::size_t o = static_cast<std::size_t>(r) * gw;
      coverage_.read_row(y0 + r, 0, g.width, row_observations_.data() + o, row_entropy_.data() + o,
                         row_mean_.data() + o);
    }
    for (int px = 0; px < plan_.width; ++px) {
      double seen_max = -1.0, certain_max = -1.0;
      bool any_certain = false;
      for (int r = 0; r < rows; ++r) {
        const std::size_t o = static_cast<std::size_t>(r) * gw;
        for (int x = px * f; x < (px + 1) * f && x < g.width; ++x) {
          const std::size_t k = o + static_cast<std::size_t>(x);
          const std::uint8_t n = row_observations_[k];
          if (n == 0) {
            snapshot_entropy_ += max_entropy;
            continue;
          }
          const double p = static_cast<double>(row_mean_[k]);
          const double h = static_cast<double>(row_entropy_[k]);
          snapshot_entropy_ += h;
          if (h < threshold) ++snapshot_explored_; else ++snapshot_uncertain_;
          if (p > seen_max) seen_max = p;
          if (certain(n, h)) {
            any_certain = true;
            if (p > certain_max) certain_max = p;
          }
        }
      }
      const std::size_t i = static_cast<std::size_t>(py) * static_cast<std::size_t>(plan_.width) + static_cast<std::size_t>(px);
      occupancy_cells_[i] = seen_max < 0.0 ? kPlanUnknown : static_cast<std::uint8_t>(std::lround(seen_max * 200.0));
      const double explored_value = params_.frontier_block_occupancy ? seen_max : certain_max;
      explored_cells_[i] = !any_certain ? kPlanUnknown : static_cast<std::uint8_t>(std::lround(explored_value * 200.0));
    }
  }
  snapshot_row_ = end;
}

bool Explorer::block_explored(int px, int py) const {
  const GridGeometry& g = coverage_.geometry();
  const int f = params_.plan_block;
  for (int y = py * f; y < (py + 1) * f && y < g.height; ++y) {
    for (int x = px * f; x < (px + 1) * f && x < g.width; ++x) {
      if (certain({x, y})) return true;
    }
  }
  return false;
}

bool Explorer::blacklisted(double x, double y) const {
  const double r2 = params_.blacklist_radius * params_.blacklist_radius;
  for (const Waypoint& b : blacklist_) {
    const double dx = b.x - x, dy = b.y - y;
    if (dx * dx + dy * dy <= r2) return true;
  }
  return false;
}

void Explorer::blacklist(double x, double y) {
  ++stats_.blacklisted;
  if (!blacklist_.full()) {
    (void)blacklist_.push_back({x, y});
    return;
  }
  // Full: the oldest entry makes room, so recent failures always count.
  ++stats_.blacklist_overwritten;
  blacklist_[blacklist_next_] = {x, y};
  blacklist_next_ = (blacklist_next_ + 1) % blacklist_.size();
}

int Explorer::reachable_viewpoint_near(int cell) const {
  const int r = static_cast<int>(std::ceil(params_.viewpoint_search / plan_.resolution));
  const int cx = cell % plan_.width, cy = cell / plan_.width;
  int best = -1;
  float best_value = 0.0f;
  for (int y = cy - r; y <= cy + r; ++y) {
    if (y < 0 || y >= plan_.height) continue;
    for (int x = cx - r; x <= cx + r; ++x) {
      if (x < 0 || x >= plan_.width || (x - cx) * (x - cx) + (y - cy) * (y - cy) > r * r) continue;
      const int i = y * plan_.width + x;
      if (!travel_.reachable(i)) continue;
      const float v = travel_.value(i);
      // Only a cell that can see the frontier cell: without the check, a frontier behind a
      // wall (with SLAM, free cells outside the building where a misplaced scan passed the
      // wall) drew the robot to the wall's near side again and again.
      if ((best < 0 || v < best_value) && clear_view(cost_map_, i, cell)) {
        best = i;
        best_value = v;
      }
    }
  }
  return best;
}

bool Explorer::add_candidate(int cell, const Pose2& pose) {
  int view = travel_.reachable(cell) ? cell : reachable_viewpoint_near(cell);
  if (view < 0) return false;
  const double x = cell_x(view), y = cell_y(view);
  if (blacklisted(x, y)) return false;
  if (candidates_.full()) {
    ++stats_.candidates_dropped;
    return false;
  }
  Candidate c;
  c.cell = view;
  c.x = x;
  c.y = y;
  c.travel_cost = travel_.value(view);
  c.distance = std::hypot(x - pose.x, y - pose.y);
  frontier_of_[candidates_.size()] = cell;
  (void)candidates_.push_back(c);
  return true;
}

// The region's reachable frontier cell with the least travel cost, or -1.
int Explorer::cheapest_cell(const FrontierRegion& r, bool skip_blacklisted) const {
  const std::span<const int> cells = frontiers_.cells();
  int best = -1;
  for (int k = r.first; k < r.first + r.count; ++k) {
    const int c = cells[static_cast<std::size_t>(k)];
    if (settled(c) || !travel_.reachable(c) || (skip_blacklisted && blacklisted(cell_x(c), cell_y(c)))) continue;
    if (best < 0 || travel_.value(c) < travel_.value(best)) best = c;
  }
  return best;
}

void Explorer::collect_candidates(const Pose2& pose) {
  candidates_.clear();
  const std::span<const int> cells = frontiers_.cells();
  const std::span<const FrontierRegion> regions = frontiers_.regions();
  if (!needs_gain(params_.selection.strategy)) {
    // The closest strategies need one candidate per region: its cheapest reachable cell.
    for (const FrontierRegion& r : regions) {
      const int best = cheapest_cell(r, /*skip_blacklisted=*/true);
      const int cell = best >= 0 ? best : r.representative;
      if (!settled(cell)) (void)add_candidate(cell, pose);
    }
    stats_.last_candidates = candidates_.size();
    return;
  }
  // Viewpoints every `candidate_spacing` metres of frontier, thinned evenly to the capacity.
  const int spacing = static_cast<int>(std::lround(params_.candidate_spacing / plan_.resolution));
  int stride = spacing < 1 ? 1 : spacing;
  std::size_t wanted = 0;
  for (const FrontierRegion& r : regions) wanted += static_cast<std::size_t>((r.count + stride - 1) / stride);
  if (wanted > config::kMaxGainCandidates) {
    stride = static_cast<int>((static_cast<std::size_t>(stride) * wanted + config::kMaxGainCandidates - 1) /
                              config::kMaxGainCandidates);
  }
  for (const FrontierRegion& r : regions) {
    // Each region's cheapest cell (CL's candidate), so gain strategies can choose what CL would.
    const int cheapest = cheapest_cell(r, /*skip_blacklisted=*/false);
    if (cheapest >= 0) (void)add_candidate(cheapest, pose);
    // Start half a stride in, so a short region is represented by its middle.
    const int offset = r.count > stride ? stride / 2 : r.count / 2;
    for (int k = r.first + offset; k < r.first + r.count; k += stride) {
      const int cell = cells[static_cast<std::size_t>(k)];
      if (!settled(cell)) (void)add_candidate(cell, pose);
    }
  }
  stats_.last_candidates = candidates_.size();
}

void Explorer::finish_decision(const Pose2& pose) {
  ++stats_.decisions;
  // "No longer changing": compare with the total entropy one stall period ago.
  if (checkpoint_entropy_ < 0.0) {
    checkpoint_entropy_ = stats_.total_entropy;
    checkpoint_time_ = now_;
  } else if (now_ - checkpoint_time_ >= params_.stall_period) {
    if (checkpoint_entropy_ - stats_.total_entropy <= params_.stall_fraction * checkpoint_entropy_) {
      stats_.termination = Termination::kEntropyNotChanging;
      state_ = ExploreState::kDone;
      path_.clear();
      new_path_ = true;
      return;
    }
    checkpoint_entropy_ = stats_.total_entropy;
    checkpoint_time_ = now_;
  }
  while (true) {
    const int chosen = select_viewpoint(candidates_.span(), params_.selection);
    if (chosen < 0) {
      const CellIndex here = plan_.cell_of(pose.x, pose.y);
      if (frontiers_.cells().empty() && plan_.contains(here) && !block_explored(here.x, here.y)) {
        // Not even the robot's own cell is explored yet (the first scans): look again after the
        // next scan. A map that never becomes certain ends as "entropy not changing".
        have_scan_ = false;
        state_ = ExploreState::kWaiting;
        return;
      }
      // Settled frontier cells no longer change: they do not keep the map from being explored.
      const bool explored = frontiers_.cells().size() == stats_.settled_frontier_cells;
      stats_.termination = explored ? Termination::kExplored : Termination::kNoReachableTarget;
      state_ = ExploreState::kDone;
      path_.clear();
      new_path_ = true;
      return;
    }
    const Candidate c = candidates_[static_cast<std::size_t>(chosen)];
    const int frontier_cell = frontier_of_[static_cast<std::size_t>(chosen)];
    if (travel_.path_to(c.cell, path_cells_) == Status::kOk) {
      const std::size_t kept = simplify_path(path_cells_, cost_map_, simplified_);
      path_truncated_ = kept > config::kMaxWaypoints;
      if (path_truncated_) ++stats_.path_truncated;
      const std::size_t n = path_truncated_ ? config::kMaxWaypoints : kept;
      path_.clear();
      const int start_cell = path_cells_.empty() ? -1 : path_cells_[0];
      for (std::size_t i = 0; i < n; ++i) {
        if (i == 0 && simplified_[i] == start_cell && n > 1) continue;  // the robot stands there
        (void)path_.push_back({cell_x(simplified_[i]), cell_y(simplified_[i])});
      }
      if (c.cell != target_cell_) blocked_count_ = 0;
      target_cell_ = c.cell;
      target_frontier_ = frontier_cell;
      target_ = {c.x, c.y};
      progress_.reset(path_.span(), pose.x, pose.y);
      best_distance_ = progress_.remaining(pose.x, pose.y);
      last_progress_ = now_;
      state_ = ExploreState::kDriving;
      new_path_ = true;
      return;
    }
    // No descent path (or longer than the path capacity): give the target up and choose again.
    ++stats_.no_path_replans;
    blacklist(c.x, c.y);
    candidates_[static_cast<std::size_t>(chosen)] = candidates_.back();
    frontier_of_[static_cast<std::size_t>(chosen)] = frontier_of_[candidates_.size() - 1];
    candidates_.pop_back();
  }
}

// After an arrival: if the frontier cell the robot was sent to look at lay in the laser's field of
// view and is still a frontier cell, the unknown space behind it cannot be seen from there, and
// the cells of its frontier region within look_range of it are settled: they no longer change.
void Explorer::settle_after_arrival() {
  look_pending_ = false;
  if (looked_frontier_ < 0 || !(fov_max_ >= fov_min_)) return;
  const double fx = cell_x(looked_frontier_), fy = cell_y(looked_frontier_);
  const double bearing = normalize_angle(std::atan2(fy - look_sensor_.y, fx - look_sensor_.x) - look_sensor_.theta);
  if (bearing < fov_min_ || bearing > fov_max_) return;  // behind the laser: not looked at
  const std::span<const int> cells = frontiers_.cells();
  const double r2 = params_.look_range * params_.look_range;
  for (const FrontierRegion& r : frontiers_.regions()) {
    const auto first = cells.begin() + r.first, last = first + r.count;
    if (std::find(first, last, looked_frontier_) == last) continue;
    for (auto it = first; it != last; ++it) {
      const double dx = cell_x(*it) - fx, dy = cell_y(*it) - fy;
      if (dx * dx + dy * dy > r2) continue;
      std::uint8_t& looks = looks_[static_cast<std::size_t>(*it)];
      if (looks < UINT8_MAX) ++looks;
      ++stats_.looks;
    }
    return;
  }
}

bool Explorer::target_explored() const {
  // The target's frontier cell has no unexplored 4-neighbour left in the live coverage map.
  if (target_frontier_ < 0) return false;
  const int cx = target_frontier_ % plan_.width, cy = target_frontier_ / plan_.width;
  constexpr int kDx[4] = {1, -1, 0, 0};
  constexpr int kDy[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const CellIndex n{cx + kDx[k], cy + kDy[k]};
    if (plan_.contains(n) && !block_explored(n.x, n.y)) return false;
  }
  return true;
}

void Explorer::record_decision_time() {
  if (decision_count_ < decision_us_.size()) {
    decision_us_[decision_count_++] = decision_elapsed_;
  } else {
    ++stats_.decision_times_dropped;
  }
}

}  // namespace core
