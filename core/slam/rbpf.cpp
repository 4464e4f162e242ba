#include "core/slam/rbpf.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/grid/ray_trace.hpp"
#include "core/slam/patch_bound.hpp"
#include "core/slam/resampling.hpp"

namespace core {

Status Rbpf::init(Arena& arena, const RbpfParams& p) {
  if (p.particles == 0 || p.particles > config::kMaxParticles || p.patch_pool_size > config::kMaxSlamPatches ||
      p.gated_log_capacity > config::kMaxLoggedPoses) {
    return Status::kCapacityExceeded;
  }
  if (!(p.linear_update >= 0.0) || !(p.angular_update >= 0.0) || !(p.resample_threshold >= 0.0) ||
      !(p.sample_step_xy > 0.0) || !(p.sample_step_theta > 0.0) || !(p.sample_range_xy >= 0.0) ||
      !(p.sample_range_theta >= 0.0) ||
      std::lround(p.sample_range_xy / p.sample_step_xy) > config::kMaxProposalStepsPerSide ||
      std::lround(p.sample_range_theta / p.sample_step_theta) > config::kMaxProposalStepsPerSide) {
    return Status::kInvalidArgument;
  }
  if (!(p.observation_gain >= 1e-3 && p.observation_gain <= 1e6)) return Status::kInvalidArgument;
  if (!(p.plausible_sigmas >= 0.0 && p.plausible_sigmas <= 1e6) || !(p.plausible_floor >= 0.0 && p.plausible_floor <= 1e6)) {
    return Status::kInvalidArgument;
  }
  if (!(p.follower_heading_search >= 0.0 && p.follower_heading_search <= 10.0) ||
      !(p.follower_retry_fit >= 0.0 && p.follower_retry_fit <= 10.0) || p.heading_guide > RbpfParams::HeadingGuide::kBest ||
      p.follower_match > RbpfParams::FollowerMatch::kAlign || p.proposal_samples > RbpfParams::ProposalSamples::kSplit) {
    return Status::kInvalidArgument;
  }
  if (!(p.fullness >= 0.0 && p.fullness < 1.0) || p.matcher.kernel < 0 || p.matcher.kernel > ScanMatcher::kMaxKernel) {
    return Status::kInvalidArgument;
  }
  const ScanMatcherParams& m = p.matcher;
  if (!(m.refine_tolerance >= 0.0 && m.refine_tolerance <= 1.0) ||
      !(m.refine_angular_tolerance >= 0.0 && m.refine_angular_tolerance <= 1.0) ||
      !(m.refine_along >= 0.0 && m.refine_along <= 1e6) || !(m.normal_reach > 0.0 && m.normal_reach <= 100.0) ||
      !(m.normal_flatness >= 0.0 && m.normal_flatness <= 1.0) ||
      !(m.min_endpoint_spacing >= 0.0 && m.min_endpoint_spacing <= 1.0)) {
    return Status::kInvalidArgument;
  }
  for (const MotionModelParams* model : {&p.motion, &p.fallback_motion}) {
    for (const double v : {model->srr, model->srt, model->str, model->stt, model->min_trans_sigma, model->min_rot_sigma}) {
      if (!(v >= 0.0 && v <= 100.0)) return Status::kInvalidArgument;
    }
    if (!(model->min_trans_sigma > 0.0) || !(model->min_rot_sigma > 0.0)) return Status::kInvalidArgument;
  }
  params_ = p;
  full_rule_ = FullCellRule(p.fullness);
  motion_ = OdometryMotionModel(p.motion);
  fallback_ = OdometryMotionModel(p.fallback_motion);
  matcher_.set_params(p.matcher);
  rng_.reseed(p.seed);
  Status s = pool_.init(arena, p.patch_pool_size, SlamCell{}, "slam_patches");
  if (s != Status::kOk) return s;
  if ((s = matcher_.init(arena)) != Status::kOk) return s;
  s = trajectories_.init(arena, p.trajectory_nodes);
  if (s != Status::kOk) return s;
  gated_ = arena.carve<GatedScan>(p.gated_log_capacity, "slam_gated_log");
  if (gated_.empty() && p.gated_log_capacity != 0) return Status::kCapacityExceeded;
  for (std::size_t i = 0; i < p.particles; ++i) {
    if ((s = set_a_[i].map.init(arena, pool_, p.map_geometry, full_rule_)) != Status::kOk) return s;
    if ((s = set_b_[i].map.init(arena, pool_, p.map_geometry, full_rule_)) != Status::kOk) return s;
  }
  patch_grid_ = p.map_geometry;
  patch_grid_.resolution *= config::kPatchSide;
  patch_grid_.width /= config::kPatchSide;
  patch_grid_.height /= config::kPatchSide;
  touched_ = arena.carve<std::uint8_t>(static_cast<std::size_t>(patch_grid_.width) * patch_grid_.height, "rbpf_scratch");
  static_assert(config::kMaxParticles < 255, "clones_ counts at most one clone per particle");
  clones_ = arena.carve<std::uint8_t>(p.patch_pool_size, "rbpf_scratch");
  if (touched_.empty() || clones_.empty()) return Status::kCapacityExceeded;
  return Status::kOk;
}

UpdateResult Rbpf::update(const hal::LaserScan& scan, const Pose2& odometry, hal::TimeUs stamp) {
  UpdateResult r = begin_update(scan, odometry, stamp);
  while (r == UpdateResult::kPending) r = continue_update(scan, 0);
  return r;
}

UpdateResult Rbpf::begin_update(const hal::LaserScan& scan, const Pose2& odometry, hal::TimeUs stamp) {
  if (pending_.active || !is_finite(odometry)) {
    ++stats_.rejected_inputs;
    return UpdateResult::kRejected;
  }
  const std::size_t n = params_.particles;
  if (!started_) {
    for (std::size_t i = 0; i < n; ++i) new_poses_[i] = params_.start;
    if (!enough_capacity(scan, {new_poses_.data(), 1}) || trajectories_.capacity() - trajectories_.in_use() < 1) {
      ++stats_.refused_updates;
      return UpdateResult::kRefused;
    }
    // One map, shared by every particle: integrate once, then share the patches.
    current_[0].map.integrate(scan, params_.start, params_.beams);
    const NodeHandle root = trajectories_.add(kNoNode, params_.start, stamp);
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0) {
        current_[i].map.share_from(current_[0].map);
        trajectories_.retain(root);
      }
      current_[i].pose = params_.start;
      current_[i].log_weight = 0.0;
      current_[i].leaf = root;
      twin_[i] = 0;
      lineage_[i] = 0;
    }
    normalize();
    started_ = true;
    last_odometry_ = odometry;
    return UpdateResult::kFirstScan;
  }

  // Gating on the odometry since the last update, as GMapping does.
  const OdometryDelta u_odometry = OdometryMotionModel::decompose(last_odometry_, odometry);
  const double turned = std::abs(normalize_angle(odometry.theta - last_odometry_.theta));
  const Pose2 since = motion_since_update(odometry);
  if (u_odometry.trans < params_.linear_update && turned < params_.angular_update) {
    ++stats_.skipped;
    Pose2 moved = since;
    if (params_.match_gated_scans) match_gated(scan, odometry, u_odometry, since, moved);
    log_gated(moved, stamp);
    return UpdateResult::kSkipped;
  }
  // The same motion expressed in each particle's frame: odometry frame deltas are applied
  // relative to the particle's own heading.
  const OdometryDelta u = gated_fix_ ? OdometryMotionModel::decompose(Pose2{}, since) : u_odometry;
  const double search = heading_search(odometry);
  matcher_.prepare(scan, params_.beams.laser_mount, params_.map_geometry.resolution);
  if (matcher_.beams() == 0) {
    ++stats_.rejected_inputs;
    return UpdateResult::kRejected;
  }
  // HeadingGuide::kBest: the best particle's match first, in full; the headings it found guide
  // the others. Its copies come right after it and share its proposal.
  const bool follow = params_.heading_guide == RbpfParams::HeadingGuide::kBest;
  const std::size_t lead = twin_[best_particle()];
  if (follow) compute_proposal(current_[lead], u, Pose2{}, search, true, proposals_[lead]);
  const bool led = follow && !proposals_[lead].failed;
  const Guidance lead_guidance = led ? guidance_of(current_[lead], u, proposals_[lead]) : Guidance{};
  pending_ = {true, u, search, follow, led, lead, lead_guidance, odometry, stamp, false, 0};
  return UpdateResult::kPending;
}

