#pragma once
// The cells a straight segment between two cell centres touches, in order from a to b: a
// supercover walk (integer, exact) that also takes both side cells where the segment passes
// exactly through a corner, so a diagonal never slips between two cells. Shared by the robot's
// line of sight (path simplification) and the sensor's (viewpoints of unreachable frontiers).
#include <cstdlib>

namespace core {

// Calls ok(index) for every touched cell after `a`, b included, until one answers false.
// Returns true if all answered true. `a` itself is not visited; `width` > 0.
template <typename CellOk>
bool supercover_walk(int width, int a, int b, CellOk&& ok) {
  int x = a % width;
  int y = a / width;
  const int nx = std::abs(b % width - x);
  const int ny = std::abs(b / width - y);
  const int sx = b % width > x ? 1 : -1;
  const int sy = b / width > y ? 1 : -1;
  // Walk cell to cell; the sign of `decision` tells whether the segment leaves the current cell
  // through a vertical side (< 0), a horizontal side (> 0) or exactly through the corner (== 0).
  for (int ix = 0, iy = 0; ix < nx || iy < ny;) {
    const long long decision = static_cast<long long>(1 + 2 * ix) * ny - static_cast<long long>(1 + 2 * iy) * nx;
    if (decision == 0) {
      if (!ok(y * width + x + sx) || !ok((y + sy) * width + x)) return false;
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    } else if (decision < 0) {
      x += sx;
      ++ix;
    } else {
      y += sy;
      ++iy;
    }
    if (!ok(y * width + x)) return false;
  }
  return true;
}

}  // namespace core
