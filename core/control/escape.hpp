#pragma once
// Getting the robot out of a pose where an obstacle lies inside the planner's clearance, before
// it asks for a new plan.
//
// Why it is needed: the planner keeps the robot's centre `trigger_distance` (robot radius +
// planning margin) from every obstacle, but a robot that ended up closer (a corner it turned
// past, a door jamb) plans from the nearest passable cell, so every new path leaves from where
// it stands and the first arc again sweeps the obstacle. The collision check then stops it while
// it already faces its path, the explorer re-plans from the same pose, and target after target
// is blacklisted (office, scan counting, seed 9: 24 targets, the run ended at 84 %).
//
// What it does: the laser sees only the front half, so the robot never drives into space it has
// not just looked at. It scores headings all round by how far they take it from the obstacle
// points it remembers (the near endpoints of every scan taken during the attempt, kept in the
// map frame so an obstacle that the robot turned away from still counts), turns on the spot to
// the best one (a round robot sweeps no new area turning), waits for a scan taken at the new
// heading, and drives forward slowly, at most `max_distance`, while the collision check on that
// scan and on the remembered points stays free. It stops when every remembered point is at least
// `clear_distance` away. If the drive is blocked at once, the scan it saw is remembered and the
// next best heading is tried, at most kMaxTries turns per attempt. Before choosing the first
// heading it also waits for a scan taken standing still, so the remembered points are not
// smeared by the turn it may have been making when it was stopped.
//
// Why not reverse: behind the robot is outside the laser's view; the space it drove through is
// free in the map only as far as the map is right, and a person may have stepped in since.
//
// Bounded: at most `max_attempts` attempts while the robot stays within `reset_distance` of
// where the last one started, each limited to `timeout`; a refused or failed attempt leaves the
// controller's previous behaviour (stop, re-plan, three stops blacklist the target). Time is an
// input; the result depends only on the poses, scans and times handed in.
#include <cstddef>
#include <cstdint>

#include "core/containers/fixed_vector.hpp"
#include "core/control/collision_check.hpp"
#include "core/control/waypoint_follower.hpp"
#include "core/math/pose2.hpp"
#include "hal/drive.hpp"
#include "hal/laser.hpp"
#include "hal/time.hpp"

namespace core {

struct EscapeParams {
  // m from the robot's centre: an attempt starts only with a scan endpoint this close. Robot
  // radius 0.25 + planning margin 0.10 (ExploreParams::cost): a robot outside it gets paths that
  // keep clear, and a block there is an obstacle ahead for the planner to route around.
  double trigger_distance = 0.35;
  // m: done once every remembered point is this far: the planner's clearance plus one 10 cm
  // planning cell, so the robot's own cell is passable and the new path leaves from it.
  double clear_distance = 0.45;
  double max_distance = 0.5;   // m driven per attempt
  double min_distance = 0.05;  // m; a drive blocked sooner did not help: try the next heading
  double speed = 0.15;         // m/s; the collision check's 1 s horizon then covers 0.2 m
  double turn_gain = 1.5;      // (rad/s) per rad of heading error, as PursuitParams
  double min_turn_rate = 0.2;  // rad/s; the proportional turn never crawls slower
  double heading_tolerance = 0.05;  // rad
  // us after the turn before a scan counts as taken at the new heading: one period of a 10 Hz
  // laser, so the scan did not start while the robot was still turning.
  hal::TimeUs settle = 100'000;
  hal::TimeUs timeout = 20'000'000;  // us per attempt (a half turn and the drive take < 10 s)
  int max_attempts = 3;              // attempts while the robot stays near where the last started
  double reset_distance = 1.0;       // m from that place; farther, the count starts again
};

enum class EscapeStatus : std::uint8_t {
  kIdle,       // no attempt running
  kRunning,    // send `command`
  kSucceeded,  // the robot is clear: re-plan from here
  kFailed,     // no free heading, or the timeout: the robot stands, re-plan as before
};

struct EscapeOutput {
  EscapeStatus status = EscapeStatus::kIdle;
  hal::DriveCommand command{};
  bool halt = false;  // the drive was blocked: stop at once, not along the acceleration ramp
};

struct EscapeStats {
  std::uint64_t attempts = 0;
  std::uint64_t succeeded = 0;
  std::uint64_t failed = 0;
  std::uint64_t refused = 0;          // max_attempts reached near one place
  std::uint64_t points_dropped = 0;   // near endpoints beyond kMaxPoints (the farthest are dropped)
};

class Escape {
 public:
  // Near scan endpoints remembered per attempt: a 181-beam scan of a wall 0.3 m away has about
  // 60 endpoints within clear_distance + max_distance; 256 hold four such scans. When full, a
  // nearer point replaces the farthest (the near ones decide the heading and the check).
  static constexpr std::size_t kMaxPoints = 256;
  static constexpr int kHeadings = 16;  // candidate headings, 22.5 degrees apart
  static constexpr int kMaxTries = 4;   // turns per attempt

  void set_params(const EscapeParams& p, const CollisionParams& collision) {
    params_ = p;
    collision_ = collision;
  }

  // Every control cycle: the attempt count restarts once the robot is `reset_distance` away
  // from where the last attempt started.
  void note_pose(const Pose2& pose);

  // The robot is blocked while facing its path. Starts an attempt when a scan endpoint lies
  // within trigger_distance and attempts are left; false: nothing to escape from, or refused.
  bool start(hal::TimeUs now, const Pose2& pose, const hal::LaserScan& scan, const Pose2& laser_mount);

  // One control cycle of a running attempt (kIdle when none runs).
  EscapeOutput step(hal::TimeUs now, const Pose2& pose, const hal::LaserScan& scan, const Pose2& laser_mount);

  void cancel() { phase_ = Phase::kIdle; }
  bool active() const { return phase_ != Phase::kIdle; }
  double heading() const { return heading_; }  // the heading being turned to or driven
  const EscapeStats& stats() const { return stats_; }
  std::span<const Waypoint> points() const { return points_.span(); }

 private:
  // kLook: standing still until a scan taken at the current heading arrives.
  enum class Phase : std::uint8_t { kIdle, kLook, kTurn, kDrive };

  void remember(const hal::LaserScan& scan, const Pose2& pose, const Pose2& laser_mount);
  double nearest_point(const Pose2& pose) const;
  // The best heading not tried yet in this attempt (false: none admissible).
  bool choose_heading(const Pose2& pose);
  EscapeOutput finish(EscapeStatus status, hal::TimeUs now);
  bool blocked(const hal::LaserScan& scan, const Pose2& laser_mount, const Pose2& pose,
               const hal::DriveCommand& command) const;
  hal::DriveCommand drive_command(hal::TimeUs now, const Pose2& pose) const;
  EscapeOutput look(hal::TimeUs now);

  EscapeParams params_{};
  CollisionParams collision_{};
  Phase phase_ = Phase::kIdle;
  FixedVector<Waypoint, kMaxPoints> points_;
  std::uint32_t tried_ = 0;  // bit k: heading k was turned to in this attempt
  int tries_ = 0;
  double heading_ = 0.0;
  bool heading_open_ = false;  // false once a drive along heading_ was blocked
  hal::TimeUs started_ = 0;
  hal::TimeUs still_since_ = 0;  // kLook: the robot stands still since then
  hal::TimeUs last_scan_ = -1;  // stamp of the last scan remembered
  Pose2 drive_from_{};
  int attempts_ = 0;
  Waypoint anchor_{};  // where the last attempt started
  EscapeStats stats_{};
};

}  // namespace core