UpdateResult Rbpf::continue_update(const hal::LaserScan& scan, std::size_t max_particles) {
  if (!pending_.active) {
    ++stats_.rejected_inputs;
    return UpdateResult::kRejected;
  }
  const std::size_t n = params_.particles;
  const PendingUpdate& q = pending_;
  if (q.integrating) {
    // The maps: the survivors' groups from q.next on, up to max_particles of them.
    pending_.next = integrate_scan(scan, q.next, max_particles);
    if (pending_.next < n) return UpdateResult::kPending;
    pending_.active = false;
    return UpdateResult::kUpdated;
  }
  const OdometryDelta& u = q.u;
  const std::size_t end = max_particles == 0 || max_particles >= n - q.next ? n : q.next + max_particles;
  const bool by_lineage = params_.heading_guide == RbpfParams::HeadingGuide::kLineage;
  for (std::size_t i = q.next; i < end; ++i) {
    Particle& p = current_[i];
    if (twin_[i] < i) {
      proposals_[i] = proposals_[twin_[i]];
    } else if (q.follow && i == q.lead) {
      // matched in begin_update()
    } else if (q.led) {
      follow_proposal(p, u, q.search, q.lead_guidance, proposals_[q.lead].fit, proposals_[i]);
    } else if (by_lineage && lineage_[i] != i && !proposals_[lineage_[i]].failed) {
      // The lineage's guide comes first in it, so it was matched before (in this call or an
      // earlier one of the update).
      follow_proposal(p, u, q.search, lineage_guidance_[lineage_[i]], proposals_[lineage_[i]].fit, proposals_[i]);
    } else {  // unguided, a lineage's guide, or the guide's match failed
      const bool guide = by_lineage && lineage_[i] == i;
      compute_proposal(p, u, Pose2{}, q.search, guide, proposals_[i]);
      if (guide && !proposals_[i].failed) lineage_guidance_[i] = guidance_of(p, u, proposals_[i]);
    }
    new_poses_[i] = draw(p, proposals_[i], u, gains_[i]);
  }
  pending_.next = end;
  if (end < n) return UpdateResult::kPending;
  const Pose2 odometry = q.odometry;
  const hal::TimeUs stamp = q.stamp;
  if (!enough_capacity(scan, {new_poses_.data(), n}) || trajectories_.capacity() - trajectories_.in_use() < n) {
    pending_.active = false;
    ++stats_.refused_updates;
    return UpdateResult::kRefused;
  }
  // Each beam the match used stands for beams_per_kept() of the scan (endpoint thinning), so the
  // weights stay as sharp as they would be on every beam.
  const double scale = matcher_.beams_per_kept() / (params_.observation_gain * static_cast<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    Particle& p = current_[i];
    p.pose = new_poses_[i];
    p.log_weight += scale * gains_[i];
    const NodeHandle leaf = trajectories_.add(p.leaf, p.pose, stamp);
    trajectories_.release(p.leaf);
    p.leaf = leaf;
    twin_[i] = i;  // every pose was drawn anew: no two particles are alike any more
  }
  last_odometry_ = odometry;
  gated_fix_ = false;
  ++stats_.updates;
  normalize();
  // Resampling comes before the map update: the scan goes only into the maps that survive, and
  // into each survivor's map once however many copies of it were drawn (the copies share its
  // pose, so their maps would come out alike). Only the order differs from resampling after
  // the update; the maps, poses and weights are the same.
  if (stats_.last_neff < params_.resample_threshold * static_cast<double>(n)) resample();
  // The estimate is the new one from here; the maps follow, in this call when it may take
  // everything, else in the next ones (nothing else writes the maps or the pool meanwhile, so
  // the capacity counted above still holds).
  pending_.integrating = true;
  pending_.next = 0;
  if (max_particles != 0) return UpdateResult::kPending;
  integrate_scan(scan, 0, 0);
  pending_.active = false;
  return UpdateResult::kUpdated;
}

