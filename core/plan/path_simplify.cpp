#include "core/plan/path_simplify.hpp"

#include "core/plan/supercover.hpp"

namespace core {

bool line_of_sight(const CostMap& map, int a, int b) {
  const int w = map.width();
  if (w <= 0 || !map.passable(a) || !map.passable(b)) return false;
  return supercover_walk(w, a, b, [&](int i) { return map.passable(i); });
}

bool clear_view(const CostMap& map, int a, int b) {
  const int w = map.width();
  const auto no_obstacle = [&](int i) { return map.obstacle_distance(i) > 0.0f; };
  if (w <= 0 || !no_obstacle(a)) return false;
  return supercover_walk(w, a, b, no_obstacle);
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
