#pragma once
// Travel cost from the robot to every cell (thesis 4.2.1): the value function of the cheapest
// 8-connected route over a CostMap, computed by Dijkstra's algorithm (deterministic value
// iteration in best-first order), and the cheapest path to a target read back from it.
//
// Step cost between neighbours u, v = mean of their per-metre costs * step length (resolution,
// or resolution * sqrt 2 diagonally). A diagonal step needs both cells it squeezes between to be
// passable (no corner cutting). Every cost is > 0 (CostParams::free_cost > 0), so values
// strictly increase along every optimal route, which makes the descent in path_to() terminate.
//
// Incremental: begin() resets (O(cells) fill) and seeds the start; step(n) settles up to n cells.
// Any split gives bit-identical values: the heap orders by (value, cell index), so the expansion
// order does not depend on how the work is chunked. The heap is an indexed 4-ary heap (decrease-key
// through each cell's slot), not a binary one: half the levels, and its child selection is
// branch-free, which made a whole-map search about twice as fast (measured, 800 x 800 cells).
// Values are floats (4 bytes a cell): the rounding of each step's addition accumulates to about
// 1e-7 relative per step along a route (1e-3 over a 9000-cell corridor).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "core/config.hpp"
#include "core/containers/fixed_vector.hpp"
#include "core/memory/arena.hpp"
#include "core/plan/cost_map.hpp"
#include "core/status.hpp"

namespace core {

using PlanPath = FixedVector<int, config::kMaxPathCells>;  // 32 KiB: keep it in an object, not on the stack

class TravelCost {
 public:
  static constexpr float kUnreachable = std::numeric_limits<float>::infinity();

  // Carves 16 bytes per cell for grids of up to max_cells (<= config::kMaxExploreCells) cells.
  Status init(Arena& arena, std::size_t max_cells);

  // Starts a search over `map` (complete, and unchanged until the search and every path_to() are
  // done) from `start_index`. Returns true if the start cell itself is passable. Otherwise the
  // search starts from the nearest passable cell (Euclidean, ties to the lower index) within
  // 2 * robot_radius of it, because a robot that drifted into the inflated ring must still be
  // able to plan its way out; start() tells which cell that is, -1 if there is none (or the map,
  // the index or the capacity was unusable), and then nothing is reachable.
  bool begin(const CostMap& map, int start_index);
  // Settles up to max_expansions cells (at least 1); true when the search is complete.
  bool step(std::size_t max_expansions);
  // begin() + step() until done; returns begin()'s answer.
  bool run(const CostMap& map, int start_index);

  bool done() const { return heap_size_ == 0; }
  int start() const { return start_; }
  std::size_t expanded() const { return expanded_; }

  // Cost of the cheapest route from start() to the cell; kUnreachable (+inf) if there is none or
  // the index is out of range. Final once done().
  float value(int index) const {
    return in_range(index) ? nodes_[static_cast<std::size_t>(index)].value : kUnreachable;
  }
  bool reachable(int index) const { return value(index) < kUnreachable; }

  // The cheapest path, ordered start() -> target, by descent on the value function from the
  // target: each step goes to the neighbour n (allowed move, value(n) < value(current)) that
  // minimises value(n) + step cost(n, current), ties to the lower index. That is the Bellman
  // argmin, so the path's summed step cost equals value(target). (The thesis' "neighbour of
  // lowest value" ignores the step's length and cost: where costs vary it can leave the optimal
  // route; on a uniform map both agree.) On error `out` is empty: kInvalidArgument if the
  // search is not done or the target is out of range or unreachable, kCapacityExceeded if the
  // path has more than config::kMaxPathCells cells.
  Status path_to(int target_index, PlanPath& out) const;

  // The step cost both the search and path_to() use, so they agree to the last bit: the mean of
  // the two per-metre costs times the length, written as (a + b) * (length / 2).
  static float edge_cost(float cost_a, float cost_b, float half_length) { return (cost_a + cost_b) * half_length; }

 private:
  bool in_range(int index) const { return index >= 0 && static_cast<std::size_t>(index) < size_; }
  int substitute_start(const CostMap& map, int start_index) const;
  // Indexed 4-ary heap of open cells keyed by (value, index); Node::pos is each cell's slot.
  std::uint64_t key_of(int cell) const;
  void sift_up(std::size_t slot, std::uint64_t key);
  void sift_hole_down(std::size_t slot, std::uint64_t key);
  void push_or_decrease(int cell);
  int pop();

  static constexpr std::int32_t kNever = -1;   // Node::pos: not yet seen
  static constexpr std::int32_t kClosed = -2;  // Node::pos: settled

  // A cell's value and heap slot side by side: the search touches both, and on a large map each
  // separate array would cost its own cache miss.
  struct Node {
    float value;
    std::int32_t pos;
  };
  std::span<Node> nodes_;
  std::span<std::uint64_t> heap_;  // keys: value bits << 32 | cell index
  std::size_t max_cells_ = 0;

  const CostMap* map_ = nullptr;
  std::size_t size_ = 0;
  int width_ = 0;
  int height_ = 0;
  float half_straight_ = 0.0f;  // half a step's length: resolution / 2 and resolution * sqrt 2 / 2
  float half_diagonal_ = 0.0f;
  int start_ = -1;
  std::size_t heap_size_ = 0;
  std::size_t expanded_ = 0;
};

}  // namespace core
