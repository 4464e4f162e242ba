#pragma once
// A particle's map for grid SLAM: the reflection (counting) model of thesis 2.4 with the mean
// position of the endpoints in each cell, as GMapping keeps it. The scan matcher compares beam
// endpoints with those means, which gives sub-cell accuracy at 5 cm cells.
//
// A cell is 4 bytes: hits and visits saturate by halving both (keeping the ratio); the mean
// endpoint is kept relative to the cell centre in 1/256 of a cell.
//
// Each patch also carries one bit per cell: whether the cell is full, i.e. can match a beam
// endpoint. The matcher tests fullness for every cell of every beam's window at every pose it
// tries, and reading 4-byte cells scattered over the map missed the cache (the loads of the
// visit counts were the hottest instructions of the whole replay). The bits of a 3 x 3 window
// are three words of a 128-byte table per patch. integrate() keeps them in step with the cells.
#include <array>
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

// Whether a cell can match a beam endpoint: GMapping's occupancy > fullness test in float,
// hits > fullness * visits, tabulated per visit count (exactly that comparison, without
// converting per cell). A never-visited cell is never full.
class FullCellRule {
 public:
  constexpr explicit FullCellRule(double fullness) {
    const float f = static_cast<float>(fullness);
    min_hits_[0] = 256;
    for (int v = 1; v < 256; ++v) {
      int h = 0;
      while (h < 256 && !(static_cast<float>(h) > f * static_cast<float>(v))) ++h;
      min_hits_[static_cast<std::size_t>(v)] = static_cast<std::uint16_t>(h);
    }
    // Checked over every cell state a map can hold (hits <= visits: both grow on a hit, both
    // halve) rather than argued: min_hits_ grows with the visits, and the halving at saturation
    // (255 -> 127 + 1 visits, hits / 2) keeps hits below the threshold for every fullness in
    // [0, 1), but not for a negative one (one visit makes an empty cell full).
    pass_keeps_not_full_ = true;
    for (int v = 0; v < 256; ++v) {
      for (int h = 0; h <= v; ++h) {
        const SlamCell c{static_cast<std::uint8_t>(h), static_cast<std::uint8_t>(v)};
        if (!full(c) && full(passed(c))) pass_keeps_not_full_ = false;
      }
    }
  }
  constexpr bool full(SlamCell c) const { return c.hits >= min_hits_[c.visits]; }
  // Whether a beam passing through a cell that is not full always leaves it not full. Then
  // SlamMap::integrate skips the test for those cells (most of every beam).
  constexpr bool pass_keeps_not_full() const { return pass_keeps_not_full_; }

  // A cell after one more beam passed through it: at saturation both counts are halved first
  // (keeping the ratio). The one definition integrate() and the check above share.
  static constexpr SlamCell passed(SlamCell c) {
    if (c.visits == UINT8_MAX) {
      c.visits = static_cast<std::uint8_t>(c.visits / 2);
      c.hits = static_cast<std::uint8_t>(c.hits / 2);
    }
    ++c.visits;
    return c;
  }

 private:
  std::array<std::uint16_t, 256> min_hits_{};
  bool pass_keeps_not_full_ = false;
};

// GMapping's fullnessThreshold.
inline constexpr double kDefaultFullness = 0.1;
inline constexpr FullCellRule kDefaultFullCellRule{kDefaultFullness};

// Bit x of rows[y]: cell (x, y) of the patch is full.
struct SlamPatchBits {
  static_assert(config::kPatchSide == 32, "one 32-bit word per patch row");
  std::array<std::uint32_t, config::kPatchSide> rows{};
};

using SlamPatchPool = PatchPool<SlamCell, SlamPatchBits>;
using SlamPatchMap = PatchMap<SlamCell, SlamPatchBits>;

class SlamMap {
 public:
  // `rule` must outlive the map (Rbpf owns one for all its maps).
  Status init(Arena& arena, SlamPatchPool& pool, const GridGeometry& g, const FullCellRule& rule = kDefaultFullCellRule) {
    rule_ = &rule;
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
  // Read-only: every write goes through integrate(), which keeps the full-cell bits.
  const SlamPatchMap& patches() const { return map_; }
  void share_from(const SlamMap& other) { map_.share_from(other.map_); }
  void clear() { map_.clear(); }

 private:
  void record_hit(SlamCell& s, CellIndex c, double x, double y) const;

  SlamPatchMap map_;
  const FullCellRule* rule_ = &kDefaultFullCellRule;
};

}  // namespace core
