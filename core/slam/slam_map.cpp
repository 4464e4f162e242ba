#include "core/slam/slam_map.hpp"

#include <algorithm>
#include <cmath>

namespace core {
static_assert(kDefaultFullCellRule.pass_keeps_not_full());

void SlamMap::record_hit(SlamCell& cell, CellIndex c, double x, double y) const {
  SlamCell* s = &cell;
  *s = FullCellRule::passed(*s);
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
  // visits (trace_ray's traversal: start_ray, then step_ray's arithmetic, tested), walked inside
  // one patch by local coordinates: the patch is resolved (the table and the copy-on-write check)
  // and the map's bounds tested only when the walk leaves it. A writable patch stays this map's
  // for the rest of the scan (nothing else writes it); a refused one is asked again at the next
  // cell, and each refusal is counted.
  //
  // Only the last cell of a walk can be its end cell: x and y each move one way only, and the end
  // is reached after exactly |dx| + |dy| steps or never. So every cell before the last is a pass.
  // A pass cannot make a cell full (FullCellRule::pass_keeps_not_full), so a passed cell whose
  // full bit is clear keeps it; only the few passed full cells are tested again.
  constexpr int kSide = config::kPatchSide;
  constexpr int kMask = kSide - 1;
  const GridGeometry& g = map_.geometry();
  const FullCellRule& rule = *rule_;
  // Bits of a row whose cells are tested after a pass: the set ones, or all for a rule where a
  // pass could make a cell full.
  const std::uint32_t test_all = rule.pass_keeps_not_full() ? 0u : ~0u;
  std::size_t refused = 0;
  const Pose2 sensor = compose(robot_pose, beams.laser_mount);
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  for (std::size_t i = 0; i < n; ++i) {
    double ex = 0.0, ey = 0.0;
    bool hit = false;
    if (!beam_segment(scan, i, sensor, beams, ex, ey, hit)) continue;
    RayWalk w;
    if (!start_ray(g, sensor.x, sensor.y, ex, ey, w)) continue;
    const int sx = w.step_x, sy = w.step_y;
    const double dtx = w.t_delta_x, dty = w.t_delta_y;
    double tx = w.t_max_x, ty = w.t_max_y;
    long left = w.steps;  // cells after the current one
    CellIndex c = w.cell;  // the current cell, inside the map
    for (;;) {
      const SlamPatchMap::WritablePatch patch = map_.mutable_patch(c);
      if (patch.cells == nullptr) {
        ++refused;
        if (left == 0) break;
        --left;
        if (tx < ty) {
          c.x += sx;
          tx += dtx;
        } else {
          c.y += sy;
          ty += dty;
        }
        if (!g.contains(c)) break;
        continue;
      }
      SlamCell* const cells = patch.cells;
      std::uint32_t* const rows = patch.summary->rows.data();
      const int base_x = c.x & ~kMask, base_y = c.y & ~kMask;
      // Unsigned: a step out of the patch wraps below 0 or reaches kSide, both above kMask.
      unsigned lx = static_cast<unsigned>(c.x & kMask), ly = static_cast<unsigned>(c.y & kMask);
      const unsigned ux = static_cast<unsigned>(sx), uy = static_cast<unsigned>(sy);
      bool left_patch = false;
      while (left > 0) {
        SlamCell& s = cells[ly * kSide + lx];
        if (s.visits != UINT8_MAX) {
          ++s.visits;
        } else {
          s = FullCellRule::passed(s);
        }
        std::uint32_t& row = rows[ly];
        const std::uint32_t bit = std::uint32_t{1} << lx;
        if (((row | test_all) & bit) != 0) row = rule.full(s) ? row | bit : row & ~bit;
        --left;
        if (tx < ty) {  // step_ray()
          lx += ux;
          tx += dtx;
        } else {
          ly += uy;
          ty += dty;
        }
        if ((lx | ly) > static_cast<unsigned>(kMask)) {
          left_patch = true;
          break;
        }
      }
      c = {base_x + static_cast<int>(lx), base_y + static_cast<int>(ly)};
      if (left_patch) {
        if (!g.contains(c)) break;
        continue;
      }
      // The last cell: the endpoint of a hit, else one more pass.
      SlamCell& s = cells[ly * kSide + lx];
      if (hit && c == w.end) {
        record_hit(s, c, ex, ey);
      } else {
        s = FullCellRule::passed(s);
      }
      std::uint32_t& row = rows[ly];
      row = (row & ~(std::uint32_t{1} << lx)) | (static_cast<std::uint32_t>(rule.full(s)) << lx);
      break;
    }
  }
  return refused;
}

}  // namespace core
