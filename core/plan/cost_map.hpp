#pragma once
// Cost of crossing each cell of the planning grid (thesis 4.2.1): the occupancy probability of the
// map convolved with a Gaussian, per metre travelled, plus a small floor so distance always counts;
// cells the robot's disc cannot occupy (too close to an obstacle, or unknown) are impassable.
//
// The build is split into row steps so that the control loop can spread it over its cycles:
// begin() validates and prepares (kernel, thresholds), then every step(n) does n row units. There
// are 2 * height units:
//   forward  (rows 0 .. H-1):  column distances to the nearest obstacle above (Meijster phase 1,
//                              downward sweep), the horizontal blur of the row into a ring of
//                              blurred rows, and the vertical blur of the row R rows behind;
//   backward (rows H-1 .. 0):  column distances from below (phase 1, upward sweep), the exact
//                              Euclidean distance transform of the row (Meijster phase 2), and the
//                              final cost of the row.
// Any split of the units gives a bit-identical result (same operations in the same order).
//
// Distances are EXACT Euclidean distances between cell centres (Meijster, Roerdink & Hesselink
// 2000, linear time), not a chamfer approximation: the inflation ring is a true disc.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "core/config.hpp"
#include "core/memory/arena.hpp"
#include "core/plan/plan_grid.hpp"
#include "core/status.hpp"

namespace core {

// Widest grid a cost map accepts: its row buffers hold one row of this many cells. Its own
// constant, not the map's largest extent (core/config.hpp kMaxMapCellsPerAxis): planning grids
// hold at most kMaxExploreCells (1024 x 1024) cells anyway, and a larger map bound must not grow
// the planner's buffers. 2048 cells = 102.4 m at 5 cm, the default map's width.
inline constexpr int kCostMapMaxWidth = 2048;
// Largest Gaussian kernel radius in cells (the ring holds 2 R + 1 blurred rows). 3 sigma of
// 0.15 m at 5 cm is 9 cells; 24 allows sigma up to 8 cells. A larger request is truncated at 24
// cells (still normalised); blur_radius_cells() reports the radius used.
inline constexpr int kMaxBlurRadiusCells = 24;

struct CostParams {
  double robot_radius = 0.25;          // m
  double safety_margin = 0.05;         // m, added to the radius for the impassable ring
  double blur_sigma = 0.15;            // m, standard deviation of the Gaussian; 0 = no blur
  double obstacle_probability = 0.65;  // known cells at or above are obstacles
  double free_cost = 0.05;             // per-metre cost floor of a passable cell; must be > 0
  double blur_weight = 1.0;            // per-metre cost of blurred probability 1
  bool unknown_passable = false;       // unknown cells passable (still blurred as p = 0.5)
};

class CostMap {
 public:
  static constexpr float kImpassable = std::numeric_limits<float>::infinity();

  // Carves storage for grids of up to max_cells (<= config::kMaxExploreCells) cells:
  // 8 bytes per cell plus row buffers.
  Status init(Arena& arena, std::size_t max_cells);

  // Starts a build of `grid` (which must stay unchanged until done()). kInvalidArgument for a
  // malformed grid or parameters, kCapacityExceeded for a grid larger than init's max_cells or
  // wider than kCostMapMaxWidth, kNotInitialized before init: then the map is empty (size 0,
  // done, every cell impassable).
  Status begin(const PlanGrid& grid, const CostParams& params);
  // Does up to max_rows row units (at least 1); returns true when the build is complete.
  bool step(int max_rows);
  // begin() + step() until done.
  Status build(const PlanGrid& grid, const CostParams& params);

  bool done() const { return unit_ >= total_units_; }
  std::size_t size() const { return size_; }
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  const CostParams& params() const { return params_; }

  // Per-metre cost of crossing the cell; kImpassable (+inf) if impassable or out of range.
  // Only meaningful once done().
  float cost(int index) const { return in_range(index) ? cost_[static_cast<std::size_t>(index)] : kImpassable; }
  bool passable(int index) const { return cost(index) < kImpassable; }
  // Distance (m) from the cell's centre to the nearest obstacle cell's centre; +inf if the grid
  // has no obstacle or the index is out of range.
  float obstacle_distance(int index) const {
    return in_range(index) ? distance_[static_cast<std::size_t>(index)] : kImpassable;
  }
  std::span<const float> costs() const { return cost_.first(size_); }

  int blur_radius_cells() const { return radius_; }
  // The normalised 1-D kernel (2 R + 1 weights) the separable blur uses.
  std::span<const float> blur_kernel() const { return {kernel_.data(), static_cast<std::size_t>(2 * radius_ + 1)}; }

 private:
  bool in_range(int index) const { return index >= 0 && static_cast<std::size_t>(index) < size_; }
  void forward_row(int y);
  void backward_row(int y);
  void emit_vertical_blur(int out_row);

  // Result, one entry per cell. During the build distance_ holds the phase-1 column distances
  // (whole cells, exact in float) before the backward sweep replaces them with metres.
  std::span<float> cost_;
  std::span<float> distance_;
  // Row buffers.
  std::span<float> ring_;     // min(2 R + 1, H) horizontally blurred rows, row r in slot r % that
  std::span<float> padded_;   // one row of probabilities padded by R cells of 0.5 on each side
  std::span<std::int32_t> g_below_;  // final column distances of the row below (backward sweep)
  std::span<std::int32_t> env_site_;   // Meijster phase 2: parabola sites of the lower envelope
  std::span<std::int32_t> env_start_;  // and the column where each becomes the minimum
  std::size_t max_cells_ = 0;
  std::size_t row_capacity_ = 0;

  // The build in progress.
  std::span<const std::uint8_t> grid_;
  CostParams params_{};
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.05;
  std::size_t size_ = 0;
  int unit_ = 0;
  int total_units_ = 0;
  int radius_ = 0;
  int ring_rows_ = 1;
  std::size_t ring_stride_ = 0;  // floats per ring row: the width rounded up to whole blocks
  std::int32_t g_infinity_ = 0;      // column distance meaning "no obstacle in this column"
  std::uint8_t obstacle_byte_ = 0;   // smallest known byte that is an obstacle
  double inflation_cells2_ = 0.0;    // squared (radius + margin) in cells, slightly shrunk
  std::array<float, 2 * kMaxBlurRadiusCells + 1> kernel_{};
  std::array<float, 256> probability_{};  // byte -> probability used by the blur
};

}  // namespace core
