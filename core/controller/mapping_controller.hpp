#pragma once
// The onboard controller's cycle in ros2_control style: sense (read) -> estimate -> plan ->
// control -> actuate (write), each called by the task table with the time handed in.
//
// Two estimators share the cycle: mapping with known poses (thesis ch. 2: each scan integrated at
// the pose from the pose reference or from odometry) and Rao-Blackwellized SLAM (thesis ch. 6).
// Two planners: a scripted tour of waypoints, or autonomous exploration (thesis ch. 3), which
// chooses its own goals and drives them with pure pursuit behind a collision check on the scan.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/control/collision_check.hpp"
#include "core/control/escape.hpp"
#include "core/control/look_around.hpp"
#include "core/control/pure_pursuit.hpp"
#include "core/control/safety_gate.hpp"
#include "core/control/velocity_limiter.hpp"
#include "core/control/waypoint_follower.hpp"
#include "core/explore/explorer.hpp"
#include "core/map/occupancy_grid.hpp"
#include "core/map/reflection_map.hpp"
#include "core/memory/arena.hpp"
#include "core/slam/rbpf.hpp"
#include "hal/digital_io.hpp"
#include "hal/drive.hpp"
#include "hal/laser.hpp"
#include "hal/odometry.hpp"
#include "hal/pose_reference.hpp"

namespace core {

struct Devices {
  hal::WheelOdometry* odometry = nullptr;       // required
  hal::LaserScanner* laser = nullptr;           // required
  hal::DriveOutput* drive = nullptr;            // required
  hal::EStopInput* estop = nullptr;             // required: a robot without one must not move
  hal::StatusLed* led = nullptr;                // optional
  hal::PoseReference* pose_reference = nullptr; // required when poses come from the reference
  hal::MonotonicClock* meter = nullptr;         // optional: measures exploration decisions' time
};

enum class PoseSource : std::uint8_t { kReference, kOdometry };
enum class Estimator : std::uint8_t { kKnownPoses, kRbpfSlam };
enum class Planner : std::uint8_t { kTour, kExplore };

struct ControllerConfig {
  Estimator estimator = Estimator::kKnownPoses;
  RbpfParams slam{};  // kRbpfSlam: map geometry, pools and start pose come from here
  PoseSource pose_source = PoseSource::kReference;
  Pose2 start_pose{};  // the map-frame pose at which odometry starts (kOdometry)
  GridGeometry map_geometry{};
  OccupancyParams occupancy{};
  BeamModelParams beams{};
  VelocityLimits limits{};
  FollowerParams follower{};
  Planner planner = Planner::kTour;
  ExploreParams explore{};      // kExplore: coverage map and decisions over map_geometry
  PursuitParams pursuit{};      // kExplore: path following
  CollisionParams collision{};  // kExplore: the scan-based check before every command
  EscapeParams escape{};        // kExplore: getting out of an obstacle's clearance before re-planning
  LookAroundParams look{};      // kExplore with Measurement::kAtViewpoints: the measurement before a decision
  hal::TimeUs odometry_timeout = 200'000;
  hal::TimeUs laser_timeout = 500'000;
  // A kError from the odometry read raises kStopOdometryFault until a read returns kOk (a
  // backend whose kError means "faulted device", such as a CAN node). Off: errors are counted only.
  bool stop_on_odometry_error = false;
  // kRbpfSlam: the particles whose proposals one estimate run computes, and then the maps one
  // run updates (0: the whole update in one run). An update then spans about twice
  // ceil(particles / this) cycles, so that the control task after it keeps its deadline
  // (DESIGN.md section 4); the result is bit-identical either way, but the new estimate reaches
  // the planner ceil(particles / this) cycles after its scan.
  std::size_t slam_particles_per_cycle = 0;
  std::size_t max_logged_poses = config::kMaxLoggedPoses;
  std::size_t patch_pool_size = config::kMaxPatches;
};

struct StampedPose {
  hal::TimeUs stamp = 0;
  Pose2 pose{};
};

struct ControllerStats {
  std::uint64_t scans_received = 0;
  std::uint64_t scans_integrated = 0;
  std::uint64_t scans_without_pose = 0;  // scan arrived before any pose: dropped, counted
  std::uint64_t slam_updates_refused = 0; // a SLAM pool could have been exhausted: update refused
  std::uint64_t scans_rejected = 0;       // SLAM input unusable (non-finite odometry, no usable beam)
  std::uint64_t scans_overwritten = 0;    // a scan replaced by the next before estimate took it (a SLAM update spanning cycles)
  std::uint64_t laser_errors = 0;
  std::uint64_t odometry_errors = 0;
  std::uint64_t estop_cycles = 0;
  std::uint64_t stop_cycles = 0;          // cycles in which any stop cause forced zero velocity
  std::uint64_t cells_refused = 0;        // map writes refused (patch pool exhausted)
  std::uint64_t poses_dropped = 0;        // trajectory log full
  std::uint64_t drive_errors = 0;
  std::uint64_t beams_skipped = 0;
  std::uint64_t collision_stops = 0;     // cycles in which the collision check zeroed the command
  std::uint32_t faults_seen = 0;          // union of every stop cause that ever fired
};

class MappingController {
 public:
  Status init(Arena& arena, const ControllerConfig& config, const Devices& devices,
              std::span<const Waypoint> route);

