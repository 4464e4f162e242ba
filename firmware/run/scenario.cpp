#include "firmware/run/scenario.hpp"

#include "core/config.hpp"
#include "sim_hal/world/world_loader.hpp"

namespace firmware {

std::string load_scenario(const Options& o, Scenario& out) {
  sim::World world;
  std::string error;
  if (!sim::load_world(o.world, world, error)) return error;
  out.name = world.source();
  out.geometry = world.geometry();
  const sim::WorldView view = world.view();
  out.walls.assign(view.occupied.begin(), view.occupied.end());
  out.start = o.start ? *o.start : world.start();
  out.tour.clear();
  for (const sim::Waypoint& w : world.tour()) out.tour.push_back({w.x, w.y});
  if (!world.is_free_at(out.start.x, out.start.y)) {
    return "start pose (" + std::to_string(out.start.x) + ", " + std::to_string(out.start.y) +
           ") is not in the free space of world '" + out.name + "'";
  }
  return "";
}

std::string map_geometry_for(const core::GridGeometry& world, core::GridGeometry& map) {
  const auto round_up = [](int cells) {
    return (cells + core::config::kPatchSide - 1) / core::config::kPatchSide * core::config::kPatchSide;
  };
  map = world;
  map.width = round_up(world.width);
  map.height = round_up(world.height);
  if (map.width > core::config::kMaxMapCellsPerAxis || map.height > core::config::kMaxMapCellsPerAxis) {
    return "world of " + std::to_string(world.width) + " x " + std::to_string(world.height) +
           " cells exceeds the compile-time map extent of " + std::to_string(core::config::kMaxMapCellsPerAxis) +
           " cells per axis (core/config.hpp kMaxMapPatchesPerAxis)";
  }
  // Known-pose pools hold every patch of the world's map (firmware/run/sim_session.cpp).
  const std::size_t patches = static_cast<std::size_t>(map.width / core::config::kPatchSide) *
                              static_cast<std::size_t>(map.height / core::config::kPatchSide);
  if (patches > core::config::kMaxPatches) {
    return "world of " + std::to_string(world.width) + " x " + std::to_string(world.height) + " cells needs " +
           std::to_string(patches) + " map patches, more than the compile-time pool of " +
           std::to_string(core::config::kMaxPatches) + " (core/config.hpp kMaxPatches)";
  }
  return "";
}

}  // namespace firmware