std::size_t Rbpf::integrate_scan(const hal::LaserScan& scan, std::size_t from, std::size_t max_maps) {
  // Copies are contiguous (twin_ of a copy is the first of its group). They drop their shared
  // patches before the first writes, so the first may be the only holder and write in place;
  // then they share its result. This needs no more patches than every particle integrating on
  // its own, which is what enough_capacity() counted.
  const std::size_t n = params_.particles;
  std::size_t i = from;
  for (std::size_t done = 0; i < n && (max_maps == 0 || done < max_maps); ++done) {
    std::size_t end = i + 1;
    while (end < n && twin_[end] == i) current_[end++].map.clear();
    current_[i].map.integrate(scan, current_[i].pose, params_.beams);
    for (std::size_t j = i + 1; j < end; ++j) current_[j].map.share_from(current_[i].map);
    i = end;
  }
  return i;
}

Pose2 Rbpf::motion_since_update(const Pose2& odometry) const {
  if (!gated_fix_) return relative(last_odometry_, odometry);
  return compose(fix_motion_, relative(fix_odometry_, odometry));
}

double Rbpf::heading_search(const Pose2& odometry) const {
  // Only the odometry since the last fix can be wrong; a fix's own error is the matcher's.
  const OdometryDelta d = OdometryMotionModel::decompose(gated_fix_ ? fix_odometry_ : last_odometry_, odometry);
  const MotionModelParams& m = params_.motion;
  const double turn_sigma = m.stt * (std::abs(d.rot1) + std::abs(d.rot2));
  const double cap = std::fmax(params_.max_rotation_search, std::fmin(params_.max_turn_rotation_search, 3.0 * turn_sigma));
  return std::fmin(cap, 3.0 * (turn_sigma + m.str * d.trans));
}

