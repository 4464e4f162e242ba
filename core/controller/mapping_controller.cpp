#include "core/controller/mapping_controller.hpp"

namespace core {

Status MappingController::init(Arena& arena, const ControllerConfig& config, const Devices& devices,
                               std::span<const Waypoint> route) {
  if (devices.odometry == nullptr || devices.laser == nullptr || devices.drive == nullptr ||
      devices.estop == nullptr) {
    return Status::kInvalidArgument;
  }
  if (config.pose_source == PoseSource::kReference && devices.pose_reference == nullptr) {
    return Status::kInvalidArgument;
  }
  if (config.max_logged_poses > config::kMaxLoggedPoses || config.patch_pool_size > config::kMaxPatches) {
    return Status::kCapacityExceeded;
  }
  config_ = config;
  devices_ = devices;
  limiter_ = VelocityLimiter(config.limits);
  follower_.set_params(config.follower);
  follower_.set_route(route);
  pursuit_.set_params(config.pursuit);
  escape_.set_params(config.escape, config.collision);
  look_.set_params(config.look);
  if (config.planner == Planner::kExplore) {
    const Status s = explorer_.init(arena, config.map_geometry, config.explore, devices.meter);
    if (s != Status::kOk) return s;
  }
  // SLAM keeps its path in the trajectory tree; only known-pose mapping needs a pose log.
  if (config.estimator == Estimator::kRbpfSlam) return rbpf_.init(arena, config.slam);
  trajectory_ = arena.carve<StampedPose>(config.max_logged_poses, "trajectory_log");
  if (trajectory_.empty() && config.max_logged_poses != 0) return Status::kCapacityExceeded;
  Status s = occupancy_pool_.init(arena, config.patch_pool_size, kUnknownLogOdds, "occupancy_patches");
  if (s != Status::kOk) return s;
  s = reflection_pool_.init(arena, config.patch_pool_size, ReflectionCell{}, "reflection_patches");
  if (s != Status::kOk) return s;
  s = occupancy_.init(arena, occupancy_pool_, config.map_geometry, config.occupancy);
  if (s != Status::kOk) return s;
  return reflection_.init(arena, reflection_pool_, config.map_geometry);
}

bool MappingController::sense(hal::TimeUs now) {
  if (start_time_ < 0) start_time_ = now;
  // Drain the odometry queue (a replayed log may release several samples per cycle); keep the
  // latest. Bounded: a backend hands out at most its queue's capacity before kNoData.
  hal::OdometrySample odom;
  for (int i = 0; i < 1024; ++i) {
    const hal::ReadStatus status = devices_.odometry->read(now, odom);
    if (status == hal::ReadStatus::kNoData) break;
    if (status == hal::ReadStatus::kError) {
      ++stats_.odometry_errors;
      odometry_fault_ = true;
      break;
    }
    odometry_fault_ = false;
    if (!have_odom_) odom_origin_ = odom;
    odom_ = odom;
    have_odom_ = true;
    last_odom_time_ = now;
  }
  if (devices_.pose_reference != nullptr) {
    hal::PoseSample ref;
    if (devices_.pose_reference->read(now, ref) == hal::ReadStatus::kOk) {
      reference_ = ref;
      have_reference_ = true;
    }
  }
  switch (devices_.laser->read(now, scan_)) {
    case hal::ReadStatus::kOk:
      ++stats_.scans_received;
      if (scan_pending_) ++stats_.scans_overwritten;
      scan_pending_ = true;
      scan_odom_ = odom_;
      last_scan_time_ = now;
      break;
    case hal::ReadStatus::kError: ++stats_.laser_errors; break;
    case hal::ReadStatus::kNoData: break;
  }
  bool asserted = estop_;
  const hal::ReadStatus estop_status = devices_.estop->read(now, asserted);
  if (estop_status == hal::ReadStatus::kError) asserted = true;  // unreadable e-stop = pressed
  if (estop_status == hal::ReadStatus::kNoData) asserted = estop_;
  estop_ = asserted;

  // Stop causes are re-evaluated every cycle, so recovery follows as soon as a cause clears.
  std::uint32_t causes = kStopNone;
  if (estop_) causes |= kStopEStop;
  if (odometry_fault_ && config_.stop_on_odometry_error) causes |= kStopOdometryFault;
  const hal::TimeUs since_odom = now - (last_odom_time_ < 0 ? start_time_ : last_odom_time_);
  const hal::TimeUs since_scan = now - (last_scan_time_ < 0 ? start_time_ : last_scan_time_);
  if (since_odom > config_.odometry_timeout) causes |= kStopOdometryTimeout;
  if (since_scan > config_.laser_timeout) causes |= kStopLaserTimeout;
  stop_causes_ = causes;
  stats_.faults_seen |= causes;
  have_pose_ = current_pose(pose_);
  return true;
}

bool MappingController::current_pose(Pose2& out) const {
  if (config_.estimator == Estimator::kRbpfSlam) {
    if (!have_odom_) return false;
    out = rbpf_.current_pose({odom_.x, odom_.y, odom_.theta});
    return true;
  }
  if (config_.pose_source == PoseSource::kReference) {
    if (!have_reference_) return false;
    out = {reference_.x, reference_.y, reference_.theta};
    return true;
  }
  if (!have_odom_) return false;
  const Pose2 origin{odom_origin_.x, odom_origin_.y, odom_origin_.theta};
  out = compose(config_.start_pose, relative(origin, {odom_.x, odom_.y, odom_.theta}));
  return true;
}

bool MappingController::estimate(hal::TimeUs) {
  if (config_.estimator == Estimator::kRbpfSlam && rbpf_.update_pending()) return continue_slam();
  if (!scan_pending_) return false;
  scan_pending_ = false;
  if (!have_pose_) {
    ++stats_.scans_without_pose;
    return false;
  }
  return config_.estimator == Estimator::kRbpfSlam ? integrate_slam() : integrate_known_pose();
}

void MappingController::finish_estimates() {
  if (config_.estimator != Estimator::kRbpfSlam) return;
  // At most the pending update, then the scan that waited for it.
  for (int i = 0; i < 2 && (rbpf_.update_pending() || scan_pending_); ++i) {
    if (!rbpf_.update_pending()) estimate(0);
    if (rbpf_.update_pending()) finish_slam(rbpf_.continue_update(slam_scan_, 0));
  }
}

bool MappingController::measurement_scan(hal::TimeUs stamp) {
  return !measures_at_viewpoints() || look_.take_scan(stamp);
}

bool MappingController::integrate_known_pose() {
  const std::size_t refused = occupancy_.integrate(scan_, pose_, config_.beams) +
                              reflection_.integrate(scan_, pose_, config_.beams);
  stats_.cells_refused += refused;
  stats_.beams_skipped += occupancy_.last_counts().beams_skipped;
  ++stats_.scans_integrated;
  log_pose(scan_.stamp, pose_);
  if (config_.planner == Planner::kExplore && measurement_scan(scan_.stamp)) {
    explorer_.integrate(scan_, pose_, config_.beams);
  }
  return true;
}

bool MappingController::integrate_slam() {
  slam_scan_ = scan_;
  slam_odometry_ = {scan_odom_.x, scan_odom_.y, scan_odom_.theta};
  const UpdateResult r = rbpf_.begin_update(slam_scan_, slam_odometry_, slam_scan_.stamp);
  return r == UpdateResult::kPending ? continue_slam() : finish_slam(r);
}

bool MappingController::continue_slam() {
  const UpdateResult r = rbpf_.continue_update(slam_scan_, config_.slam_particles_per_cycle);
  return r == UpdateResult::kPending || finish_slam(r);
}

bool MappingController::finish_slam(UpdateResult r) {
  switch (r) {
    case UpdateResult::kSkipped:
      // Gated out of the filter; the coverage map still takes the scan at the current estimate,
      // so frontiers move with every scan, not only every metre.
      return measure_slam_scan();
    case UpdateResult::kRefused: ++stats_.slam_updates_refused; return true;
    case UpdateResult::kRejected: ++stats_.scans_rejected; return true;
    case UpdateResult::kPending: return true;  // (not passed here: continue_slam() carries it on)
    case UpdateResult::kFirstScan:
    case UpdateResult::kUpdated: break;
  }
  ++stats_.scans_integrated;
  pose_ = rbpf_.current_pose({odom_.x, odom_.y, odom_.theta});
  // The coverage map follows the estimate: the scan at the best particle's pose after its update.
  measure_slam_scan();
  return true;
}

bool MappingController::measure_slam_scan() {
  if (config_.planner != Planner::kExplore || !measurement_scan(slam_scan_.stamp)) return false;
  // At the filter's pose at the scan (the robot may have moved on since, if the update spanned
  // cycles).
  explorer_.integrate(slam_scan_, rbpf_.current_pose(slam_odometry_), config_.beams);
  return true;
}

void MappingController::log_pose(hal::TimeUs stamp, const Pose2& pose) {
  if (trajectory_count_ < trajectory_.size()) {
    trajectory_[trajectory_count_++] = {stamp, pose};
  } else {
    ++stats_.poses_dropped;
  }
}

bool MappingController::plan(hal::TimeUs now) {
  if (!have_pose_) return false;
  if (config_.planner == Planner::kTour) {
    follower_.advance(pose_);
    return true;
  }
  pursuit_.advance(pose_);
  // An escape moves the robot off its path for up to EscapeParams::timeout, longer than the
  // explorer's no-progress timeout: that must not cost the target.
  if (escape_.active()) explorer_.hold_progress(now);
  if (replan_) {
    explorer_.replan();
    replan_ = false;
  }
  // The measurement a decision waits for (Measurement::kAtViewpoints): a look around from here.
  // A look that timed out still ends the measurement, with the scans it took.
  if (explorer_.measurement_wanted()) {
    if (!look_started_) {
      look_.start(now, pose_);
      look_started_ = true;
    } else if (!look_.active()) {
      look_started_ = false;
      explorer_.measurement_taken();
    }
  }
  const bool worked = explorer_.step(now, pose_, pursuit_.done(), blocked_);
  blocked_ = false;
  if (explorer_.take_new_path()) pursuit_.set_path(explorer_.path(), pose_);
  // The decision asked for after an escape is made (or exploration ended): drive again.
  if (explorer_.state() != ExploreState::kDeciding) hold_for_plan_ = false;
  return worked;
}

bool MappingController::scan_blocks(const hal::DriveCommand& wanted) {
  if (!check_collision(scan_, config_.beams.laser_mount, wanted, config_.collision).blocked) return false;
  ++stats_.collision_stops;
  limiter_.reset();
  return true;
}

EscapeOutput MappingController::step_escape(hal::TimeUs now, double dt) {
  EscapeOutput e = escape_.step(now, pose_, scan_, config_.beams.laser_mount);
  if (e.status == EscapeStatus::kRunning && !e.halt) {
    e.command = limiter_.limit(e.command, dt);
    return e;
  }
  limiter_.reset();
  if (e.status == EscapeStatus::kRunning) ++stats_.collision_stops;  // its drive was blocked
  e.command = {now, 0.0, 0.0};
  return e;
}

hal::DriveCommand MappingController::tour_command(hal::TimeUs now, double dt) {
  escape_.note_pose(pose_);
  // Succeeded or failed, the next cycle heads for the waypoint again.
  if (escape_.active()) return step_escape(now, dt).command;
  const hal::DriveCommand wanted = limiter_.limit(follower_.command(pose_, now), dt);
  if (!scan_blocks(wanted)) {
    tour_blocked_since_ = kNotBlocked;
    return wanted;
  }
  // Blocked. Inside an obstacle's clearance the robot first gets out (as exploring does) and
  // heads for the waypoint again from there; standing blocked with no escape left for
  // give_up_after, it skips the waypoint.
  if (escape_.start(now, pose_, scan_, config_.beams.laser_mount)) {
    tour_blocked_since_ = kNotBlocked;
  } else if (tour_blocked_since_ == kNotBlocked) {
    tour_blocked_since_ = now;
  } else if (now - tour_blocked_since_ > config_.follower.give_up_after) {
    follower_.skip();
    tour_blocked_since_ = kNotBlocked;
  }
  return {now, 0.0, 0.0};
}

hal::DriveCommand MappingController::explore_command(hal::TimeUs now, double dt) {
  escape_.note_pose(pose_);
  if (explorer_.done()) {
    escape_.cancel();
    return limiter_.limit({now, 0.0, 0.0}, dt);
  }
  if (measures_at_viewpoints()) {
    // Measuring turns in place (a disc cannot hit anything that way); the decision that follows
    // is made standing, on the map of that measurement.
    if (explorer_.measurement_wanted() || look_.active()) return limiter_.limit(look_.command(now, pose_), dt);
    if (explorer_.state() == ExploreState::kDeciding) return limiter_.limit({now, 0.0, 0.0}, dt);
  }
  if (escape_.active()) {
    const EscapeOutput e = step_escape(now, dt);
    // Out of the clearance: a new plan from here, the robot standing meanwhile (the old path
    // leaves from the pose it escaped). A failed escape leaves the behaviour below: re-plan.
    if (e.status == EscapeStatus::kSucceeded) replan_ = hold_for_plan_ = true;
    if (e.status == EscapeStatus::kFailed) blocked_ = true;
    return e.command;
  }
  // Deciding with no path left to follow, or waiting for the decision after an escape: rest.
  if (pursuit_.done() || hold_for_plan_) return limiter_.limit({now, 0.0, 0.0}, dt);
  const hal::DriveCommand wanted = limiter_.limit(pursuit_.command(pose_, now), dt);
  if (!scan_blocks(wanted)) return wanted;
  // The arc towards the path is blocked. Facing the path first often clears it (an obstacle
  // beside the robot lies off the straight line); a robot that already faces its path and is
  // still blocked has an obstacle ahead or inside its clearance. Inside the clearance every new
  // path would leave from here again, so it first gets out (core/control/escape.hpp); otherwise,
  // or when the escapes near here are used up, it stops and asks for a new plan.
  constexpr double kFacingPath = 0.1;  // rad
  if (std::abs(pursuit_.heading_error(pose_)) > kFacingPath) return pursuit_.turn_command(pose_, now);
  if (escape_.start(now, pose_, scan_, config_.beams.laser_mount)) return {now, 0.0, 0.0};
  blocked_ = true;
  return {now, 0.0, 0.0};
}

bool MappingController::control(hal::TimeUs now, hal::TimeUs period) {
  std::uint32_t causes = stop_causes_;
  if (stats_.cells_refused > 0 || stats_.slam_updates_refused > 0) causes |= kStopMapFull;
  if (!have_pose_) causes |= kStopDeviceFault;
  stats_.faults_seen |= causes;
  if (causes != kStopNone) {
    ++stats_.stop_cycles;
    if (causes & kStopEStop) ++stats_.estop_cycles;
    limiter_.reset();
    command_ = gate_.apply({now, 0.0, 0.0}, causes);
    return true;
  }
  // Steer from the freshest pose, at the control rate.
  const double dt = hal::to_seconds(period);
  const hal::DriveCommand wanted =
      config_.planner == Planner::kExplore ? explore_command(now, dt) : tour_command(now, dt);
  command_ = gate_.apply(wanted, causes);
  return true;
}

bool MappingController::actuate(hal::TimeUs now) {
  command_.stamp = now;
  if (devices_.drive->write(now, command_) != hal::WriteStatus::kOk) ++stats_.drive_errors;
  if (devices_.led != nullptr) {
    hal::LedPattern pattern = hal::LedPattern::kSolid;
    if (stop_causes_ != kStopNone) pattern = hal::LedPattern::kFastBlink;
    else if (route_done()) pattern = hal::LedPattern::kSlowBlink;
    devices_.led->write(now, pattern);
  }
  return true;
}

}  // namespace core
