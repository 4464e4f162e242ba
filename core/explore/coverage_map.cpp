#include "core/explore/coverage_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <type_traits>

namespace core {
namespace {
constexpr const char* kModule = "coverage_map";
constexpr std::size_t kLanes = config::kMaxCoverageBins;
static_assert(kLanes == 16, "with_lanes dispatches on 4, 8, 12 or 16 lanes");
using Lanes = std::array<float, kLanes>;

// The numerical kernels work on the first N lanes of a Lanes, N = bins rounded up to a multiple
// of 4 (lanes past the bins are 0 or multiplied by 0), as N / 4 four-float vectors (GCC's vector
// extension, which maps onto SSE or NEON) held in registers: 11 bins cost 3 vectors, not 4. Each
// lane goes through the same float operations, in the same order, as in a loop over the lanes,
// so the results are those of that loop to the last bit (no FMA: ISO C++ mode contracts none).
// Written as loops over local arrays, GCC at -O2 kept the three vectors of a loop in memory and
// did not unroll it: the two trial updates of a cell cost twice as much (measured, 40 m map).
// The kernels are forced inline: out of line every argument went through memory.
using V4 = float __attribute__((vector_size(16)));
using U4 = std::uint32_t __attribute__((vector_size(16)));
using I4 = std::int32_t __attribute__((vector_size(16)));

template <std::size_t N>
struct Vecs {
  static_assert(N % 4 == 0 && N >= 4 && N <= kLanes, "whole vectors of a Lanes");
  V4 v[N / 4];
};

// Lanes 0 .. N-1 of `x`, which may be any float pointer (a cell's histogram is not aligned).
template <std::size_t N>
[[gnu::always_inline]] inline Vecs<N> load(const float* x) {
  Vecs<N> out;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) __builtin_memcpy(&out.v[j], x + 4 * j, sizeof(V4));
  return out;
}

// Four partial sums, lane k of the vector holding x[k] + x[k + 4] + ...: a serial float sum is
// a chain of dependent adds the compiler may not reorder on its own.
template <std::size_t N>
[[gnu::always_inline]] inline float lane_sum(const Vecs<N>& x) {
  V4 s = V4{0.0f, 0.0f, 0.0f, 0.0f} + x.v[0];
  #pragma GCC unroll 4
  for (std::size_t j = 1; j < N / 4; ++j) s += x.v[j];
  return (s[0] + s[2]) + (s[1] + s[3]);
}

// x ln x of every lane, 0 for x = 0. The logarithm is Cephes' logf (~1e-7 relative error),
// written out because std::log was most of the cost of an update and this vectorises.
[[gnu::always_inline]] inline V4 x_log_x(V4 x) {
  // x = (1 + f) 2^e with 1 + f in [sqrt(1/2), sqrt(2)), which keeps the polynomial's argument
  // small; integer arithmetic only (musl's logf reduction), so there is no branch.
  const U4 bits = std::bit_cast<U4>(x);
  const U4 offset = bits - 0x3F3504F3u;  // the bits of sqrt(1/2)
  const V4 e = __builtin_convertvector(std::bit_cast<I4>(offset) >> 23, V4);
  const V4 f = std::bit_cast<V4>(bits - (offset & 0xFF800000u)) - 1.0f;
  const V4 z = f * f;
  // ln(1 + f) = f - z / 2 + f z P(f); P in Estrin's scheme, a shorter dependency chain than Horner's.
  const V4 p01 = 3.3333331174e-1f - 2.4999993993e-1f * f;
  const V4 p23 = 2.0000714765e-1f - 1.6668057665e-1f * f;
  const V4 p45 = 1.4249322787e-1f - 1.2420140846e-1f * f;
  const V4 p67 = 1.1676998740e-1f - 1.1514610310e-1f * f;
  const V4 z2 = z * z;
  const V4 poly = (p01 + p23 * z) + z2 * ((p45 + p67 * z) + z2 * 7.0376836292e-2f);
  // ln 2 = 0.693359375 - 2.12194440e-4: the first part is exact in float.
  const V4 ln = f + (poly * f * z - 0.5f * z - 2.12194440e-4f * e) + 0.693359375f * e;
  return x * ln;
}

template <std::size_t N>
[[gnu::always_inline]] inline Vecs<N> x_log_x(const Vecs<N>& x) {
  Vecs<N> out;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) out.v[j] = x_log_x(x.v[j]);
  return out;
}

// The likelihood (1 - u) gauss + u of every bin (0 past the bins), and the floor of every bin.
template <std::size_t N>
struct Likelihood {
  Vecs<N> l, floor;
};

