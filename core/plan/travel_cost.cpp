#include "core/plan/travel_cost.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace core {
namespace {

// The neighbour order path_to() scans (its ties go to the lower index anyway); step() relaxes in
// the same order: 4 straight, then 4 diagonal.
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

}  // namespace

Status TravelCost::init(Arena& arena, std::size_t max_cells) {
  max_cells_ = 0;
  size_ = 0;
  heap_size_ = 0;
  start_ = -1;
  if (max_cells == 0 || max_cells > config::kMaxExploreCells) return Status::kInvalidArgument;
  nodes_ = arena.carve<Node>(max_cells, "travel_cost");
  heap_ = arena.carve<std::uint64_t>(max_cells, "travel_cost");
  if (nodes_.empty() || heap_.empty()) return Status::kCapacityExceeded;
  max_cells_ = max_cells;
  return Status::kOk;
}

int TravelCost::substitute_start(const CostMap& map, int start_index) const {
  const double limit = 2.0 * map.params().robot_radius / map.resolution();
  const int r = static_cast<int>(std::floor(limit));
  const double limit2 = limit * limit * (1.0 + 1e-9);  // a cell exactly at 2 r counts, despite rounding
  const int sx = start_index % width_;
  const int sy = start_index / width_;
  int best = -1;
  int best_d2 = 0;
  // Row-major over the window, strict comparison: ties go to the lower index.
  for (int y = std::max(0, sy - r); y <= std::min(height_ - 1, sy + r); ++y) {
    for (int x = std::max(0, sx - r); x <= std::min(width_ - 1, sx + r); ++x) {
      const int d2 = (x - sx) * (x - sx) + (y - sy) * (y - sy);
      if (static_cast<double>(d2) > limit2 || (best >= 0 && d2 >= best_d2)) continue;
      const int i = y * width_ + x;
      if (!map.passable(i)) continue;
      best = i;
      best_d2 = d2;
    }
  }
  return best;
}

bool TravelCost::begin(const CostMap& map, int start_index) {
  map_ = &map;
  heap_size_ = 0;
  expanded_ = 0;
  start_ = -1;
  size_ = 0;
  if (max_cells_ == 0 || !map.done() || map.size() == 0 || map.size() > max_cells_) return false;
  size_ = map.size();
  width_ = map.width();
  height_ = map.height();
  half_straight_ = static_cast<float>(0.5 * map.resolution());
  half_diagonal_ = static_cast<float>(0.5 * map.resolution() * std::sqrt(2.0));
  std::fill_n(nodes_.data(), size_, Node{kUnreachable, kNever});
  if (!in_range(start_index)) return false;

  const bool start_passable = map.passable(start_index);
  start_ = start_passable ? start_index : substitute_start(map, start_index);
  if (start_ >= 0) {
    nodes_[static_cast<std::size_t>(start_)].value = 0.0f;
    push_or_decrease(start_);
  }
  return start_passable;
}

bool TravelCost::step(std::size_t max_expansions) {
  std::size_t n = std::max<std::size_t>(1, max_expansions);
  const float* cost = map_ != nullptr ? map_->costs().data() : nullptr;
  Node* node = nodes_.data();
  const int w = width_;
  const float half_straight = half_straight_;
  const float half_diagonal = half_diagonal_;
  while (n-- > 0 && heap_size_ > 0) {
    const int u = pop();
    ++expanded_;
    const int ux = u % w;
    const int uy = u / w;
    const float cu = cost[u];
    const float vu = node[u].value;
    // No "settled" test: a settled v has value(v) <= value(u) <= candidate, so it is never
    // improved (and skipping the lookup saves a cache miss per neighbour on large maps).
    auto relax = [&](int v, float cv, float half_length) {
      if (!(cv < kUnreachable)) return;
      const float candidate = vu + edge_cost(cu, cv, half_length);
      if (candidate < node[v].value) {
        node[v].value = candidate;
        push_or_decrease(v);
      }
    };
    // The 4 straight neighbours (+inf outside the grid), in the order of kDx / kDy ...
    const float c_right = ux + 1 < w ? cost[u + 1] : kUnreachable;
    const float c_left = ux > 0 ? cost[u - 1] : kUnreachable;
    const float c_up = uy + 1 < height_ ? cost[u + w] : kUnreachable;
    const float c_down = uy > 0 ? cost[u - w] : kUnreachable;
    relax(u + 1, c_right, half_straight);
    relax(u - 1, c_left, half_straight);
    relax(u + w, c_up, half_straight);
    relax(u - w, c_down, half_straight);
    // ... then the diagonals, each only between two passable straight neighbours (no corner
    // cutting; this also keeps them inside the grid).
    const bool right = c_right < kUnreachable, left = c_left < kUnreachable;
    const bool up = c_up < kUnreachable, down = c_down < kUnreachable;
    if (right && up) relax(u + w + 1, cost[u + w + 1], half_diagonal);
    if (right && down) relax(u - w + 1, cost[u - w + 1], half_diagonal);
    if (left && up) relax(u + w - 1, cost[u + w - 1], half_diagonal);
    if (left && down) relax(u - w - 1, cost[u - w - 1], half_diagonal);
  }
  return done();
}

bool TravelCost::run(const CostMap& map, int start_index) {
  const bool ok = begin(map, start_index);
  while (!step(size_)) {
  }
  return ok;
}

