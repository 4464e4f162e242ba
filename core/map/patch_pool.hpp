#pragma once
// A fixed pool of square map patches with reference counts (copy-on-write sharing between maps).
//
// Particles must not copy whole maps: a map is a table of patch handles, copying a map copies the
// table and bumps reference counts, and a write to a shared patch clones only that patch. The pool
// is carved from the arena at init; exhaustion makes allocate()/clone() return kNoPatch and is
// counted, so the caller can refuse the update and keep its last consistent state.
//
// A patch may carry a Summary beside its cells (a digest the map's owner keeps in step with the
// cells, e.g. one bit per cell for a fast test): it is reset with the patch and copied with it.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "core/config.hpp"
#include "core/memory/arena.hpp"
#include "core/status.hpp"

namespace core {

using PatchHandle = std::uint32_t;
inline constexpr PatchHandle kNoPatch = 0xFFFFFFFFu;

// No summary: nothing is carved or copied for it.
struct NoPatchSummary {};

template <typename Cell, typename Summary = NoPatchSummary>
class PatchPool {
  static constexpr bool kHasSummary = !std::is_empty_v<Summary>;

 public:
  Status init(Arena& arena, std::size_t capacity, Cell fill, const char* module) {
    cells_ = arena.carve<Cell>(capacity * config::kPatchCells, module);
    refs_ = arena.carve<std::uint32_t>(capacity, module);
    free_ = arena.carve<PatchHandle>(capacity, module);
    if (capacity == 0 || cells_.empty() || refs_.empty() || free_.empty()) return Status::kCapacityExceeded;
    if constexpr (kHasSummary) {
      summaries_ = arena.carve<Summary>(capacity, module);
      if (summaries_.empty()) return Status::kCapacityExceeded;
    }
    fill_ = fill;
    // The free list hands out low handles first, so usage is deterministic.
    for (std::size_t i = 0; i < capacity; ++i) free_[i] = static_cast<PatchHandle>(capacity - 1 - i);
    free_count_ = capacity;
    return Status::kOk;
  }

  // A fresh patch with every cell at the fill value and one reference.
  PatchHandle allocate() {
    if (free_count_ == 0) {
      ++exhausted_;
      return kNoPatch;
    }
    const PatchHandle h = free_[--free_count_];
    refs_[h] = 1;
    std::fill_n(cells(h), config::kPatchCells, fill_);
    if constexpr (kHasSummary) summaries_[h] = Summary{};
    note_use();
    return h;
  }

  // A private copy of `h` with one reference (the caller then releases its reference to `h`).
  PatchHandle clone(PatchHandle h) {
    if (free_count_ == 0) {
      ++exhausted_;
      return kNoPatch;
    }
    const PatchHandle c = free_[--free_count_];
    refs_[c] = 1;
    std::copy_n(cells(h), config::kPatchCells, cells(c));
    if constexpr (kHasSummary) summaries_[c] = summaries_[h];
    note_use();
    return c;
  }

  void retain(PatchHandle h) { ++refs_[h]; }
  void release(PatchHandle h) {
    if (--refs_[h] == 0) free_[free_count_++] = h;
  }
  bool shared(PatchHandle h) const { return refs_[h] > 1; }
  std::uint32_t references(PatchHandle h) const { return refs_[h]; }

  Cell* cells(PatchHandle h) { return cells_.data() + static_cast<std::size_t>(h) * config::kPatchCells; }
  const Cell* cells(PatchHandle h) const {
    return cells_.data() + static_cast<std::size_t>(h) * config::kPatchCells;
  }

  // The patch's summary (only with a Summary type).
  Summary& summary(PatchHandle h) requires kHasSummary { return summaries_[h]; }
  const Summary& summary(PatchHandle h) const requires kHasSummary { return summaries_[h]; }

  std::size_t capacity() const { return refs_.size(); }
  std::size_t in_use() const { return refs_.size() - free_count_; }
  std::size_t high_water() const { return high_water_; }
  std::uint64_t exhausted() const { return exhausted_; }
  // Cells, summary, reference count and free-list entry.
  static constexpr std::size_t bytes_per_patch() {
    return sizeof(Cell) * config::kPatchCells + (kHasSummary ? sizeof(Summary) : 0) + 2 * sizeof(std::uint32_t);
  }
  Cell fill() const { return fill_; }

 private:
  void note_use() { high_water_ = std::max(high_water_, in_use()); }

  std::span<Cell> cells_{};
  std::span<Summary> summaries_{};
  std::span<std::uint32_t> refs_{};
  std::span<PatchHandle> free_{};
  std::size_t free_count_ = 0;
  std::size_t high_water_ = 0;
  std::uint64_t exhausted_ = 0;
  Cell fill_{};
};

}  // namespace core
