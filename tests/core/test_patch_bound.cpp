#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>

#include "core/grid/ray_trace.hpp"
#include "core/math/rng.hpp"
#include "core/slam/patch_bound.hpp"
#include "tests/support/laser_scans.hpp"

namespace {
// The patches the scan's segments cross from `pose`, traced beam by beam as the capacity
// check's exact count does.
std::size_t touched_by_tracing(const hal::LaserScan& scan, const core::Pose2& pose, const core::BeamModelParams& beams,
                               const core::GridGeometry& patch_grid) {
  std::set<std::pair<int, int>> touched;
  const core::Pose2 sensor = core::compose(pose, beams.laser_mount);
  for (std::size_t b = 0; b < scan.beam_count; ++b) {
    double ex = 0.0, ey = 0.0;
    bool hit = false;
    if (!core::beam_segment(scan, b, sensor, beams, ex, ey, hit)) continue;
    core::trace_ray(patch_grid, sensor.x, sensor.y, ex, ey, [&](core::CellIndex c, double) {
      touched.insert({c.x, c.y});
      return true;
    });
  }
  return touched.size();
}
}  // namespace

TEST_CASE("patch bound: never below the patches a scan's traced segments cross", "[rbpf]") {
  // 0.4 m patches (fine, so that a box a little too small shows) over 25.6 m x 12.8 m, with
  // poses inside, at the edges and outside the grid, scans with hits, no-return beams, NaN, inf
  // and negative ranges, and a laser mounted off the robot's centre and turned.
  const core::GridGeometry patch_grid{0.0, 0.0, 0.4, 64, 32};
  core::BeamModelParams beams;
  beams.laser_mount = {0.5, -0.3, 0.4};
  core::Rng rng(3);
  std::size_t exact_sum = 0, bound_sum = 0;
  for (int trial = 0; trial < 300; ++trial) {
    hal::LaserScan scan =
        test_support::uniform_scan(static_cast<float>(-M_PI / 2), static_cast<float>(M_PI / 180), 0.1f, 8.0f, 181, 1.0f);
    const double typical = 0.5 + 7.0 * rng.uniform();
    for (std::size_t i = 0; i < scan.beam_count; ++i) {
      const double u = rng.uniform();
      float r = static_cast<float>(typical * (0.5 + rng.uniform()));
      if (u < 0.05) r = std::numeric_limits<float>::quiet_NaN();
      else if (u < 0.08) r = std::numeric_limits<float>::infinity();
      else if (u < 0.10) r = -1.0f;
      else if (u < 0.20) r = scan.range_max;  // no return: clears up to max_clear_range
      scan.ranges[i] = r;
    }
    const core::Pose2 pose{-2.0 + 29.6 * rng.uniform(), -2.0 + 16.8 * rng.uniform(), 2.0 * M_PI * rng.uniform()};
    const std::size_t exact = touched_by_tracing(scan, pose, beams, patch_grid);
    const std::size_t bound = core::touched_patches_bound(scan, {&pose, 1}, beams, patch_grid);
    INFO("trial " << trial << " pose " << pose.x << " " << pose.y << " " << pose.theta);
    REQUIRE(bound >= exact);
    exact_sum += exact;
    bound_sum += bound;
  }
  // A bound worth having: within a few times the exact count, not the whole grid every time.
  INFO("exact " << exact_sum << " bound " << bound_sum);
  CHECK(bound_sum < 4 * exact_sum);
  CHECK(bound_sum < 300 * 64 * 32 / 2);

  // One beam: the box is the segment's own, so a bound from the wrong sensor pose or a box cut
  // short shows as a traced patch outside it.
  for (int trial = 0; trial < 3000; ++trial) {
    const float angle = static_cast<float>(2.0 * M_PI * rng.uniform());
    const hal::LaserScan one =
        test_support::uniform_scan(angle, 0.01f, 0.1f, 8.0f, 1, static_cast<float>(0.2 + 7.5 * rng.uniform()));
    const core::Pose2 pose{25.6 * rng.uniform(), 12.8 * rng.uniform(), 2.0 * M_PI * rng.uniform()};
    INFO("one beam, trial " << trial);
    REQUIRE(core::touched_patches_bound(one, {&pose, 1}, beams, patch_grid) >=
            touched_by_tracing(one, pose, beams, patch_grid));
  }

  // Summed over poses, the bound adds the per-pose bounds.
  hal::LaserScan wall = test_support::uniform_scan(0.0f, 0.01f, 0.1f, 30.0f, 10, 3.0f);
  const core::Pose2 poses[] = {{5.0, 5.0, 0.0}, {12.0, 3.0, 1.0}};
  CHECK(core::touched_patches_bound(wall, poses, beams, patch_grid) ==
        core::touched_patches_bound(wall, {&poses[0], 1}, beams, patch_grid) +
            core::touched_patches_bound(wall, {&poses[1], 1}, beams, patch_grid));
  // Nothing usable in the scan: at most the sensor's own patch.
  for (std::size_t i = 0; i < wall.beam_count; ++i) wall.valid[i] = 0;
  CHECK(core::touched_patches_bound(wall, {&poses[0], 1}, beams, patch_grid) <= 1);
}
