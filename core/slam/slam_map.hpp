#pragma once
// A particle's map for grid SLAM: the reflection (counting) model of thesis 2.4 with the mean
// position of the endpoints in each cell, as GMapping keeps it. The scan matcher compares beam
// endpoints with those means, which gives sub-cell accuracy at 5 cm cells.
//
// A cell is 4 bytes: hits and visits saturate by halving both (keeping the ratio); the mean
// endpoint is kept relative to the cell centre in 1/256 of a cell.
#include <cmath>
#include <cstdint>

#include "core/map/beam_model.hpp"
#include "core/map/occupancy_grid.hpp"
#include "core/map/patch_map.hpp"

namespace core {

struct SlamCell {
  std::uint8_t hits = 0;
  std::uint8_t visits = 0;  // beams that ended in or passed through the cell
  std::int8_t mean_x = 0;   // mean endpoint offset from the cell centre, 1/256 cell
  std::int8_t mean_y = 0;

  // Reflection probability, or -1 for a cell never visited (GMapping's convention: unknown
  // counts as "not full" in the matcher's free-space test).
  double occupancy() const { return visits == 0 ? -1.0 : static_cast<double>(hits) / visits; }
};

class SlamMap {
 public:
  Status init(Arena& arena, PatchPool<SlamCell>& pool, const GridGeometry& g) {
    return map_.init(arena, pool, g, "slam_patch_tables");
  }

  // Integrates one scan at `pose`; returns the number of cell writes refused (pool exhausted).
  std::size_t integrate(const hal::LaserScan& scan, const Pose2& robot_pose, const BeamModelParams& beams);

  SlamCell cell(CellIndex c) const { return map_.get(c); }
  // The mean endpoint of a cell in world coordinates.
  void cell_mean(CellIndex c, const SlamCell& s, double& x, double& y) const {
    const GridGeometry& g = map_.geometry();
    x = g.cell_center_x(c.x) + s.mean_x * (g.resolution / 256.0);
    y = g.cell_center_y(c.y) + s.mean_y * (g.resolution / 256.0);
  }
  // Classification for the output image: occupied above `occupied`, free below it, unknown if
  // no beam ever reached the cell.
  CellClass classify(CellIndex c, double occupied = 0.25) const {
    const SlamCell s = map_.get(c);
    if (s.visits == 0) return CellClass::kUnknown;
    return s.occupancy() > occupied ? CellClass::kOccupied : CellClass::kFree;
  }

  const GridGeometry& geometry() const { return map_.geometry(); }
  PatchMap<SlamCell>& patches() { return map_; }
  const PatchMap<SlamCell>& patches() const { return map_; }
  void share_from(const SlamMap& other) { map_.share_from(other.map_); }

 private:
  void record_hit(SlamCell& s, CellIndex c, double x, double y) const;

  PatchMap<SlamCell> map_;
};

}  // namespace core
