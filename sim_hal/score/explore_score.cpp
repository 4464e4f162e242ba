#include "sim_hal/score/explore_score.hpp"

#include <cmath>
#include <vector>

namespace sim {
namespace {

// Distance from each cell to the nearest wall cell, in cells (two-pass 3-4 chamfer, /3).
std::vector<float> clearance(const WorldView& world) {
  const core::GridGeometry& g = world.geometry;
  const int w = g.width, h = g.height;
  constexpr float kFar = 1e9f;
  std::vector<float> d(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), kFar);
  const auto at = [&](int x, int y) -> float& { return d[static_cast<std::size_t>(y) * w + x]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (world.is_wall({x, y})) at(x, y) = 0.0f;
  const auto relax = [&](int x, int y, int nx, int ny, float step) {
    if (nx < 0 || ny < 0 || nx >= w || ny >= h) {
      at(x, y) = std::fmin(at(x, y), step);  // beyond the edge is wall
      return;
    }
    at(x, y) = std::fmin(at(x, y), at(nx, ny) + step);
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      relax(x, y, x - 1, y, 3.0f);
      relax(x, y, x, y - 1, 3.0f);
      relax(x, y, x - 1, y - 1, 4.0f);
      relax(x, y, x + 1, y - 1, 4.0f);
    }
  for (int y = h - 1; y >= 0; --y)
    for (int x = w - 1; x >= 0; --x) {
      relax(x, y, x + 1, y, 3.0f);
      relax(x, y, x, y + 1, 3.0f);
      relax(x, y, x + 1, y + 1, 4.0f);
      relax(x, y, x - 1, y + 1, 4.0f);
    }
  for (float& v : d) v /= 3.0f;
  return d;
}

}  // namespace

ExploreScore score_exploration(const WorldView& world, const core::Pose2& start, double robot_radius,
                               const std::function<core::CellClass(core::CellIndex)>& classify,
                               const std::function<bool(core::CellIndex)>& high_entropy) {
  ExploreScore s;
  const core::GridGeometry& g = world.geometry;
  const core::CellIndex first = g.cell_of(start.x, start.y);
  if (world.is_wall(first)) return s;
  const std::vector<float> clear = clearance(world);
  const float centre_clearance = static_cast<float>(robot_radius / g.resolution);
  const auto index = [&](core::CellIndex c) { return static_cast<std::size_t>(c.y) * g.width + c.x; };
  std::vector<std::uint8_t> reached(clear.size(), 0);
  std::vector<core::CellIndex> stack{first};
  reached[index(first)] = 1;
  while (!stack.empty()) {
    const core::CellIndex c = stack.back();
    stack.pop_back();
    ++s.reachable_free_cells;
    if (classify(c) == core::CellClass::kFree) ++s.mapped_free_cells;
    if (high_entropy(c)) ++s.high_entropy_cells;
    const float here = clear[index(c)];
    const core::CellIndex next[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
    for (const core::CellIndex& n : next) {
      if (world.is_wall(n)) continue;
      const float there = clear[index(n)];
      // The robot's centre goes where it fits; beyond that, only towards the walls.
      const bool centre_fits = here >= centre_clearance && there >= centre_clearance;
      if (!centre_fits && there > here) continue;
      std::uint8_t& r = reached[index(n)];
      if (r != 0) continue;
      r = 1;
      stack.push_back(n);
    }
  }
  return s;
}

}  // namespace sim
