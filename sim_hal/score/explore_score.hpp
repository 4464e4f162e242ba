#pragma once
// How completely a run explored its world, from the simulator's truth.
//
// Reachable free space: the cells the robot's centre can reach (clearance from every wall at
// least the robot's radius, connected to the start), plus the free cells next to them that the
// robot's sensor covers on the way: from a reachable cell, free space extends to every cell whose
// clearance is no larger, so corners and the space along walls count, while a slit narrower than
// the robot does not lead into the room behind it (its clearance rises again beyond the slit).
// Of those cells: how many the map under test calls free, and how many are still at or above the
// entropy threshold of the exploration's coverage map.
#include <cstddef>
#include <functional>

#include "core/map/occupancy_grid.hpp"
#include "core/math/pose2.hpp"
#include "sim_hal/robot/world_view.hpp"

namespace sim {

struct ExploreScore {
  std::size_t reachable_free_cells = 0;
  std::size_t mapped_free_cells = 0;   // reachable and classified free by the map
  std::size_t high_entropy_cells = 0;  // reachable and at or above the entropy threshold
  double mapped_fraction() const {
    return reachable_free_cells ? double(mapped_free_cells) / double(reachable_free_cells) : 0.0;
  }
};

// Runs after the loop (allocates its flood-fill storage).
ExploreScore score_exploration(const WorldView& world, const core::Pose2& start, double robot_radius,
                               const std::function<core::CellClass(core::CellIndex)>& classify,
                               const std::function<bool(core::CellIndex)>& high_entropy);

}  // namespace sim