template <std::size_t N>
[[gnu::always_inline]] inline Likelihood<N> likelihood(const Lanes& gauss, const Lanes& active, float u) {
  const float w = 1.0f - u;
  const Vecs<N> g = load<N>(gauss.data()), a = load<N>(active.data());
  Likelihood<N> out;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) {
    out.l.v[j] = w * g.v[j] + u * a.v[j];
    out.floor.v[j] = CoverageMap::kBinFloor * a.v[j];
  }
  return out;
}

// The posterior of `prior` under the likelihood, with every bin held at the floor, renormalised
// into `post`; its entropy into `entropy`. False (nothing written) when no bin had any likelihood
// left, which only a tiny sigma with no uniform term can do. `post` may be null: only the
// entropy is wanted (outlook()).
template <std::size_t N>
[[gnu::always_inline]] inline bool posterior(const Vecs<N>& prior, const Likelihood<N>& like, Lanes* post,
                                             float& entropy) {
  Vecs<N> p;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) p.v[j] = prior.v[j] * like.l.v[j];
  const float sum = lane_sum<N>(p);
  if (!(sum > 0.0f)) return false;
  const float inv_sum = 1.0f / sum;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) {
    // std::max(p, floor): the same answer for the finite, non-negative values here.
    const V4 q = p.v[j] * inv_sum;
    p.v[j] = q < like.floor.v[j] ? like.floor.v[j] : q;
  }
  // The floor added total - 1 <= bins * 1e-6: the entropy of p / total is
  // ln(total) - sum p ln p / total, and ln(total) = total - 1 to within 1e-10.
  const float total = lane_sum<N>(p);
  const float inv_total = 1.0f / total;
  entropy = (total - 1.0f) - inv_total * lane_sum<N>(x_log_x<N>(p));
  if (post != nullptr) {
    #pragma GCC unroll 4
    for (std::size_t j = 0; j < N / 4; ++j) {
      const V4 q = p.v[j] * inv_total;
      __builtin_memcpy(post->data() + 4 * j, &q, sizeof(V4));
    }
  }
  return true;
}

template <std::size_t N>
[[gnu::always_inline]] inline bool posterior(const float* prior, const Lanes& gauss, const Lanes& active, float u,
                                             Lanes* post, float& entropy) {
  return posterior<N>(load<N>(prior), likelihood<N>(gauss, active, u), post, entropy);
}

// The entropies after a 'passed' (gauss0) and an 'endpoint' (gauss1) observation, both from one
// read of the prior and without the posteriors: the same operations as update() (so the same
// bits), inlined into one function. False when either has no likelihood left (see posterior()).
template <std::size_t N>
bool both_entropies(const float* prior, const Lanes& gauss0, const Lanes& gauss1, const Lanes& active, float u,
                    float& h0, float& h1) {
  const Vecs<N> cell = load<N>(prior);
  return posterior<N>(cell, likelihood<N>(gauss0, active, u), nullptr, h0) &&
         posterior<N>(cell, likelihood<N>(gauss1, active, u), nullptr, h1);
}

template <std::size_t N>
[[gnu::always_inline]] inline float expected_coverage(const float* cell, const Lanes& coverage) {
  const Vecs<N> c = load<N>(cell), k = load<N>(coverage.data());
  Vecs<N> m;
  #pragma GCC unroll 4
  for (std::size_t j = 0; j < N / 4; ++j) m.v[j] = c.v[j] * k.v[j];
  return lane_sum<N>(m);
}

// Calls f(std::integral_constant<std::size_t, N>) for the lane count the map uses.
template <typename F>
auto with_lanes(std::size_t lanes, F&& f) {
  switch (lanes) {
    case 4: return f(std::integral_constant<std::size_t, 4>{});
    case 8: return f(std::integral_constant<std::size_t, 8>{});
    case 12: return f(std::integral_constant<std::size_t, 12>{});
    default: return f(std::integral_constant<std::size_t, 16>{});
  }
}

double distance(const GridGeometry& g, CellIndex c, double x, double y) {
  const double dx = g.cell_center_x(c.x) - x;
  const double dy = g.cell_center_y(c.y) - y;
  return std::sqrt(dx * dx + dy * dy);
}

bool usable_distance(double d) { return d >= 0.0 && d <= 1e9; }  // false for NaN and inf
}  // namespace

double occupancy_entropy(double p) {
  if (!(p > 0.0 && p < 1.0)) return 0.0;
  return -p * std::log(p) - (1.0 - p) * std::log(1.0 - p);
}

CoverageMap::CoverageMap() : max_entropy_(static_cast<float>(std::log(bins_))) {}

