#include "firmware/run/sim_session.hpp"

#include <cmath>

#include "firmware/run/explore_setup.hpp"
#include "firmware/run/slam_setup.hpp"
#include "firmware/run/task_plan.hpp"

namespace firmware {
std::string SimSession::init(const Options& o, core::Arena& arena) {
  if (o.mode != Mode::kMap && o.mode != Mode::kSlam && o.mode != Mode::kExplore) {
    return std::string("--mode ") + to_string(o.mode) + " is not available in this build yet (map, slam or explore)";
  }
  const bool explore = o.mode == Mode::kExplore;
  if (std::string err = load_scenario(o, scenario_); !err.empty()) return err;
  core::GridGeometry map_geometry;
  if (std::string err = map_geometry_for(scenario_.geometry, map_geometry); !err.empty()) return err;

  sim::SimRobotConfig rc;
  rc.seed = o.seed;
  rc.physics_step = kBasePeriodUs;
  rc.laser = o.laser == "hokuyo" ? sim::LaserSpec::hokuyo_urg() : sim::LaserSpec::sick_lms();
  if (o.laser_rate_hz) rc.laser.rate_hz = *o.laser_rate_hz;
  rc.odometry_error = o.odometry_noise == "none" ? sim::OdometryErrorModel::none() : sim::OdometryErrorModel::typical();
  seen_.assign(scenario_.walls.size(), 0);
  if (!robot_.init(scenario_.view(), rc, scenario_.start, seen_)) {
    return "the start pose collides with a wall (robot radius " + std::to_string(rc.base.robot_radius) + " m)";
  }
  // One entry per scan of the run (and a few spare), reserved now: the loop allocates nothing.
  // At most kMaxTruthPoses (32 MiB, 29 h at 10 Hz): a longer run counts the rest as dropped.
  const double scans = sim_duration_s(o) * rc.laser.rate_hz + 4.0;
  truth_.reserve(scans < static_cast<double>(kMaxTruthPoses) ? static_cast<std::size_t>(scans) : kMaxTruthPoses);
  record_truth();
  for (const EStopPress& p : o.estop_presses) {
    if (!robot_.estop().add_press(hal::from_seconds(p.start_s), hal::from_seconds(p.start_s + p.duration_s))) {
      return "too many --estop-at presses (at most 16)";
    }
  }

  core::ControllerConfig cc;
  cc.pose_source = o.pose_source == "odometry" ? core::PoseSource::kOdometry : core::PoseSource::kReference;
  cc.start_pose = scenario_.start;
  cc.map_geometry = map_geometry;
  cc.beams.usable_range = rc.laser.range_max;
  cc.beams.laser_mount = rc.laser.mount;
  // Known-pose mapping keeps one map: a patch for every patch of its extent suffices.
  cc.patch_pool_size = static_cast<std::size_t>(map_geometry.width / core::config::kPatchSide) *
                       static_cast<std::size_t>(map_geometry.height / core::config::kPatchSide);
  if (o.mode == Mode::kSlam || (explore && o.explore_pose == "slam")) {
    // SLAM maps in the world's grid, starting at the start pose, so the result can be scored.
    cc.estimator = core::Estimator::kRbpfSlam;
    cc.slam = slam_params(o, scenario_.start, std::fmin(o.usable_range, rc.laser.range_max));
    cc.slam_particles_per_cycle = slam_particles_per_cycle(o, false);
    cc.slam.map_geometry = map_geometry;
    cc.slam.beams.laser_mount = rc.laser.mount;
  }
  if (explore) {
    cc.planner = core::Planner::kExplore;
    cc.explore = explore_params(o, rc.base.robot_radius);
    cc.collision.robot_radius = rc.base.robot_radius;
    cc.collision.max_decel = cc.limits.max_accel;
    // The tour is the world's, not the robot's: exploring starts with no route.
  }
  core::Devices devices = robot_.devices();
  devices.meter = &wall_;
  const std::span<const core::Waypoint> route = explore ? std::span<const core::Waypoint>{} : scenario_.tour;
  if (core::Status s = controller_.init(arena, cc, devices, route); s != core::Status::kOk) {
    return std::string("controller init failed: ") + core::to_string(s);
  }
  if (core::Status s = build_task_table(arena, controller_, tasks_); s != core::Status::kOk) {
    return std::string("task table init failed: ") + core::to_string(s);
  }
  arena.seal();
  return "";
}

void SimSession::cycle() {
  robot_.step();
  record_truth();
  tasks_.run_cycle(robot_.now(), wall_);
}

void SimSession::record_truth() {
  const sim::SimLaser& laser = robot_.laser();
  if (laser.casts() == truth_casts_) return;
  truth_casts_ = laser.casts();
  if (truth_.size() == truth_.capacity()) {
    ++truth_dropped_;
    return;
  }
  truth_.push_back({laser.last_stamp(), laser.last_pose()});
}

std::function<core::CellClass(core::CellIndex)> SimSession::classifier() const {
  if (controller_.estimator() == core::Estimator::kRbpfSlam) {
    const core::SlamMap& m = controller_.slam().map(controller_.slam().best_particle());
    return [&m](core::CellIndex c) { return m.classify(c); };
  }
  const core::OccupancyGrid& g = controller_.occupancy();
  return [&g](core::CellIndex c) { return g.classify(c); };
}

sim::MapScore SimSession::score() const { return sim::score_map(scenario_.view(), seen_, classifier()); }

sim::ExploreScore SimSession::explore_score() const {
  const core::CoverageMap& coverage = controller_.explorer().coverage();
  const double threshold = controller_.explorer().params().entropy_threshold;
  return sim::score_exploration(scenario_.view(), scenario_.start, robot_.config().base.robot_radius, classifier(), [&](core::CellIndex c) {
    return coverage.entropy(c) >= threshold;
  });
}

sim::ExploreScore SimSession::coverage_explore_score() const {
  const core::CoverageMap& coverage = controller_.explorer().coverage();
  const double threshold = controller_.explorer().params().entropy_threshold;
  const double free_below = controller_.explorer().params().frontier.free_probability;
  const auto classify = [&](core::CellIndex c) {
    if (coverage.observations(c) == 0 || !(coverage.entropy(c) < threshold)) return core::CellClass::kUnknown;
    return coverage.mean_coverage(c) < free_below ? core::CellClass::kFree : core::CellClass::kOccupied;
  };
  return sim::score_exploration(scenario_.view(), scenario_.start, robot_.config().base.robot_radius, classify,
                                [&](core::CellIndex c) { return coverage.entropy(c) >= threshold; });
}

bool SimSession::tour_complete() const {
  return controller_.route_done() && robot_.base().v() == 0.0 && robot_.base().w() == 0.0;
}

}  // namespace firmware
