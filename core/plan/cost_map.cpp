#include "core/plan/cost_map.hpp"

#include <algorithm>
#include <cmath>

namespace core {
namespace {

// The blur works on blocks of kBlock consecutive cells in fixed-width loops over a local array,
// which GCC vectorises at -O2 (a loop of run-time length it would leave scalar there).
constexpr std::size_t kBlock = 8;
using Block = std::array<float, kBlock>;
std::size_t round_up(std::size_t n) { return (n + kBlock - 1) / kBlock * kBlock; }

bool finite_at_least(double v, double lo) { return std::isfinite(v) && v >= lo; }

// floor(num / den) for 0 < den <= 2 * kCostMapMaxWidth and |num| < 2^42 (squared column
// distances are at most (width + height)^2), in double: num converts exactly, the quotient's
// rounding error (< |num| / den * 2^-53) is far below the 1 / den gap between a non-integer
// quotient and the next integer, so floor is exact; and a double division is several times
// faster than a 64-bit integer one (this runs about once per cell).
std::int64_t floor_div(std::int64_t num, std::int64_t den) {
  return static_cast<std::int64_t>(std::floor(static_cast<double>(num) / static_cast<double>(den)));
}

}  // namespace

Status CostMap::init(Arena& arena, std::size_t max_cells) {
  max_cells_ = 0;
  size_ = 0;
  unit_ = total_units_ = 0;
  if (max_cells == 0 || max_cells > config::kMaxExploreCells) return Status::kInvalidArgument;
  const std::size_t row = std::min<std::size_t>(max_cells, static_cast<std::size_t>(kCostMapMaxWidth));
  // The ring needs min(2 R + 1, height) rows of round_up(width, kBlock) floats: never more than
  // the grid's cells plus the rounding of each row.
  constexpr std::size_t kRingRows = 2 * kMaxBlurRadiusCells + 1;
  const std::size_t ring = std::min(kRingRows * round_up(row), max_cells + kRingRows * (kBlock - 1));
  cost_ = arena.carve<float>(max_cells, "cost_map");
  distance_ = arena.carve<float>(max_cells, "cost_map");
  ring_ = arena.carve<float>(ring, "cost_map");
  padded_ = arena.carve<float>(round_up(row) + 2 * kMaxBlurRadiusCells, "cost_map");
  g_below_ = arena.carve<std::int32_t>(row, "cost_map");
  env_site_ = arena.carve<std::int32_t>(row, "cost_map");
  env_start_ = arena.carve<std::int32_t>(row, "cost_map");
  if (cost_.empty() || distance_.empty() || ring_.empty() || padded_.empty() || g_below_.empty() ||
      env_site_.empty() || env_start_.empty()) {
    return Status::kCapacityExceeded;
  }
  max_cells_ = max_cells;
  row_capacity_ = row;
  return Status::kOk;
}

Status CostMap::begin(const PlanGrid& grid, const CostParams& p) {
  // Until validated the map is empty: done, and every query answers "impassable".
  size_ = 0;
  width_ = height_ = 0;
  unit_ = total_units_ = 0;
  if (max_cells_ == 0) return Status::kNotInitialized;
  if (!grid.valid()) return Status::kInvalidArgument;
  if (grid.size() > max_cells_ || static_cast<std::size_t>(grid.width) > row_capacity_) {
    return Status::kCapacityExceeded;
  }
  if (!finite_at_least(p.robot_radius, 0.0) || !finite_at_least(p.safety_margin, 0.0) ||
      !finite_at_least(p.blur_sigma, 0.0) || !(p.obstacle_probability > 0.0 && p.obstacle_probability <= 1.0) ||
      !(std::isfinite(p.free_cost) && p.free_cost > 0.0) || !finite_at_least(p.blur_weight, 0.0)) {
    return Status::kInvalidArgument;
  }

  grid_ = grid.cells;
  params_ = p;
  width_ = grid.width;
  height_ = grid.height;
  resolution_ = grid.resolution;

  // Gaussian kernel over 3 sigma, normalised in double; computed once here so that the per-cell
  // work is multiply-adds only.
  const double sigma_cells = p.blur_sigma / grid.resolution;
  radius_ = 0;
  if (sigma_cells > 0.0) {
    radius_ = static_cast<int>(std::min<double>(std::ceil(3.0 * sigma_cells), kMaxBlurRadiusCells));
  }
  std::array<double, 2 * kMaxBlurRadiusCells + 1> w{};
  double sum = 0.0;
  for (int k = -radius_; k <= radius_; ++k) {
    const double v = radius_ == 0 ? 1.0 : std::exp(-0.5 * (k * k) / (sigma_cells * sigma_cells));
    w[static_cast<std::size_t>(k + radius_)] = v;
    sum += v;
  }
  kernel_.fill(0.0f);
  for (int k = 0; k <= 2 * radius_; ++k) {
    kernel_[static_cast<std::size_t>(k)] = static_cast<float>(w[static_cast<std::size_t>(k)] / sum);
  }
  ring_rows_ = std::min(2 * radius_ + 1, height_);
  ring_stride_ = round_up(static_cast<std::size_t>(width_));
  if (static_cast<std::size_t>(ring_rows_) * ring_stride_ > ring_.size()) {  // init sized it: never
    width_ = height_ = 0;
    return Status::kCapacityExceeded;
  }

  // Byte -> probability for the blur: unknown counts as 0.5 (thesis: no information), bytes above
  // 200 other than "unknown" as 1.
  for (int v = 0; v < 256; ++v) {
    probability_[static_cast<std::size_t>(v)] =
        v == kPlanUnknown ? 0.5f : v > kPlanProbabilityScale ? 1.0f : static_cast<float>(v) / kPlanProbabilityScale;
  }
  // Smallest byte whose probability reaches the obstacle threshold (the same division as the blur
  // uses, so 130 is an obstacle at 0.65).
  obstacle_byte_ = static_cast<std::uint8_t>(kPlanProbabilityScale + 1);
  for (int v = 0; v <= kPlanProbabilityScale; ++v) {
    if (static_cast<double>(v) / kPlanProbabilityScale >= p.obstacle_probability) {
      obstacle_byte_ = static_cast<std::uint8_t>(v);
      break;
    }
  }
  g_infinity_ = width_ + height_;  // beyond any real column distance (at most height - 1)
  // A cell exactly at radius + margin stays passable; the relative shrink keeps decimal radii
  // such as 0.30 m / 0.05 m = 5.999999999999999 from deciding that boundary by rounding.
  const double r_cells = (p.robot_radius + p.safety_margin) / grid.resolution;
  inflation_cells2_ = r_cells * r_cells * (1.0 - 1e-9);

  size_ = grid.size();
  total_units_ = 2 * height_;
  return Status::kOk;
}

bool CostMap::step(int max_rows) {
  int n = std::max(1, max_rows);
  while (n-- > 0 && unit_ < total_units_) {
    if (unit_ < height_) {
      forward_row(unit_);
    } else {
      backward_row(total_units_ - 1 - unit_);
    }
    ++unit_;
  }
  return done();
}

Status CostMap::build(const PlanGrid& grid, const CostParams& params) {
  const Status s = begin(grid, params);
  if (s != Status::kOk) return s;
  while (!step(height_)) {
  }
  return Status::kOk;
}

void CostMap::forward_row(int y) {
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::uint8_t* row = grid_.data() + static_cast<std::size_t>(y) * w;
  float* g = distance_.data() + static_cast<std::size_t>(y) * w;
  const float inf_g = static_cast<float>(g_infinity_);

  // Meijster phase 1, downward sweep: cells from the nearest obstacle at or above in the column.
  for (std::size_t x = 0; x < w; ++x) {
    const bool obstacle = row[x] != kPlanUnknown && row[x] >= obstacle_byte_;
    const float above = y == 0 ? inf_g : std::min(g[x - w] + 1.0f, inf_g);
    g[x] = obstacle ? 0.0f : above;
  }

  // Horizontal blur into the ring; outside the grid is unknown (0.5), like an unobserved cell.
  const std::size_t r = static_cast<std::size_t>(radius_);
  const std::size_t stride = ring_stride_;
  float* pad = padded_.data();
  for (std::size_t i = 0; i < r; ++i) pad[i] = 0.5f;
  for (std::size_t x = 0; x < w; ++x) pad[r + x] = probability_[row[x]];
  for (std::size_t i = r + w; i < stride + 2 * r; ++i) pad[i] = 0.5f;  // border and block tail
  float* out = ring_.data() + static_cast<std::size_t>(y % ring_rows_) * stride;
  for (std::size_t x = 0; x < w; x += kBlock) {
    Block acc{};
    for (std::size_t k = 0; k <= 2 * r; ++k) {
      const float wk = kernel_[k];
      const float* in = pad + x + k;
      for (std::size_t j = 0; j < kBlock; ++j) acc[j] += wk * in[j];
    }
    for (std::size_t j = 0; j < kBlock; ++j) out[x + j] = acc[j];  // the stride holds whole blocks
  }

  // The vertical blur of a row needs the R rows below it: emit it R rows late, and flush the
  // last R rows (whose lower neighbours lie outside the grid) with the last row.
  if (y >= radius_) emit_vertical_blur(y - radius_);
  if (y == height_ - 1) {
    for (int o = std::max(0, height_ - radius_); o < height_; ++o) emit_vertical_blur(o);
  }
}

void CostMap::emit_vertical_blur(int out_row) {
  const std::size_t w = static_cast<std::size_t>(width_);
  float* out = cost_.data() + static_cast<std::size_t>(out_row) * w;
  float outside = 0.0f;  // kernel weight of rows beyond the grid, at probability 0.5
  for (int k = 0; k <= 2 * radius_; ++k) {
    const int r = out_row - radius_ + k;
    if (r < 0 || r >= height_) outside += kernel_[static_cast<std::size_t>(k)] * 0.5f;
  }
  for (std::size_t x = 0; x < w; x += kBlock) {
    Block acc;
    acc.fill(outside);
    for (int k = 0; k <= 2 * radius_; ++k) {
      const int r = out_row - radius_ + k;
      if (r < 0 || r >= height_) continue;
      const float wk = kernel_[static_cast<std::size_t>(k)];
      const float* in = ring_.data() + static_cast<std::size_t>(r % ring_rows_) * ring_stride_ + x;
      for (std::size_t j = 0; j < kBlock; ++j) acc[j] += wk * in[j];
    }
    const std::size_t n = std::min(kBlock, w - x);
    for (std::size_t j = 0; j < n; ++j) out[x + j] = acc[j];
  }
}

void CostMap::backward_row(int y) {
  const int w = width_;
  const std::size_t base = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
  const std::uint8_t* row = grid_.data() + base;
  float* dist = distance_.data() + base;
  float* cost = cost_.data() + base;
  std::int32_t* g = g_below_.data();

  // Meijster phase 1, upward sweep: g_below_ becomes this row's final column distances.
  for (int x = 0; x < w; ++x) {
    const auto down = static_cast<std::int32_t>(dist[x]);
    g[x] = y == height_ - 1 ? down : std::min(down, g[x] + 1);
  }

  // Meijster phase 2: the lower envelope of the parabolas (x - i)^2 + g(i)^2 along the row.
  auto f = [g](std::int64_t x, std::int64_t i) {
    const std::int64_t gi = g[i];
    return (x - i) * (x - i) + gi * gi;
  };
  auto sep = [g](std::int64_t i, std::int64_t u) {
    const std::int64_t gi = g[i], gu = g[u];
    return floor_div(u * u - i * i + gu * gu - gi * gi, 2 * (u - i));
  };
  std::int32_t* s = env_site_.data();
  std::int32_t* t = env_start_.data();
  int q = 0;
  s[0] = 0;
  t[0] = 0;
  for (int u = 1; u < w; ++u) {
    while (q >= 0 && f(t[q], s[q]) > f(t[q], u)) --q;
    if (q < 0) {
      q = 0;
      s[0] = u;
    } else {
      const std::int64_t start = 1 + sep(s[q], u);
      if (start < w) {
        ++q;
        s[q] = u;
        t[q] = static_cast<std::int32_t>(start);
      }
    }
  }

  const std::int64_t inf2 = static_cast<std::int64_t>(g_infinity_) * g_infinity_;
  const float free_cost = static_cast<float>(params_.free_cost);
  const float weight = static_cast<float>(params_.blur_weight);
  for (int u = w - 1; u >= 0; --u) {
    const std::int64_t d2 = f(u, s[q]);
    if (u == t[q]) --q;
    // d2 >= inf2 only if the grid has no obstacle at all (any obstacle's column is finite in
    // every row); then the distance is infinite, whatever the (small) grid's inf2 is.
    const bool no_obstacle = d2 >= inf2;
    dist[u] = no_obstacle ? kImpassable : static_cast<float>(std::sqrt(static_cast<double>(d2)) * resolution_);
    const std::uint8_t v = row[u];
    const bool known = v != kPlanUnknown;
    const bool obstacle = known && v >= obstacle_byte_;
    const bool passable = (known || params_.unknown_passable) && !obstacle &&
                          (no_obstacle || static_cast<double>(d2) >= inflation_cells2_);
    cost[u] = passable ? free_cost + weight * cost[u] : kImpassable;
  }
}

}  // namespace core