  // Each returns whether it did work this cycle (see core::TaskFunction).
  bool sense(hal::TimeUs now);
  bool estimate(hal::TimeUs now);
  bool plan(hal::TimeUs now);
  bool control(hal::TimeUs now, hal::TimeUs period);
  bool actuate(hal::TimeUs now);
  // At the end of a run: the SLAM update still spread over cycles, and a scan waiting behind it,
  // taken in now, so that the outputs hold every scan whatever slam_particles_per_cycle is.
  void finish_estimates();

  // Task-table entry points (context = this).
  static bool sense_task(void* c, hal::TimeUs now, hal::TimeUs) { return static_cast<MappingController*>(c)->sense(now); }
  static bool estimate_task(void* c, hal::TimeUs now, hal::TimeUs) { return static_cast<MappingController*>(c)->estimate(now); }
  static bool plan_task(void* c, hal::TimeUs now, hal::TimeUs) { return static_cast<MappingController*>(c)->plan(now); }
  static bool control_task(void* c, hal::TimeUs now, hal::TimeUs p) { return static_cast<MappingController*>(c)->control(now, p); }
  static bool actuate_task(void* c, hal::TimeUs now, hal::TimeUs) { return static_cast<MappingController*>(c)->actuate(now); }

  // The tour is driven, or exploration has terminated.
  bool route_done() const { return config_.planner == Planner::kExplore ? explorer_.done() : follower_.done(); }
  Planner planner() const { return config_.planner; }
  const Explorer& explorer() const { return explorer_; }
  const PurePursuit& pursuit() const { return pursuit_; }
  const Escape& escape() const { return escape_; }
  const OccupancyGrid& occupancy() const { return occupancy_; }
  const ReflectionMap& reflection() const { return reflection_; }
  const Rbpf& slam() const { return rbpf_; }
  Estimator estimator() const { return config_.estimator; }
  const PatchPool<LogOdds>& occupancy_pool() const { return occupancy_pool_; }
  const PatchPool<ReflectionCell>& reflection_pool() const { return reflection_pool_; }
  std::span<const StampedPose> trajectory() const { return trajectory_.first(trajectory_count_); }
  std::size_t trajectory_capacity() const { return trajectory_.size(); }
  const ControllerStats& stats() const { return stats_; }
  const hal::DriveCommand& last_command() const { return command_; }
  std::uint32_t stop_causes() const { return stop_causes_; }
  const Pose2& pose() const { return pose_; }
  const WaypointFollower& follower() const { return follower_; }

