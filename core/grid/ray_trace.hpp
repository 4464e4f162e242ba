#pragma once
// Exact cell traversal of a segment through a grid (Amanatides & Woo 1987). Shared by the laser
// inverse model (which cells a beam crossed) and the simulated laser (where a beam hits a wall),
// so map and simulator agree on which cells a ray touches.
#include <cmath>
#include <cstdlib>

#include "core/grid/grid_geometry.hpp"

namespace core {

// The state of a traversal in grid units: the current cell, the last one, the step per axis
// and, per axis, the t of the next cell boundary and the t per cell.
struct RayWalk {
  CellIndex cell, end;
  int step_x = 1, step_y = 1;
  double t_max_x = 0.0, t_max_y = 0.0, t_delta_x = 0.0, t_delta_y = 0.0;
  long steps = 0;  // cell boundaries between cell and end
};

// The walk of the segment (x0,y0)-(x1,y1) from its first cell; false when an end is not finite
// or the first cell lies outside the grid (then nothing is visited). Forced inline: as a call,
// its walk lived in memory and the callers' loops read it from there.
__attribute__((always_inline)) inline bool start_ray(const GridGeometry& g, double x0, double y0, double x1, double y1, RayWalk& w) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return false;
  const double gx0 = (x0 - g.origin_x) / g.resolution;
  const double gy0 = (y0 - g.origin_y) / g.resolution;
  const double gx1 = (x1 - g.origin_x) / g.resolution;
  const double gy1 = (y1 - g.origin_y) / g.resolution;
  const CellIndex c{GridGeometry::to_index(gx0), GridGeometry::to_index(gy0)};
  w.cell = c;
  w.end = {GridGeometry::to_index(gx1), GridGeometry::to_index(gy1)};
  if (!g.contains(c)) return false;

  const double dx = gx1 - gx0;
  const double dy = gy1 - gy0;
  w.step_x = dx > 0 ? 1 : -1;
  w.step_y = dy > 0 ? 1 : -1;
  constexpr double kInf = 1e300;
  // t at which the ray crosses the next vertical / horizontal cell boundary, and the t per cell.
  w.t_delta_x = dx != 0 ? std::abs(1.0 / dx) : kInf;
  w.t_delta_y = dy != 0 ? std::abs(1.0 / dy) : kInf;
  w.t_max_x = dx != 0 ? ((dx > 0 ? (c.x + 1 - gx0) : (gx0 - c.x)) * w.t_delta_x) : kInf;
  w.t_max_y = dy != 0 ? ((dy > 0 ? (c.y + 1 - gy0) : (gy0 - c.y)) * w.t_delta_y) : kInf;
  // Bounded: one step per boundary crossed, plus the start cell.
  w.steps = std::labs(static_cast<long>(w.end.x) - c.x) + std::labs(static_cast<long>(w.end.y) - c.y);
  return true;
}

// Moves the walk into the next cell, across the nearer cell boundary, and returns the t at which
// the ray enters it; `along_x` tells whether x changed (else y did). Forced inline like start_ray.
__attribute__((always_inline)) inline double step_ray(RayWalk& w, bool& along_x) {
  along_x = w.t_max_x < w.t_max_y;
  if (along_x) {
    w.cell.x += w.step_x;
    const double t = w.t_max_x;
    w.t_max_x += w.t_delta_x;
    return t;
  }
  w.cell.y += w.step_y;
  const double t = w.t_max_y;
  w.t_max_y += w.t_delta_y;
  return t;
}

// Calls visit(CellIndex cell, double t_enter) for each cell the segment (x0,y0)-(x1,y1) passes
// through, in order, starting with the cell of (x0,y0) and ending with the cell of (x1,y1).
// t_enter in [0,1] is the fraction of the segment at which the ray enters the cell (0 for the
// first). The traversal stops when `visit` returns false or when the ray leaves the grid (cells
// outside the grid are not visited). Returns false if it stopped early for either reason.
template <typename Visit>
bool trace_ray(const GridGeometry& g, double x0, double y0, double x1, double y1, Visit&& visit) {
  RayWalk w;
  if (!start_ray(g, x0, y0, x1, y1, w)) return false;
  CellIndex& c = w.cell;
  double t_enter = 0.0;
  for (long i = 0; i <= w.steps; ++i) {
    if (!visit(c, t_enter)) return false;
    if (c == w.end) return true;
    bool along_x = false;
    t_enter = step_ray(w, along_x);
    if (t_enter > 1.0) t_enter = 1.0;
    if (!g.contains(c)) return false;
  }
  return true;
}

}  // namespace core
