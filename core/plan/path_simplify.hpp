#pragma once
// Thinning a planned cell path into waypoints: drive straight between kept cells. A straight
// segment is allowed when every cell it touches is passable in the cost map (which already
// inflates obstacles by the robot's radius, so the cells stand for the robot's centre).
#include <cstddef>
#include <span>

#include "core/plan/cost_map.hpp"
#include "core/plan/travel_cost.hpp"

namespace core {

// True if every cell the segment between the centres of cells a and b touches is passable: a
// supercover walk (integer, exact), which also takes both cells at a corner the segment passes
// exactly through, so a diagonal never slips between two blocked cells.
bool line_of_sight(const CostMap& map, int a, int b);

// True if no cell the same segment touches (a and b included) is an obstacle of the cost map:
// a laser at a's centre could see b's. Unknown and inflated cells do not block the view.
bool clear_view(const CostMap& map, int a, int b);

// Greedy simplification: keeps path[0], then repeatedly the farthest following cell that the last
// kept cell still sees (line_of_sight), and always the last cell, so consecutive kept cells see
// each other (or are consecutive path cells: two path cells without line of sight are both kept).
// Writes the kept cell indices, in path order, into `out` and returns how many cells are kept.
// Like snprintf, a return value > out.size() means the result was truncated to the first
// out.size() cells. Cost: O(path length * longest kept segment) cell checks.
std::size_t simplify_path(std::span<const int> path, const CostMap& map, std::span<int> out);
inline std::size_t simplify_path(const PlanPath& path, const CostMap& map, std::span<int> out) {
  return simplify_path(path.span(), map, out);
}

}  // namespace core