bool Rbpf::match_gated(const hal::LaserScan& scan, const Pose2& odometry, const OdometryDelta& u_odometry,
                       const Pose2& since, Pose2& moved) {
  matcher_.prepare(scan, params_.beams.laser_mount, params_.map_geometry.resolution);
  if (matcher_.beams() == 0) return false;
  const Particle& p = current_[best_particle()];
  MatchResult match;
  std::uint32_t evaluations = 0;
  const Pose2 mode = matcher_.optimize(p.map, compose(p.pose, since), heading_search(odometry), match, evaluations);
  stats_.evaluations += evaluations;
  if (matcher_.failed(match)) return false;
  // Against the odometry since the update: earlier gated fixes are matches themselves.
  if (!plausible(OdometryMotionModel::apply(p.pose, u_odometry), u_odometry, mode)) {
    ++stats_.implausible_matches;
    return false;
  }
  ++stats_.gated_matches;
  moved = fix_motion_ = relative(p.pose, mode);
  fix_odometry_ = odometry;
  gated_fix_ = true;
  return true;
}

bool Rbpf::plausible(const Pose2& predicted, const OdometryDelta& u, const Pose2& mode) const {
  if (!(params_.plausible_sigmas > 0.0)) return true;
  const double off = std::hypot(mode.x - predicted.x, mode.y - predicted.y);
  return off <= motion_.position_tolerance(u, params_.plausible_sigmas) + params_.plausible_floor;
}

void Rbpf::log_gated(const Pose2& moved, hal::TimeUs stamp) {
  if (gated_count_ == gated_.size()) {
    ++stats_.unlogged_scans;
    return;
  }
  gated_[gated_count_++] = {stamp, static_cast<float>(moved.x), static_cast<float>(moved.y),
                            static_cast<float>(moved.theta), static_cast<std::uint32_t>(stats_.updates)};
}