Status CoverageMap::init(Arena& arena, const GridGeometry& g, const CoverageParams& p) {
  geometry_ = {};
  probs_ = {};
  entropy_ = {};
  observed_ = {};
  uniform_outlook_ = {};
  tile_revision_ = {};
  tiles_x_ = tiles_y_ = 0;
  revision_ = 0;
  const bool valid = p.bins >= 2 && p.bins <= config::kMaxCoverageBins && std::isfinite(p.sigma) && p.sigma > 0.0 &&
                     p.uniform_base >= 0.0 && p.uniform_base <= 1.0 && p.uniform_per_m >= 0.0 &&
                     std::isfinite(p.uniform_per_m) && p.uniform_max >= 0.0 && p.uniform_max <= 1.0;
  if (!valid || g.width <= 0 || g.height <= 0 || !(g.resolution > 0.0) || !std::isfinite(g.resolution)) {
    return Status::kInvalidArgument;
  }
  const std::size_t cells = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  if (cells > config::kMaxExploreCells) return Status::kCapacityExceeded;
  const auto bins = static_cast<std::size_t>(p.bins);
  std::span<float> probs = arena.carve<float>(cells * bins + kLanes, kModule);
  std::span<float> entropy = arena.carve<float>(cells, kModule);
  std::span<std::uint8_t> observed = arena.carve<std::uint8_t>(cells, kModule);
  std::span<UniformOutlook> uniform_outlook = arena.carve<UniformOutlook>(kUniformOutlooks, kModule);
  const int tiles_x = ((g.width - 1) >> kTileShift) + 1;
  const int tiles_y = ((g.height - 1) >> kTileShift) + 1;
  std::span<std::uint32_t> tile_revision =
      arena.carve<std::uint32_t>(static_cast<std::size_t>(tiles_x) * static_cast<std::size_t>(tiles_y), kModule);
  if (probs.empty() || entropy.empty() || observed.empty() || uniform_outlook.empty() || tile_revision.empty()) {
    return Status::kCapacityExceeded;
  }
  std::fill(uniform_outlook.begin(), uniform_outlook.end(), UniformOutlook{kNoEntry, 0.0f, 0.0f});

  params_ = p;
  bins_ = p.bins;
  lanes_ = (bins + 3) / 4 * 4;
  max_entropy_ = static_cast<float>(std::log(p.bins));
  std::fill(probs.begin(), probs.end() - kLanes, 1.0f / static_cast<float>(p.bins));
  std::fill(probs.end() - kLanes, probs.end(), 0.0f);
  std::fill(entropy.begin(), entropy.end(), static_cast<float>(max_entropy_));
  std::fill(observed.begin(), observed.end(), std::uint8_t{0});
  probs_ = probs;
  entropy_ = entropy;
  observed_ = observed;
  uniform_outlook_ = uniform_outlook;
  tile_revision_ = tile_revision;
  tiles_x_ = tiles_x;
  tiles_y_ = tiles_y;
  active_ = {};
  coverage_ = {};
  for (std::size_t i = 0; i < bins; ++i) {
    active_[i] = 1.0f;
    coverage_[i] = static_cast<float>(static_cast<double>(i) / static_cast<double>(bins - 1));
  }
  // Not through gaussian(), which answers obs 0 and 1 from these tables.
  const double norm = 1.0 / (p.sigma * std::sqrt(2.0 * std::numbers::pi));
  for (std::size_t obs = 0; obs < 2; ++obs) {
    gauss_[obs] = {};
    for (std::size_t i = 0; i < bins; ++i) {
      const double dc = static_cast<double>(coverage_[i]) - static_cast<double>(obs);
      gauss_[obs][i] = static_cast<float>(norm * std::exp(-dc * dc / (2.0 * p.sigma * p.sigma)));
    }
  }
  geometry_ = g;
  return Status::kOk;
}

bool CoverageMap::gaussian(double obs, Bins& out) const {
  if (!std::isfinite(obs)) return false;
  obs = std::clamp(obs, 0.0, 1.0);
  if (obs == 0.0 || obs == 1.0) {
    out = gauss_[obs == 0.0 ? 0 : 1];
    return true;
  }
  const double sigma = params_.sigma;
  const double norm = 1.0 / (sigma * std::sqrt(2.0 * std::numbers::pi));
  out = {};
  for (std::size_t i = 0; i < static_cast<std::size_t>(bins_); ++i) {
    const double dc = static_cast<double>(coverage_[i]) - obs;
    out[i] = static_cast<float>(norm * std::exp(-dc * dc / (2.0 * sigma * sigma)));
  }
  return true;
}

