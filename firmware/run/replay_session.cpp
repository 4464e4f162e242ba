#include "firmware/run/replay_session.hpp"

#include "firmware/run/known_pose_pool.hpp"
#include "firmware/run/map_extent.hpp"
#include "firmware/run/slam_setup.hpp"
#include "firmware/run/task_plan.hpp"

namespace firmware {

std::string ReplaySession::init(const Options& o, core::Arena& arena) {
  if (o.log.empty()) return "--hal replay needs --log FILE";
  if (o.mode != Mode::kSlam && o.mode != Mode::kMap) {
    return std::string("--mode ") + to_string(o.mode) + " is not available with --hal replay (map or slam)";
  }
  if (!hal_.open(o.log.c_str())) return std::string("cannot replay '") + o.log + "': " + hal_.error();
  if (!hal_.first_stamp()) return "log '" + o.log + "' holds no laser or odometry record";
  start_ = now_ = *hal_.first_stamp();

  core::ControllerConfig cc;
  // The map frame starts at the first odometry pose of the log (corrected logs: their frame).
  cc.pose_source = core::PoseSource::kOdometry;
  cc.estimator = o.mode == Mode::kSlam ? core::Estimator::kRbpfSlam : core::Estimator::kKnownPoses;
  cc.slam = slam_params(o, core::Pose2{}, o.usable_range);
  cc.slam_particles_per_cycle = slam_particles_per_cycle(o, true);
  cc.map_geometry = cc.slam.map_geometry;
  cc.beams.usable_range = o.usable_range;
  if (std::string err = known_pose_pool(o, cc); !err.empty()) return err;
  if (std::string err = start_outside_map(cc.map_geometry, core::Pose2{}); !err.empty()) return err;
  // A log has gaps (the robot stood still, the logger paused): no stop causes from silence.
  cc.odometry_timeout = cc.laser_timeout = hal::kUsPerSecond * 3600;
  const core::Devices devices{&hal_.odometry(), &hal_.laser(), &drive_, &estop_, nullptr, nullptr};
  if (core::Status s = controller_.init(arena, cc, devices, {}); s != core::Status::kOk) {
    return std::string("controller init failed: ") + core::to_string(s);
  }
  if (core::Status s = build_task_table(arena, controller_, tasks_); s != core::Status::kOk) {
    return std::string("task table init failed: ") + core::to_string(s);
  }
  arena.seal();
  return "";
}

void ReplaySession::cycle() {
  const std::optional<hal::TimeUs> next = hal_.next_stamp();
  if (next && *next - now_ > kMaxIdleLogTime) {
    ++skipped_gaps_;
    skipped_time_ += *next - kBasePeriodUs - now_;
    now_ = *next - kBasePeriodUs;
  }
  now_ += kBasePeriodUs;
  tasks_.run_cycle(now_, wall_);
}

}  // namespace firmware