 private:
  bool current_pose(Pose2& out) const;
  bool integrate_known_pose();
  // The pending scan into the filter: begins its update, which continue_slam() carries on in
  // later cycles (slam_particles_per_cycle), and finish_slam() completes.
  bool integrate_slam();
  bool continue_slam();
  bool finish_slam(UpdateResult r);
  // The SLAM update's scan into the coverage map (see measurement_scan); false when it takes none.
  bool measure_slam_scan();
  // Whether the scan stamped `stamp` goes into the coverage map: every scan, or with
  // Measurement::kAtViewpoints the look's scans only. The maps that are the run's output take
  // every scan either way (the laser runs; only the exploration's knowledge is rationed).
  bool measurement_scan(hal::TimeUs stamp);
  bool measures_at_viewpoints() const {
    return config_.planner == Planner::kExplore && config_.explore.measurement == Measurement::kAtViewpoints;
  }
  hal::DriveCommand explore_command(hal::TimeUs now, double dt);
  // The scripted tour's command, stopped when the current scan blocks it: the tour steers by the
  // estimate, and a wrong estimate must not drive the robot into what the laser sees.
  hal::DriveCommand tour_command(hal::TimeUs now, double dt);
  // Whether the current scan blocks `wanted` (the short-horizon check); a blocked command is
  // counted and resets the velocity limiter.
  bool scan_blocks(const hal::DriveCommand& wanted);
  // One cycle of the running escape, for the tour and for exploring: its status, and the command
  // to send (limited while it drives; zero, with the limiter reset, once it stopped or its drive
  // was blocked, which counts as a collision stop).
  EscapeOutput step_escape(hal::TimeUs now, double dt);
  void log_pose(hal::TimeUs stamp, const Pose2& pose);

  ControllerConfig config_{};
  Devices devices_{};
  PatchPool<LogOdds> occupancy_pool_;
  PatchPool<ReflectionCell> reflection_pool_;
  OccupancyGrid occupancy_;
  ReflectionMap reflection_;
  Rbpf rbpf_;
  WaypointFollower follower_;
  Explorer explorer_;
  PurePursuit pursuit_;
  bool blocked_ = false;  // the collision check stopped the robot since the last plan step
  Escape escape_;
  // Since when the tour has stood blocked with no escape to try (kNotBlocked: it is not).
  static constexpr hal::TimeUs kNotBlocked = -1;
  hal::TimeUs tour_blocked_since_ = kNotBlocked;
  bool replan_ = false;         // an escape ended: the explorer decides again from here
  bool hold_for_plan_ = false;  // and the robot stands until that decision is made
  LookAround look_;
  bool look_started_ = false;  // look_ runs (or just ended) for the measurement the explorer waits for
  VelocityLimiter limiter_;
  SafetyGate gate_;
  std::span<StampedPose> trajectory_{};
  std::size_t trajectory_count_ = 0;

  // Latest inputs, written by sense().
  hal::LaserScan scan_{};
  bool scan_pending_ = false;
  hal::OdometrySample scan_odom_{};  // the odometry when scan_ arrived
  // The scan of the SLAM update in progress and its odometry: new scans arrive in scan_ meanwhile.
  hal::LaserScan slam_scan_{};
  Pose2 slam_odometry_{};
  hal::OdometrySample odom_{};
  hal::OdometrySample odom_origin_{};
  bool have_odom_ = false;
  hal::PoseSample reference_{};
  bool have_reference_ = false;
  bool estop_ = false;
  bool odometry_fault_ = false;
  hal::TimeUs last_odom_time_ = -1;
  hal::TimeUs last_scan_time_ = -1;
  hal::TimeUs start_time_ = -1;

  Pose2 pose_{};
  bool have_pose_ = false;
  std::uint32_t stop_causes_ = kStopNone;
  hal::DriveCommand command_{};
  ControllerStats stats_{};
};

}  // namespace core
