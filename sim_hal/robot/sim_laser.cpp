#include "sim_hal/robot/sim_laser.hpp"

#include <cmath>
#include <numbers>

#include "core/grid/ray_trace.hpp"

namespace sim {

bool SimLaser::init(const WorldView& world, const LaserSpec& spec, std::uint64_t seed,
                    std::span<std::uint8_t> seen) {
  if (spec.beams < 2 || spec.beams > core::config::kMaxBeams || !(spec.fov_deg > 0.0) || spec.fov_deg > 360.0 ||
      !(spec.range_max > spec.range_min) || !(spec.rate_hz > 0.0) || !(spec.range_sigma >= 0.0) ||
      !(spec.dropout_probability >= 0.0 && spec.dropout_probability <= 1.0)) {
    return false;
  }
  world_ = world;
  spec_ = spec;
  rng_.reseed(seed);
  seen_ = seen;
  period_ = hal::from_seconds(1.0 / spec.rate_hz);
  const double fov = spec.fov_deg * std::numbers::pi / 180.0;
  scan_.beam_count = spec.beams;
  scan_.angle_min = static_cast<float>(-fov / 2.0);
  scan_.angle_increment = static_cast<float>(fov / (spec.beams - 1));
  scan_.range_min = static_cast<float>(spec.range_min);
  scan_.range_max = static_cast<float>(spec.range_max);
  return true;
}

void SimLaser::tick(hal::TimeUs now, const core::Pose2& true_pose) {
  if (stalled_ || now < next_) return;
  // On the laser's own schedule, not from the tick that took the scan: a period that is not a
  // whole number of physics steps (40 Hz on 10 ms steps) keeps its mean rate, the scans landing
  // on the steps around it. After a stall the schedule restarts from now.
  next_ = next_ + period_ > now ? next_ + period_ : now + period_;
  scan_.stamp = now;
  cast(true_pose);
  ++casts_;
  last_pose_ = true_pose;
  fresh_ = true;
}

void SimLaser::cast(const core::Pose2& pose) {
  const core::Pose2 sensor = core::compose(pose, spec_.mount);
  const core::GridGeometry& g = world_.geometry;
  for (std::size_t i = 0; i < spec_.beams; ++i) {
    const double a = sensor.theta + scan_.angle_min + static_cast<double>(i) * scan_.angle_increment;
    const double ex = sensor.x + spec_.range_max * std::cos(a);
    const double ey = sensor.y + spec_.range_max * std::sin(a);
    double range = spec_.range_max;
    core::CellIndex hit_cell{};
    bool hit = false;
    double t_wall = 0.0;
    // The return comes from the middle of the beam's chord through the first wall cell: an
    // occupied map_server pixel holds an obstacle somewhere inside it, not on its edge. (Putting
    // the surface on the pixel edge would make every wall lie exactly on a map cell boundary, a
    // case no real building has, and split noisy endpoints evenly between two cells.)
    trace_ray(g, sensor.x, sensor.y, ex, ey, [&](core::CellIndex c, double t) {
      if (hit) {
        range = 0.5 * (t_wall + t) * spec_.range_max;
        return false;
      }
      if (!world_.is_wall(c)) return true;
      t_wall = t;
      hit_cell = c;
      hit = true;
      range = 0.5 * (t_wall + 1.0) * spec_.range_max;  // if the wall cell is the last one
      return true;
    });
    if (hit && !seen_.empty() && g.contains(hit_cell)) {
      seen_[static_cast<std::size_t>(hit_cell.y) * g.width + hit_cell.x] = 1;
    }
    double measured = range;
    if (hit) measured += rng_.gaussian(spec_.range_sigma);
    bool valid = rng_.uniform() >= spec_.dropout_probability;
    if (measured < spec_.range_min) valid = false;
    if (measured > spec_.range_max) measured = spec_.range_max;
    scan_.ranges[i] = static_cast<float>(measured);
    scan_.valid[i] = valid ? 1 : 0;
  }
}

hal::ReadStatus SimLaser::read(hal::TimeUs, hal::LaserScan& out) {
  if (!fresh_) return hal::ReadStatus::kNoData;
  fresh_ = false;
  out.stamp = scan_.stamp;
  out.angle_min = scan_.angle_min;
  out.angle_increment = scan_.angle_increment;
  out.range_min = scan_.range_min;
  out.range_max = scan_.range_max;
  out.beam_count = scan_.beam_count;
  for (std::size_t i = 0; i < scan_.beam_count; ++i) {
    out.ranges[i] = scan_.ranges[i];
    out.valid[i] = scan_.valid[i];
  }
  ++counters_.samples;
  return hal::ReadStatus::kOk;
}

}  // namespace sim