float CoverageMap::uniform_weight(double d) const {
  return static_cast<float>(std::min(params_.uniform_max, params_.uniform_base + params_.uniform_per_m * d));
}

float CoverageMap::update(const float* cell, const Bins& gauss, float u, float* out) const {
  Lanes post;
  float h = 0.0f;
  const bool updated = with_lanes(lanes_, [&](auto n) { return posterior<n>(cell, gauss, active_, u, &post, h); });
  if (!updated) {
    post = {};
    std::copy_n(cell, bins_, post.begin());
    h = -lane_sum<kLanes>(x_log_x<kLanes>(load<kLanes>(post.data())));
  }
  std::copy_n(post.begin(), bins_, out);
  // Rounding must not make a cell look more uncertain than an unobserved one.
  return std::clamp(h, 0.0f, static_cast<float>(max_entropy_));
}

void CoverageMap::observe_at(CellIndex c, const Bins& gauss, double d) {
  if (!geometry_.contains(c) || !usable_distance(d)) return;
  const std::size_t i = index(c);
  float* cell = probs_.data() + i * static_cast<std::size_t>(bins_);
  entropy_[i] = update(cell, gauss, uniform_weight(d), cell);
  if (observed_[i] != UINT8_MAX) ++observed_[i];
  tile_revision_[static_cast<std::size_t>(c.y >> kTileShift) * static_cast<std::size_t>(tiles_x_) +
                 static_cast<std::size_t>(c.x >> kTileShift)] = revision_;
}

bool CoverageMap::unchanged_since(std::uint32_t revision, CellIndex lo, CellIndex hi) const {
  if (revision_ == kMaxRevision || tiles_x_ == 0) return false;
  if (revision >= revision_) return true;
  const int x0 = std::max(lo.x, 0) >> kTileShift, x1 = std::min(hi.x, geometry_.width - 1) >> kTileShift;
  const int y0 = std::max(lo.y, 0) >> kTileShift, y1 = std::min(hi.y, geometry_.height - 1) >> kTileShift;
  for (int ty = y0; ty <= y1; ++ty) {
    const std::uint32_t* row = tile_revision_.data() + static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_);
    for (int tx = x0; tx <= x1; ++tx) {
      if (row[tx] > revision) return false;
    }
  }
  return true;
}

void CoverageMap::observe(CellIndex c, double observed_coverage, double distance_m) {
  next_revision();
  Bins gauss;
  if (gaussian(observed_coverage, gauss)) observe_at(c, gauss, distance_m);
}

double CoverageMap::entropy_after(CellIndex c, double observed_coverage, double d) const {
  Bins gauss;
  if (!geometry_.contains(c) || !usable_distance(d) || !gaussian(observed_coverage, gauss)) return entropy(c);
  Bins scratch;
  return update(probs_.data() + index(c) * static_cast<std::size_t>(bins_), gauss, uniform_weight(d), scratch.data());
}

void CoverageMap::integrate(const hal::LaserScan& scan, const Pose2& robot_pose, const BeamModelParams& beams) {
  next_revision();
  const Pose2 sensor = compose(robot_pose, beams.laser_mount);
  const auto d = [&](CellIndex c) { return distance(geometry_, c, sensor.x, sensor.y); };
  last_counts_ = for_each_beam_cell(
      scan, robot_pose, geometry_, beams, [&](CellIndex c) { observe_at(c, gauss_[0], d(c)); },
      [&](CellIndex c, double, double) { observe_at(c, gauss_[1], d(c)); });
}

double CoverageMap::entropy(CellIndex c) const {
  return geometry_.contains(c) ? static_cast<double>(entropy_[index(c)]) : max_entropy_;
}

void CoverageMap::entropies_after(const float* cell, float u, float& passed, float& endpoint) const {
  const bool both = with_lanes(lanes_, [&](auto n) {
    return both_entropies<n>(cell, gauss_[0], gauss_[1], active_, u, passed, endpoint);
  });
  if (both) {
    // update()'s clamp: rounding must not make a cell look more uncertain than an unobserved one.
    const float h_max = static_cast<float>(max_entropy_);
    passed = std::clamp(passed, 0.0f, h_max);
    endpoint = std::clamp(endpoint, 0.0f, h_max);
  } else {
    Bins scratch;
    passed = update(cell, gauss_[0], u, scratch.data());
    endpoint = update(cell, gauss_[1], u, scratch.data());
  }
}

