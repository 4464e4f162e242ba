#include "core/plan/path_simplify.hpp"

#include <cstdlib>

namespace core {

bool line_of_sight(const CostMap& map, int a, int b) {
  const int w = map.width();
  if (w <= 0 || !map.passable(a) || !map.passable(b)) return false;
  int x = a % w;
  int y = a / w;
  const int nx = std::abs(b % w - x);
  const int ny = std::abs(b / w - y);
  const int sx = b % w > x ? 1 : -1;
  const int sy = b / w > y ? 1 : -1;
  // Walk cell to cell; the sign of `decision` tells whether the segment leaves the current cell
  // through a vertical side (< 0), a horizontal side (> 0) or exactly through the corner (== 0).
  for (int ix = 0, iy = 0; ix < nx || iy < ny;) {
    const long long decision = static_cast<long long>(1 + 2 * ix) * ny - static_cast<long long>(1 + 2 * iy) * nx;
    if (decision == 0) {
      if (!map.passable(y * w + x + sx) || !map.passable((y + sy) * w + x)) return false;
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
    if (!map.passable(y * w + x)) return false;
  }
  return true;
}

std::size_t simplify_path(std::span<const int> path, const CostMap& map, std::span<int> out) {
  std::size_t kept = 0;
  auto keep = [&](int cell) {
    if (kept < out.size()) out[kept] = cell;
    ++kept;
  };
  if (path.empty()) return 0;
  keep(path[0]);
  std::size_t anchor = 0;
  for (std::size_t j = 1; j < path.size(); ++j) {
    if (line_of_sight(map, path[anchor], path[j])) continue;
    if (j - 1 > anchor) {
      keep(path[j - 1]);
      anchor = j - 1;
      if (line_of_sight(map, path[anchor], path[j])) continue;
    }
    keep(path[j]);  // not even the previous cell sees it: keep both ends of the broken step
    anchor = j;
  }
  if (anchor != path.size() - 1) keep(path.back());
  return kept;
}

}  // namespace core
