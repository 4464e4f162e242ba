#pragma once
// Frontier extraction (Yamauchi 1997; thesis ch. 3, the candidate targets of exploration): a
// frontier cell is a known free cell with at least one unknown 4-neighbour; frontier cells that
// touch (8-connectivity) form a region. Cells outside the grid are not unknown: the snapshot's
// extent is the map's, and nothing beyond it can be explored.
//
// Bounded: at most min(kMaxFrontierCells, max_cells) cells and kMaxFrontierRegions regions.
// Overflow policy (counted, never undefined):
//  - the first frontier cells in index order up to the cell capacity are kept; the rest are
//    dropped_cells() and take no part in regions (so no region can outgrow the list);
//  - regions beyond the region capacity, in order of their lowest cell index, are
//    dropped_regions() and their cells are added to dropped_cells();
//  - regions with fewer than min_region_cells cells are small_regions() (noise, not a failure).
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/memory/arena.hpp"
#include "core/plan/plan_grid.hpp"
#include "core/status.hpp"

namespace core {

struct FrontierParams {
  double free_probability = 0.25;  // known cells below this probability are free
  int min_region_cells = 3;
};

struct FrontierRegion {
  int size = 0;               // cells in the region (== count: regions are never split)
  double centroid_x = 0.0;    // mean cell coordinates (cells, not metres)
  double centroid_y = 0.0;
  int representative = -1;    // the region's cell nearest to the centroid (ties: lower index)
  int first = 0;              // the region's cells are cells()[first, first + count)
  int count = 0;
};

class FrontierFinder {
 public:
  // Carves one byte per cell (a mark per cell) plus the cell and region lists.
  Status init(Arena& arena, std::size_t max_cells);
  // Replaces the previous result. kNotInitialized before init, kInvalidArgument for a malformed
  // grid or parameters, kCapacityExceeded for a grid larger than init's max_cells; on error the
  // result is empty. Overflow of the lists is not an error: it is counted.
  Status find(const PlanGrid& grid, const FrontierParams& params);

  // Kept cells region by region (breadth-first order inside a region), as grid indices.
  std::span<const int> cells() const { return cells_.first(cell_count_); }
  // Regions in order of their lowest cell index.
  std::span<const FrontierRegion> regions() const { return regions_.first(region_count_); }
  std::size_t frontier_cells() const { return frontier_cells_; }  // all found, kept or not
  std::size_t dropped_cells() const { return dropped_cells_; }
  std::size_t dropped_regions() const { return dropped_regions_; }
  std::size_t small_regions() const { return small_regions_; }

 private:
  void reset();
  void grow_region(const PlanGrid& grid, int seed, const FrontierParams& params);

  std::span<std::uint8_t> mark_;  // per cell: 0 not a (kept) frontier, 1 frontier, 2 visited
  std::span<int> cells_;
  std::span<FrontierRegion> regions_;
  std::size_t max_cells_ = 0;
  std::size_t cell_count_ = 0;
  std::size_t region_count_ = 0;
  std::size_t frontier_cells_ = 0;
  std::size_t dropped_cells_ = 0;
  std::size_t dropped_regions_ = 0;
  std::size_t small_regions_ = 0;
};

}  // namespace core