CoverageMap::BeamOutlook CoverageMap::outlook(CellIndex c, double d) const {
  if (!geometry_.contains(c) || !usable_distance(d)) {
    const double h = entropy(c);
    return {h, ml_coverage(c), h, h};
  }
  const std::size_t i = index(c);
  const float* cell = probs_.data() + i * static_cast<std::size_t>(bins_);
  const float u = uniform_weight(d);
  float passed = 0.0f, endpoint = 0.0f;
  if (observed_[i] == 0) {
    // The initial histogram (no update ever touched it): the most likely coverage is bin 0's.
    const auto bits = std::bit_cast<std::uint32_t>(u);
    UniformOutlook& e = uniform_outlook_[(bits * 0x9E3779B1u) >> (32 - 14)];
    static_assert(kUniformOutlooks == std::size_t{1} << 14, "the hash keeps 14 bits");
    if (e.u_bits != bits) {
      entropies_after(cell, u, passed, endpoint);
      e = {bits, passed, endpoint};
    }
    // Its entropy is the initial one, init()'s fill value (only an update writes entropy_).
    return {static_cast<double>(static_cast<float>(max_entropy_)), 0.0, e.passed, e.endpoint};
  }
  entropies_after(cell, u, passed, endpoint);
  return {entropy_[i], ml_coverage(c), passed, endpoint};
}

float CoverageMap::entropy_after_at(const float* cell, const Bins& gauss, float u) const {
  float h = 0.0f;
  if (!with_lanes(lanes_, [&](auto n) { return posterior<n>(cell, gauss, active_, u, nullptr, h); })) {
    Bins scratch;
    return update(cell, gauss, u, scratch.data());
  }
  // update()'s clamp, so the value is entropies_after()'s.
  return std::clamp(h, 0.0f, static_cast<float>(max_entropy_));
}

CoverageMap::BeamOutlook CoverageMap::beam_outlook(CellIndex c, double d) const {
  if (!geometry_.contains(c) || !usable_distance(d) || observed_[index(c)] == 0) return outlook(c, d);
  const std::size_t i = index(c);
  const float* cell = probs_.data() + i * static_cast<std::size_t>(bins_);
  const float u = uniform_weight(d);
  const double ml = ml_coverage(c);
  const double h = entropy_[i];
  return {h, ml, ml < 1.0 ? entropy_after_at(cell, gauss_[0], u) : h, ml > 0.0 ? entropy_after_at(cell, gauss_[1], u) : h};
}

float CoverageMap::mean_of(const float* cell) const {
  return with_lanes(lanes_, [&](auto n) { return expected_coverage<n>(cell, coverage_); });
}

double CoverageMap::mean_coverage(CellIndex c) const {
  if (!geometry_.contains(c)) return 0.5;
  return mean_of(probs_.data() + index(c) * static_cast<std::size_t>(bins_));
}

double CoverageMap::ml_coverage(CellIndex c) const {
  if (!geometry_.contains(c)) return 0.0;
  const float* cell = probs_.data() + index(c) * static_cast<std::size_t>(bins_);
  // The first largest bin; the running maximum in a register instead of a reload of cell[best].
  int best = 0;
  float best_p = cell[0];
  for (int i = 1; i < bins_; ++i) {
    const float v = cell[i];
    best = v > best_p ? i : best;
    best_p = v > best_p ? v : best_p;
  }
  return static_cast<double>(best) / (bins_ - 1);
}

std::uint8_t CoverageMap::observations(CellIndex c) const {
  return geometry_.contains(c) ? observed_[index(c)] : std::uint8_t{0};
}

std::span<const float> CoverageMap::histogram(CellIndex c) const {
  if (!geometry_.contains(c)) return {};
  return probs_.subspan(index(c) * static_cast<std::size_t>(bins_), static_cast<std::size_t>(bins_));
}

void CoverageMap::read_row(int y, int x0, int n, std::uint8_t* observations, float* entropy, float* mean) const {
  if (n <= 0 || y < 0 || y >= geometry_.height || x0 < 0 || x0 + n > geometry_.width) return;
  const std::size_t first = index({x0, y});
  const std::uint8_t* obs = observed_.data() + first;
  const float* h = entropy_.data() + first;
  std::copy_n(obs, n, observations);
  std::copy_n(h, n, entropy);
  const auto bins = static_cast<std::size_t>(bins_);
  const float* cell = probs_.data() + first * bins;
  with_lanes(lanes_, [&](auto lanes) {
    for (int k = 0; k < n; ++k, cell += bins) {
      if (obs[k] != 0) mean[k] = expected_coverage<lanes>(cell, coverage_);
    }
    return 0;
  });
}

std::size_t CoverageMap::cells_above_entropy(double threshold) const {
  return static_cast<std::size_t>(
      std::count_if(entropy_.begin(), entropy_.end(), [&](float h) { return static_cast<double>(h) > threshold; }));
}

}  // namespace core