Rbpf::Guidance Rbpf::guidance_of(const Particle& guide, const OdometryDelta& u, const Proposal& q) const {
  const Pose2 predicted = OdometryMotionModel::apply(guide.pose, u);
  const double settled = normalize_angle(q.mode.theta - predicted.theta);
  const Pose2 moved = relative(predicted, q.mode);
  return {std::fmin(std::fmin(0.0, settled), matcher_.last_peaks_low()),
          std::fmax(std::fmax(0.0, settled), matcher_.last_peaks_high()), moved.x, moved.y, settled};
}

void Rbpf::follow_proposal(Particle& p, const OdometryDelta& u, double search, const Guidance& guidance,
                           double guide_fit, Proposal& out) {
  ++stats_.guided_proposals;
  // The motion since the last update is every particle's, and so is what the odometry got wrong
  // of it: the guide's shift is the best start a follower has (measured: 6 % less time, as
  // accurate or better; docs/benchmarks/slam.md). Then the turns from guidance.low to
  // guidance.high and follower_heading_search beyond: a particle that disagrees with its guide
  // by a few degrees still finds its own heading. kAlign takes the guide's settled turn as well
  // and only aligns from there.
  if (params_.follower_match == RbpfParams::FollowerMatch::kAlign) {
    compute_proposal(p, u, Pose2{guidance.shift_x, guidance.shift_y, guidance.settled}, 0.0, true, out, false);
  } else {
    const Pose2 correction{guidance.shift_x, guidance.shift_y, 0.5 * (guidance.low + guidance.high)};
    compute_proposal(p, u, correction, params_.follower_heading_search + 0.5 * (guidance.high - guidance.low), true,
                     out);
  }
  if (!out.failed && out.fit >= params_.follower_retry_fit * guide_fit) return;
  // The scan fits this particle's map clearly worse than the guide's: its heading may lie
  // outside the narrow search. The full search from the odometry, and the better fit of the two.
  ++stats_.follower_retries;
  Proposal full;
  compute_proposal(p, u, Pose2{}, search, true, full);
  if (!full.failed && (out.failed || full.fit > out.fit)) out = full;
}

