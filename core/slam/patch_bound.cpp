#include "core/slam/patch_bound.hpp"

#include <algorithm>
#include <cmath>

namespace core {

std::size_t touched_patches_bound(const hal::LaserScan& scan, std::span<const Pose2> poses, const BeamModelParams& beams,
                                  const GridGeometry& patch_grid) {
  // Every beam's segment lies in the box around the sensor and the segments' ends in the sensor
  // frame; at a pose, in that box turned to the sensor's heading, and so in the patches under
  // the turned box's bounding box. The margin covers the rounding between turning the box and
  // beam_segment()'s own sine and cosine of the summed angle.
  constexpr double kMargin = 1e-3;  // m
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  const std::size_t n = std::min<std::size_t>(scan.beam_count, scan.ranges.size());
  for (std::size_t b = 0; b < n; ++b) {
    double ex = 0.0, ey = 0.0;
    bool hit = false;
    if (!beam_segment(scan, b, Pose2{}, beams, ex, ey, hit)) continue;
    x0 = std::fmin(x0, ex);
    x1 = std::fmax(x1, ex);
    y0 = std::fmin(y0, ey);
    y1 = std::fmax(y1, ey);
  }
  x0 -= kMargin;
  y0 -= kMargin;
  x1 += kMargin;
  y1 += kMargin;
  const GridGeometry& g = patch_grid;
  // The patch index of v, limited to [-1, cells] before the cast: a coordinate far off the grid
  // must not overflow long.
  const auto index = [](double v, double origin, double size, int cells) {
    return static_cast<long>(std::fmax(-1.0, std::fmin(std::floor((v - origin) / size), static_cast<double>(cells))));
  };
  std::size_t bound = 0;
  for (const Pose2& pose : poses) {
    const Pose2 sensor = compose(pose, beams.laser_mount);
    const double c = std::cos(sensor.theta), s = std::sin(sensor.theta);
    double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
    for (const double cx : {x0, x1}) {
      for (const double cy : {y0, y1}) {
        const double wx = sensor.x + c * cx - s * cy, wy = sensor.y + s * cx + c * cy;
        lo_x = std::fmin(lo_x, wx);
        hi_x = std::fmax(hi_x, wx);
        lo_y = std::fmin(lo_y, wy);
        hi_y = std::fmax(hi_y, wy);
      }
    }
    // Patches outside the grid are never touched: clamp to it (an empty range counts nothing).
    const long ix0 = std::max(0L, index(lo_x, g.origin_x, g.resolution, g.width));
    const long ix1 = std::min(static_cast<long>(g.width) - 1, index(hi_x, g.origin_x, g.resolution, g.width));
    const long iy0 = std::max(0L, index(lo_y, g.origin_y, g.resolution, g.height));
    const long iy1 = std::min(static_cast<long>(g.height) - 1, index(hi_y, g.origin_y, g.resolution, g.height));
    if (ix1 >= ix0 && iy1 >= iy0) bound += static_cast<std::size_t>((ix1 - ix0 + 1) * (iy1 - iy0 + 1));
  }
  return bound;
}

}  // namespace core
