#include "core/slam/slam_map.hpp"

#include <algorithm>
#include <cmath>

namespace core {
namespace {
void halve_if_full(SlamCell& s) {
  if (s.visits == UINT8_MAX) {
    s.visits = static_cast<std::uint8_t>(s.visits / 2);
    s.hits = static_cast<std::uint8_t>(s.hits / 2);
  }
}
}  // namespace

void SlamMap::record_hit(SlamCell& cell, CellIndex c, double x, double y) const {
  SlamCell* s = &cell;
  halve_if_full(*s);
  ++s->visits;
  ++s->hits;
  // Running mean of the endpoints, relative to the cell centre (clamped to the cell).
  const GridGeometry& g = map_.geometry();
  const double scale = 256.0 / g.resolution;
  const double ox = std::clamp((x - g.cell_center_x(c.x)) * scale, -127.0, 127.0);
  const double oy = std::clamp((y - g.cell_center_y(c.y)) * scale, -127.0, 127.0);
  const double n = s->hits;
  s->mean_x = static_cast<std::int8_t>(std::lround(s->mean_x + (ox - s->mean_x) / n));
  s->mean_y = static_cast<std::int8_t>(std::lround(s->mean_y + (oy - s->mean_y) / n));
}

std::size_t SlamMap::integrate(const hal::LaserScan& scan, const Pose2& robot_pose, const BeamModelParams& beams) {
  // The cells of for_each_beam_cell() (the same beam segments, the same Amanatides & Woo
  // traversal as trace_ray(), step for step), but writing through one patch pointer while the ray
  // stays in a patch instead of resolving every cell through the table and the copy-on-write
  // check: this is every particle's per-update cost, about 15000 cells.
  std::size_t refused = 0;
  const GridGeometry& g = map_.geometry();
  const Pose2 sensor = compose(robot_pose, beams.laser_mount);
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  constexpr int kMask = config::kPatchSide - 1;
  for (std::size_t i = 0; i < n; ++i) {
    double ex = 0.0, ey = 0.0;
    bool is_hit = false;
    if (!beam_segment(scan, i, sensor, beams, ex, ey, is_hit)) continue;
    const CellIndex end = g.cell_of(ex, ey);
    const double x0 = sensor.x, y0 = sensor.y;
    if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(ex) || !std::isfinite(ey)) continue;
    const double gx0 = (x0 - g.origin_x) / g.resolution;
    const double gy0 = (y0 - g.origin_y) / g.resolution;
    const double gx1 = (ex - g.origin_x) / g.resolution;
    const double gy1 = (ey - g.origin_y) / g.resolution;
    CellIndex c{GridGeometry::to_index(gx0), GridGeometry::to_index(gy0)};
    if (!g.contains(c)) continue;
    const double dx = gx1 - gx0;
    const double dy = gy1 - gy0;
    const int step_x = dx > 0 ? 1 : -1;
    const int step_y = dy > 0 ? 1 : -1;
    constexpr double kInf = 1e300;
    const double t_delta_x = dx != 0 ? std::abs(1.0 / dx) : kInf;
    const double t_delta_y = dy != 0 ? std::abs(1.0 / dy) : kInf;
    double t_max_x = dx != 0 ? ((dx > 0 ? (c.x + 1 - gx0) : (gx0 - c.x)) * t_delta_x) : kInf;
    double t_max_y = dy != 0 ? ((dy > 0 ? (c.y + 1 - gy0) : (gy0 - c.y)) * t_delta_y) : kInf;
    const long steps = std::labs(static_cast<long>(end.x) - c.x) + std::labs(static_cast<long>(end.y) - c.y);
    int patch_x = -1, patch_y = -1;
    SlamCell* cells = nullptr;  // the writable patch of (patch_x, patch_y), or nullptr if refused
    for (long k = 0; k <= steps; ++k) {
      if ((c.x >> config::kPatchSideLog2) != patch_x || (c.y >> config::kPatchSideLog2) != patch_y) {
        patch_x = c.x >> config::kPatchSideLog2;
        patch_y = c.y >> config::kPatchSideLog2;
        SlamCell* first = map_.mutable_cell(c);
        cells = first == nullptr ? nullptr : first - ((c.y & kMask) * config::kPatchSide + (c.x & kMask));
      }
      if (cells == nullptr) {
        ++refused;
      } else {
        SlamCell& s = cells[(c.y & kMask) * config::kPatchSide + (c.x & kMask)];
        if (c == end && is_hit) {
          record_hit(s, c, ex, ey);
        } else {
          halve_if_full(s);
          ++s.visits;
        }
      }
      if (c == end) break;
      if (t_max_x < t_max_y) {
        c.x += step_x;
        t_max_x += t_delta_x;
      } else {
        c.y += step_y;
        t_max_y += t_delta_y;
      }
      if (!g.contains(c)) break;
    }
  }
  return refused;
}

}  // namespace core