void Rbpf::compute_proposal(Particle& p, const OdometryDelta& u, const Pose2& correction, double search, bool fit,
                            Proposal& out, bool hill_climb) {
  const Pose2 predicted = OdometryMotionModel::apply(p.pose, u);
  Pose2 start = predicted;
  if (correction.x != 0.0 || correction.y != 0.0) {
    const double c = std::cos(predicted.theta), s = std::sin(predicted.theta);
    start.x += c * correction.x - s * correction.y;
    start.y += s * correction.x + c * correction.y;
  }
  const double turn = correction.theta;
  // Only a real turn renormalises: normalize_angle adds pi, which drops the low bits of a
  // heading near 0 (1e-10 comes back as 1.00000008e-10), and the unguided start must stay the
  // prediction to the bit.
  if (turn != 0.0) start.theta = normalize_angle(predicted.theta + turn);
  MatchResult match;
  std::uint32_t evaluations = 0;
  const Pose2 mode = matcher_.optimize(p.map, start, search, match, evaluations, hill_climb);
  stats_.evaluations += evaluations;
  out.failed = matcher_.failed(match);
  if (!out.failed && !plausible(predicted, u, mode)) {
    ++stats_.implausible_matches;
    out.failed = true;
  }
  out.mode = mode;
  if (fit) {
    // The judge of optimize()'s heading peaks: the wide kernel on every beam says how much of the
    // scan the map explains (the sharp alignment score rewards a few beams exactly on a wall).
    out.fit = matcher_.evaluate_cached(p.map, mode, 1, MatchTerms::kScore).score;
    ++stats_.evaluations;
  }
  if (out.failed) return;
  // Eqs. 6.15-6.21: tau(x_j) = p(z | m, x_j) p(x_j | x_{t-1}, u) on a grid around the mode. The
  // samples lie within a cell or so of the mode: scored from the window cache anchored there.
  // (The optimiser leaves the cache anchored near the mode; anchoring again pays only when many
  // beams at the mode fall outside it.)
  if (ScanMatcher::cache_stale(match)) matcher_.anchor(p.map, mode);
  const int nx = static_cast<int>(std::lround(params_.sample_range_xy / params_.sample_step_xy));
  const int nt = static_cast<int>(std::lround(params_.sample_range_theta / params_.sample_step_theta));
  double log_tau[config::kMaxProposalSamples];
  Eigen::Vector3d offsets[config::kMaxProposalSamples];
  const bool split = params_.proposal_samples == RbpfParams::ProposalSamples::kSplit;
  int k = 0;
  for (int it = -nt; it <= nt; ++it) {
    for (int iy = -nx; iy <= nx; ++iy) {
      for (int ix = -nx; ix <= nx; ++ix) {
        if (split && it != 0 && (ix != 0 || iy != 0)) continue;
        const Eigen::Vector3d d(ix * params_.sample_step_xy, iy * params_.sample_step_xy, it * params_.sample_step_theta);
        offsets[k] = d;
        samples_[static_cast<std::size_t>(k++)] = {mode.x + d.x(), mode.y + d.y(), normalize_angle(mode.theta + d.z())};
      }
    }
  }
  const std::size_t count = static_cast<std::size_t>(k);
  matcher_.evaluate_cached(p.map, {samples_.data(), count}, 1, MatchTerms::kLikelihood, {sample_matches_.data(), count});
  double log_max = -1e300;
  for (std::size_t j = 0; j < count; ++j) {
    log_tau[j] = sample_matches_[j].log_likelihood + motion_.log_density(p.pose, samples_[j], u);
    log_max = std::max(log_max, log_tau[j]);
  }
  stats_.evaluations += static_cast<std::uint64_t>(k);
  double eta = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int j = 0; j < k; ++j) {
    const double tau = std::exp(log_tau[j] - log_max);
    eta += tau;
    mean += tau * offsets[j];
  }
  mean /= eta;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int j = 0; j < k; ++j) {
    const Eigen::Vector3d e = offsets[j] - mean;
    cov += std::exp(log_tau[j] - log_max) * (e * e.transpose());
  }
  cov /= eta;
  // A grid-sampled covariance can be singular (one dominant sample); keep it positive definite
  // with a floor of a tenth of the grid spacing.
  cov(0, 0) += 1e-2 * params_.sample_step_xy * params_.sample_step_xy;
  cov(1, 1) += 1e-2 * params_.sample_step_xy * params_.sample_step_xy;
  cov(2, 2) += 1e-2 * params_.sample_step_theta * params_.sample_step_theta;
  const Eigen::LLT<Eigen::Matrix3d> llt(cov);
  const Eigen::Matrix3d l = llt.matrixL();
  for (int r = 0; r < 3; ++r) {
    out.mean[r] = mean(r);
    for (int c = 0; c < 3; ++c) out.chol[r][c] = l(r, c);
  }
  out.gain = log_max + std::log(eta);
}

Pose2 Rbpf::draw(Particle& p, const Proposal& q, const OdometryDelta& u, double& gain) {
  if (q.failed) {
    // No information in the scan: the odometry proposal, weighted by the observation (6.5.4).
    ++stats_.match_failures;
    const Pose2 sampled = fallback_.sample(p.pose, u, rng_);
    gain = matcher_.evaluate(p.map, sampled, 1, MatchTerms::kLikelihood).log_likelihood;
    ++stats_.evaluations;
    return sampled;
  }
  const double z[3] = {rng_.gaussian(), rng_.gaussian(), rng_.gaussian()};
  double d[3];
  for (int r = 0; r < 3; ++r) {
    d[r] = q.mean[r];
    for (int c = 0; c <= r; ++c) d[r] += q.chol[r][c] * z[c];
  }
  gain = q.gain;
  return {q.mode.x + d[0], q.mode.y + d[1], normalize_angle(q.mode.theta + d[2])};
}

