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
  // Every particle's per-update cost: about 15000 cells. The cells are those for_each_beam_cell()
  // visits (trace_ray's traversal, same arithmetic, tested), walked inside one patch by local
  // coordinates: the patch is resolved (the table and the copy-on-write check) and the map's
  // bounds tested only when the walk leaves it; the generic traversal keeps its state on the
  // stack and tests the bounds and the patch at every cell. A writable patch stays this map's
  // for the rest of the scan (nothing else writes it); a refused one is asked again at the next
  // cell, and each refusal is counted.
  constexpr int kMask = config::kPatchSide - 1;
  const GridGeometry& g = map_.geometry();
  const FullCellRule& rule = *rule_;
  std::size_t refused = 0;
  const Pose2 sensor = compose(robot_pose, beams.laser_mount);
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    double ex = 0.0, ey = 0.0;
    bool hit = false;
    if (!beam_segment(scan, i, sensor, beams, ex, ey, hit)) continue;
    // trace_ray() from the sensor to (ex, ey): the same walk (start_ray, step_ray), with the patch
    // resolved only where the walk leaves it.
    RayWalk w;
    if (!start_ray(g, sensor.x, sensor.y, ex, ey, w)) continue;
    CellIndex& c = w.cell;
    const CellIndex end = w.end;

    SlamCell* cells = nullptr;     // the writable patch holding c, or nullptr (refused or not asked)
    std::uint32_t* rows = nullptr;  // its full-cell bits
    int lx = c.x & kMask, ly = c.y & kMask;
    for (long k = 0; k <= w.steps; ++k) {
      if (cells == nullptr) {
        const SlamPatchMap::WritablePatch patch = map_.mutable_patch(c);
        cells = patch.cells;
        rows = patch.cells != nullptr ? patch.summary->rows.data() : nullptr;
        refused += patch.cells == nullptr ? 1 : 0;
      }
      const bool at_end = c == end;
      if (cells != nullptr) {
        SlamCell& s = cells[ly * config::kPatchSide + lx];
        if (at_end && hit) {
          record_hit(s, c, ex, ey);
        } else {
          halve_if_full(s);
          ++s.visits;
        }
        std::uint32_t& row = rows[ly];
        row = (row & ~(std::uint32_t{1} << lx)) | (static_cast<std::uint32_t>(rule.full(s)) << lx);
      }
      if (at_end) break;
      bool along_x = false;
      (void)step_ray(w, along_x);
      if (along_x) {
        lx += w.step_x;
      } else {
        ly += w.step_y;
      }
      if (((lx | ly) & ~kMask) != 0) {  // left the patch
        if (!g.contains(c)) break;
        lx &= kMask;
        ly &= kMask;
        cells = nullptr;
      }
    }
  }
  return refused;
}

}  // namespace core
