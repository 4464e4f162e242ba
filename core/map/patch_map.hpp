#pragma once
// A grid map stored as a table of patch handles into a shared PatchPool (copy-on-write).
//
// Reading an absent patch yields the pool's fill value ("never observed"). Writing allocates the
// patch, or clones it first when another map shares it. When the pool is exhausted the write
// returns nullptr; callers count it and skip the cell rather than corrupting a shared patch.
#include <algorithm>
#include <cstddef>
#include <span>
#include <type_traits>

#include "core/config.hpp"
#include "core/grid/grid_geometry.hpp"
#include "core/map/patch_pool.hpp"
#include "core/memory/arena.hpp"
#include "core/status.hpp"

namespace core {

template <typename Cell, typename Summary = NoPatchSummary>
class PatchMap {
 public:
  using Pool = PatchPool<Cell, Summary>;
  // A patch made writable: its cells (row-major, kPatchSide wide) and its summary.
  struct WritablePatch {
    Cell* cells = nullptr;
    Summary* summary = nullptr;
  };

  // `geometry` must be a whole number of patches per axis, within the compile-time extent.
  Status init(Arena& arena, Pool& pool, const GridGeometry& geometry, const char* module) {
    if (geometry.width <= 0 || geometry.height <= 0 || geometry.width % config::kPatchSide != 0 ||
        geometry.height % config::kPatchSide != 0 || geometry.width > config::kMaxMapCellsPerAxis ||
        geometry.height > config::kMaxMapCellsPerAxis || !(geometry.resolution > 0.0)) {
      return Status::kInvalidArgument;
    }
    patches_x_ = geometry.width / config::kPatchSide;
    patches_y_ = geometry.height / config::kPatchSide;
    table_ = arena.carve<PatchHandle>(static_cast<std::size_t>(patches_x_) * patches_y_, module);
    if (table_.empty()) return Status::kCapacityExceeded;
    std::fill(table_.begin(), table_.end(), kNoPatch);
    pool_ = &pool;
    geometry_ = geometry;
    return Status::kOk;
  }

  const GridGeometry& geometry() const { return geometry_; }
  bool contains(CellIndex c) const { return geometry_.contains(c); }

  Cell get(CellIndex c) const {
    if (!contains(c)) return pool_->fill();
    const PatchHandle h = table_[patch_index(c)];
    return h == kNoPatch ? pool_->fill() : pool_->cells(h)[cell_offset(c)];
  }

  // Writable cell, or nullptr when outside the map or the pool is exhausted.
  Cell* mutable_cell(CellIndex c) {
    const PatchHandle h = writable_handle(c);
    return h == kNoPatch ? nullptr : pool_->cells(h) + cell_offset(c);
  }
  // The writable patch holding cell c (nulls when outside the map or the pool is exhausted).
  WritablePatch mutable_patch(CellIndex c) requires(!std::is_empty_v<Summary>) {
    const PatchHandle h = writable_handle(c);
    if (h == kNoPatch) return {};
    return {pool_->cells(h), &pool_->summary(h)};
  }

  // Share every patch of `other` (same pool and geometry): the O(patches) map copy of resampling.
  void share_from(const PatchMap& other) {
    for (std::size_t i = 0; i < table_.size(); ++i) {
      const PatchHandle h = other.table_[i];
      if (h != kNoPatch) pool_->retain(h);
      if (table_[i] != kNoPatch) pool_->release(table_[i]);
      table_[i] = h;
    }
  }

  void clear() {
    for (PatchHandle& h : table_) {
      if (h != kNoPatch) pool_->release(h);
      h = kNoPatch;
    }
  }

  int patches_x() const { return patches_x_; }
  int patches_y() const { return patches_y_; }
  PatchHandle patch(int px, int py) const { return table_[static_cast<std::size_t>(py) * patches_x_ + px]; }
  // The cells of the patch holding cell c (row-major, kPatchSide wide), or nullptr when that
  // patch was never written. c must be inside the map. For read-only fast paths.
  const Cell* patch_cells_of(CellIndex c) const {
    const PatchHandle h = table_[patch_index(c)];
    return h == kNoPatch ? nullptr : pool_->cells(h);
  }
  // The summary of the patch holding cell c, or nullptr when never written; c inside the map.
  const Summary* patch_summary_of(CellIndex c) const requires(!std::is_empty_v<Summary>) {
    const PatchHandle h = table_[patch_index(c)];
    return h == kNoPatch ? nullptr : &pool_->summary(h);
  }
  const Pool& pool() const { return *pool_; }

 private:
  // The handle of cell c's patch after allocating it or cloning it out of sharing.
  PatchHandle writable_handle(CellIndex c) {
    if (!contains(c)) return kNoPatch;
    PatchHandle& h = table_[patch_index(c)];
    if (h == kNoPatch) {
      h = pool_->allocate();
    } else if (pool_->shared(h)) {
      const PatchHandle copy = pool_->clone(h);
      if (copy == kNoPatch) return kNoPatch;
      pool_->release(h);
      h = copy;
    }
    return h;
  }

  std::size_t patch_index(CellIndex c) const {
    return static_cast<std::size_t>(c.y >> config::kPatchSideLog2) * patches_x_ + (c.x >> config::kPatchSideLog2);
  }
  static std::size_t cell_offset(CellIndex c) {
    constexpr int kMask = config::kPatchSide - 1;
    return static_cast<std::size_t>(c.y & kMask) * config::kPatchSide + (c.x & kMask);
  }

  Pool* pool_ = nullptr;
  std::span<PatchHandle> table_{};
  GridGeometry geometry_{};
  int patches_x_ = 0;
  int patches_y_ = 0;
};

}  // namespace core
