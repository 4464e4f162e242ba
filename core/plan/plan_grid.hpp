#pragma once
// The planner's input: a dense snapshot of the map, one byte per cell, taken once per decision so
// that planning never reads the live (copy-on-write, possibly SLAM-shared) map while it changes.
//
// Cells are row-major (index = y * width + x). A byte 0..200 is the occupancy probability times
// 200; kPlanUnknown marks a cell never observed. Bytes 201..254 are not produced by the snapshot;
// the planner reads them as probability 1 (the conservative choice) rather than rejecting the grid.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"

namespace core {

inline constexpr std::uint8_t kPlanUnknown = 255;
inline constexpr int kPlanProbabilityScale = 200;  // byte = probability * 200

struct PlanGrid {
  int width = 0;
  int height = 0;
  double resolution = 0.05;  // m per cell
  std::span<const std::uint8_t> cells;

  std::size_t size() const {
    return width > 0 && height > 0 ? static_cast<std::size_t>(width) * static_cast<std::size_t>(height) : 0;
  }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  bool contains_index(int index) const { return index >= 0 && static_cast<std::size_t>(index) < size(); }
  int index(int x, int y) const { return y * width + x; }
  int x_of(int index) const { return index % width; }
  int y_of(int index) const { return index / width; }
  bool unknown(int index) const { return cells[static_cast<std::size_t>(index)] == kPlanUnknown; }
  // Well formed: positive extent, a span of exactly width * height bytes, within the capacity of
  // every dense exploration grid, and a positive finite resolution.
  bool valid() const {
    return width > 0 && height > 0 && size() <= config::kMaxExploreCells && cells.size() == size() &&
           resolution > 0.0 && resolution < 1e6;
  }
};

}  // namespace core
