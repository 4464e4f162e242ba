#include "core/plan/frontiers.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace core {
namespace {

constexpr std::uint8_t kNone = 0;
constexpr std::uint8_t kFrontier = 1;
constexpr std::uint8_t kVisited = 2;

}  // namespace

Status FrontierFinder::init(Arena& arena, std::size_t max_cells) {
  max_cells_ = 0;
  reset();
  if (max_cells == 0 || max_cells > config::kMaxExploreCells) return Status::kInvalidArgument;
  mark_ = arena.carve<std::uint8_t>(max_cells, "frontiers");
  cells_ = arena.carve<int>(std::min(max_cells, config::kMaxFrontierCells), "frontiers");
  regions_ = arena.carve<FrontierRegion>(config::kMaxFrontierRegions, "frontiers");
  if (mark_.empty() || cells_.empty() || regions_.empty()) return Status::kCapacityExceeded;
  max_cells_ = max_cells;
  return Status::kOk;
}

void FrontierFinder::reset() {
  cell_count_ = region_count_ = 0;
  frontier_cells_ = dropped_cells_ = dropped_regions_ = small_regions_ = 0;
}

Status FrontierFinder::find(const PlanGrid& grid, const FrontierParams& params) {
  reset();
  if (max_cells_ == 0) return Status::kNotInitialized;
  if (!grid.valid() || !(params.free_probability >= 0.0 && params.free_probability <= 1.0)) {
    return Status::kInvalidArgument;
  }
  if (grid.size() > max_cells_) return Status::kCapacityExceeded;

  // Known bytes below free_limit are free (the same division as the cost map uses).
  int free_limit = 0;
  while (free_limit <= kPlanProbabilityScale &&
         static_cast<double>(free_limit) / kPlanProbabilityScale < params.free_probability) {
    ++free_limit;
  }

  // Pass 1: mark frontier cells, keeping the first ones in index order up to the list capacity.
  const int w = grid.width;
  const int h = grid.height;
  const std::uint8_t* c = grid.cells.data();
  std::uint8_t* mark = mark_.data();
  std::memset(mark, kNone, grid.size());
  const std::size_t capacity = cells_.size();
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = c + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      if (row[x] >= free_limit) continue;  // unknown (255), occupied or uncertain
      const bool frontier = (x > 0 && row[x - 1] == kPlanUnknown) || (x + 1 < w && row[x + 1] == kPlanUnknown) ||
                            (y > 0 && row[x - w] == kPlanUnknown) || (y + 1 < h && row[x + w] == kPlanUnknown);
      if (!frontier) continue;
      if (frontier_cells_ < capacity) mark[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + x] = kFrontier;
      ++frontier_cells_;
    }
  }
  dropped_cells_ = frontier_cells_ - std::min(frontier_cells_, capacity);

  // Pass 2: regions, seeded in index order (a seed is its region's lowest index).
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (mark[i] == kFrontier) grow_region(grid, static_cast<int>(i), params);
  }
  return Status::kOk;
}

void FrontierFinder::grow_region(const PlanGrid& grid, int seed, const FrontierParams& params) {
  // Breadth-first flood over 8-neighbours, using the output list itself as the queue: it holds
  // every kept frontier cell at most once, so the flood needs no other storage and cannot overflow.
  const int w = grid.width;
  const int h = grid.height;
  std::uint8_t* mark = mark_.data();
  int* list = cells_.data();
  const std::size_t first = cell_count_;
  list[cell_count_++] = seed;
  mark[seed] = kVisited;
  long long sum_x = 0;
  long long sum_y = 0;
  for (std::size_t head = first; head < cell_count_; ++head) {
    const int cell = list[head];
    const int cx = cell % w;
    const int cy = cell / w;
    sum_x += cx;
    sum_y += cy;
    for (int dy = -1; dy <= 1; ++dy) {
      const int ny = cy + dy;
      if (ny < 0 || ny >= h) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = cx + dx;
        if (nx < 0 || nx >= w) continue;
        const int n = ny * w + nx;
        if (mark[n] != kFrontier) continue;
        mark[n] = kVisited;
        list[cell_count_++] = n;
      }
    }
  }

  const std::size_t count = cell_count_ - first;
  if (count < static_cast<std::size_t>(std::max(params.min_region_cells, 0))) {
    ++small_regions_;
    cell_count_ = first;
    return;
  }
  if (region_count_ == regions_.size()) {
    ++dropped_regions_;
    dropped_cells_ += count;
    cell_count_ = first;
    return;
  }
  FrontierRegion& r = regions_[region_count_++];
  r.size = static_cast<int>(count);
  r.count = static_cast<int>(count);
  r.first = static_cast<int>(first);
  r.centroid_x = static_cast<double>(sum_x) / static_cast<double>(count);
  r.centroid_y = static_cast<double>(sum_y) / static_cast<double>(count);
  r.representative = -1;
  double best = 0.0;
  for (std::size_t k = first; k < cell_count_; ++k) {
    const int cell = list[k];
    const double ex = cell % w - r.centroid_x;
    const double ey = cell / w - r.centroid_y;
    const double d2 = ex * ex + ey * ey;
    if (r.representative < 0 || d2 < best || (d2 == best && cell < r.representative)) {
      r.representative = cell;
      best = d2;
    }
  }
}

}  // namespace core