Status TravelCost::path_to(int target_index, PlanPath& out) const {
  out.clear();
  if (!done() || map_ == nullptr || !reachable(target_index)) return Status::kInvalidArgument;
  const float* cost = map_->costs().data();
  int cur = target_index;
  if (!out.push_back(cur)) return Status::kCapacityExceeded;
  while (cur != start_) {
    const int cx = cur % width_;
    const int cy = cur / width_;
    const float vc = nodes_[static_cast<std::size_t>(cur)].value;
    int best = -1;
    float best_score = kUnreachable;
    for (int d = 0; d < 8; ++d) {
      const int nx = cx + kDx[d];
      const int ny = cy + kDy[d];
      if (nx < 0 || ny < 0 || nx >= width_ || ny >= height_) continue;
      const int n = cur + kDy[d] * width_ + kDx[d];
      const float vn = nodes_[static_cast<std::size_t>(n)].value;
      if (!(vn < vc)) continue;  // strictly downhill: the walk cannot cycle
      float half_length = half_straight_;
      if (d >= 4) {
        if (!(cost[cur + kDx[d]] < kUnreachable) || !(cost[cur + kDy[d] * width_] < kUnreachable)) continue;
        half_length = half_diagonal_;
      }
      const float score = vn + edge_cost(cost[n], cost[cur], half_length);
      if (score < best_score || (score == best_score && n < best)) {
        best = n;
        best_score = score;
      }
    }
    if (best < 0) {  // no downhill neighbour: cannot happen for a finished search; refuse, no UB
      out.clear();
      return Status::kInvalidArgument;
    }
    if (!out.push_back(best)) {
      out.clear();
      return Status::kCapacityExceeded;
    }
    cur = best;
  }
  std::reverse(out.begin(), out.end());
  return Status::kOk;
}

std::uint64_t TravelCost::key_of(int cell) const {
  // Non-negative floats order like their bit patterns, so (value bits, index) in one integer
  // compares as (value, index): one comparison per heap level, no lookup through nodes_.
  const auto bits = std::bit_cast<std::uint32_t>(nodes_[static_cast<std::size_t>(cell)].value);
  return (std::uint64_t{bits} << 32) | static_cast<std::uint32_t>(cell);
}

// A 4-ary heap: half the levels of a binary one, and the minimum of four children is found
// without branches; this is most of the search's time on a mostly free map.
constexpr std::size_t kArity = 4;

void TravelCost::sift_up(std::size_t slot, std::uint64_t key) {
  std::uint64_t* heap = heap_.data();
  Node* node = nodes_.data();
  while (slot > 0) {
    const std::size_t parent = (slot - 1) / kArity;
    const std::uint64_t p = heap[parent];
    if (p <= key) break;
    heap[slot] = p;
    node[static_cast<std::uint32_t>(p)].pos = static_cast<std::int32_t>(slot);
    slot = parent;
  }
  heap[slot] = key;
  node[static_cast<std::uint32_t>(key)].pos = static_cast<std::int32_t>(slot);
}

void TravelCost::sift_hole_down(std::size_t slot, std::uint64_t key) {
  // Bottom-up removal (Floyd): move the hole to a leaf along the smallest children without
  // comparing against `key`, then let `key` (the heap's last element, usually large) rise from
  // there. That saves a comparison and an unpredictable branch per level.
  std::uint64_t* heap = heap_.data();
  Node* node = nodes_.data();
  const std::size_t n = heap_size_;
  for (;;) {
    const std::size_t c = kArity * slot + 1;
    if (c >= n) break;
    std::size_t best = c;
    std::uint64_t best_key = heap[c];
    if (c + 3 < n) {
      // Arithmetic selects: GCC turns conditional expressions here into branches, and those
      // mispredict about half the time (they were most of a search's time).
      const std::uint64_t k0 = best_key, k1 = heap[c + 1], k2 = heap[c + 2], k3 = heap[c + 3];
      const std::uint64_t s01 = k1 < k0, s23 = k3 < k2;
      const std::uint64_t m01 = k0 ^ ((k0 ^ k1) & (0 - s01));
      const std::uint64_t m23 = k2 ^ ((k2 ^ k3) & (0 - s23));
      const std::uint64_t s = m23 < m01;
      best = c + ((s01 & ~s) | ((2 + s23) & (0 - s)));
      best_key = m01 ^ ((m01 ^ m23) & (0 - s));
    } else {
      for (std::size_t i = c + 1; i < n; ++i) {
        if (heap[i] < best_key) {
          best = i;
          best_key = heap[i];
        }
      }
    }
    heap[slot] = best_key;
    node[static_cast<std::uint32_t>(best_key)].pos = static_cast<std::int32_t>(slot);
    slot = best;
  }
  sift_up(slot, key);
}

void TravelCost::push_or_decrease(int cell) {
  // Capacity: every cell enters the heap at most once (kNever -> slot -> kClosed), and the heap
  // holds max_cells slots, so a push can never overflow.
  const std::int32_t p = nodes_[static_cast<std::size_t>(cell)].pos;
  if (p == kNever) {
    sift_up(heap_size_++, key_of(cell));
  } else if (p >= 0) {
    sift_up(static_cast<std::size_t>(p), key_of(cell));  // values only decrease: it can only rise
  }
  // kClosed: a settled cell is never improved (see step()); ignoring it keeps the heap sound.
}

int TravelCost::pop() {
  const auto top = static_cast<int>(static_cast<std::uint32_t>(heap_[0]));
  --heap_size_;
  if (heap_size_ > 0) sift_hole_down(0, heap_[heap_size_]);
  nodes_[static_cast<std::size_t>(top)].pos = kClosed;
  return top;
}

}  // namespace core