bool Rbpf::enough_capacity(const hal::LaserScan& scan, std::span<const Pose2> poses) {
  // Count, per particle, the patches this scan will write that must be allocated or cloned: the
  // patch-level traversal of each beam's segment touches exactly the patches its cells lie in.
  // A patch held by r maps and written by t of them costs min(t, r - 1) clones: each writer but
  // the last holder copies it and drops its reference (every holder is a current particle, the
  // spare set is cleared at resampling). Right after resampling this is what the pool must hold.
  const std::size_t free = pool_.capacity() - pool_.in_use();
  if (touched_patches_bound(scan, poses, params_.beams, patch_grid_) <= free) return true;  // even all new
  std::size_t needed = 0;
  const std::size_t beams = std::min<std::size_t>(scan.beam_count, scan.ranges.size());
  std::fill(clones_.begin(), clones_.end(), 0);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::fill(touched_.begin(), touched_.end(), 0);
    const Pose2 sensor = compose(poses[i], params_.beams.laser_mount);
    const SlamPatchMap& m = current_[i].map.patches();
    for (std::size_t b = 0; b < beams; ++b) {
      double ex = 0.0, ey = 0.0;
      bool hit = false;
      if (!beam_segment(scan, b, sensor, params_.beams, ex, ey, hit)) continue;
      trace_ray(patch_grid_, sensor.x, sensor.y, ex, ey, [&](CellIndex c, double) {
        std::uint8_t& t = touched_[static_cast<std::size_t>(c.y) * patch_grid_.width + c.x];
        if (t == 0) {
          t = 1;
          const PatchHandle h = m.patch(c.x, c.y);
          if (h == kNoPatch) {
            ++needed;
          } else if (pool_.shared(h) && clones_[h] + 1u < pool_.references(h)) {
            ++clones_[h];
            ++needed;
          }
        }
        return true;
      });
    }
  }
  return needed <= free;
}

void Rbpf::normalize() {
  const std::size_t n = params_.particles;
  double log_max = -1e300;
  for (std::size_t i = 0; i < n; ++i) log_max = std::max(log_max, current_[i].log_weight);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += (weights_[i] = std::exp(current_[i].log_weight - log_max));
  double sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    weights_[i] /= sum;
    sq += weights_[i] * weights_[i];
  }
  stats_.last_neff = 1.0 / sq;
}

void Rbpf::resample() {
  const std::size_t n = params_.particles;
  low_variance_select({weights_.data(), n}, rng_.uniform(), {selected_.data(), n});
  for (std::size_t i = 0; i < n; ++i) {
    const Particle& src = current_[selected_[i]];
    Particle& dst = spare_[i];
    dst.map.share_from(src.map);
    dst.pose = src.pose;
    dst.log_weight = 0.0;
    trajectories_.retain(src.leaf);
    dst.leaf = src.leaf;
  }
  // Copies of one particle are alike until the next update changes them (twin_).
  for (std::size_t i = 0; i < n; ++i) twin_[i] = (i > 0 && selected_[i] == selected_[i - 1]) ? twin_[i - 1] : i;
  lineage_ = twin_;
  for (std::size_t i = 0; i < n; ++i) {
    current_[i].map.clear();
    trajectories_.release(current_[i].leaf);
    current_[i].leaf = kNoNode;
  }
  std::swap(current_, spare_);
  ++stats_.resamplings;
  normalize();
}

std::size_t Rbpf::best_particle() const {
  std::size_t best = 0;
  for (std::size_t i = 1; i < params_.particles; ++i) {
    if (current_[i].log_weight > current_[best].log_weight) best = i;
  }
  return best;
}

Pose2 Rbpf::current_pose(const Pose2& odometry) const {
  if (!started_) return params_.start;
  // After a matched gated scan, from the matched pose (the one the gated log holds), not from
  // the odometry since the update.
  return compose(current_[best_particle()].pose, motion_since_update(odometry));
}

}  // namespace core
