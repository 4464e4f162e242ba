#pragma once
// A simulated 2D laser: casts each beam through the world grid with the same cell traversal the
// mapper uses, then adds Gaussian range noise and random dropouts. Beams that hit nothing within
// range_max, or leave the grid, report range_max ("no return"). Remembers which wall cells any beam hit, so a map can
// be scored against the walls the laser actually saw.
#include <cstdint>
#include <span>

#include "core/math/pose2.hpp"
#include "core/math/rng.hpp"
#include "hal/laser.hpp"
#include "sim_hal/robot/world_view.hpp"

namespace sim {

struct LaserSpec {
  double fov_deg = 180.0;
  std::uint16_t beams = 181;
  double range_max = 30.0;  // m
  double range_min = 0.05;  // m
  double rate_hz = 10.0;
  double range_sigma = 0.01;  // m
  double dropout_probability = 0.005;
  core::Pose2 mount{};  // laser pose in the robot frame

  static LaserSpec sick_lms() { return {}; }
  static LaserSpec hokuyo_urg() { return {240.0, 683, 5.6, 0.02, 10.0, 0.01, 0.005, {}}; }
};

class SimLaser final : public hal::LaserScanner {
 public:
  // `seen` (one byte per world cell, zeroed by the caller) receives 1 for every wall cell hit;
  // it may be empty when nobody scores the map.
  bool init(const WorldView& world, const LaserSpec& spec, std::uint64_t seed, std::span<std::uint8_t> seen);

  // Called by the simulator every physics step with the true pose.
  void tick(hal::TimeUs now, const core::Pose2& true_pose);

  hal::ReadStatus read(hal::TimeUs now, hal::LaserScan& out) override;
  const hal::DeviceCounters& counters() const override { return counters_; }
  void set_stalled(bool stalled) { stalled_ = stalled; }
  const LaserSpec& spec() const { return spec_; }
  // Scans cast so far, and the last one's stamp and true pose (ground truth for the estimate).
  std::uint64_t casts() const { return casts_; }
  hal::TimeUs last_stamp() const { return scan_.stamp; }
  const core::Pose2& last_pose() const { return last_pose_; }

 private:
  void cast(const core::Pose2& pose);

  WorldView world_{};
  LaserSpec spec_{};
  core::Rng rng_{};
  std::span<std::uint8_t> seen_{};
  hal::LaserScan scan_{};
  bool fresh_ = false;
  bool stalled_ = false;
  hal::TimeUs period_ = 100'000;
  hal::TimeUs next_ = 0;
  hal::DeviceCounters counters_{};
  std::uint64_t casts_ = 0;
  core::Pose2 last_pose_{};
};

}  // namespace sim
