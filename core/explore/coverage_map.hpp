#pragma once
// Coverage map (thesis 3.2-3.4): per cell a histogram over how much of the cell is covered by an
// obstacle, c_i = i / (bins - 1), so that the uncertainty of a cell is its entropy and the
// exploration can value a viewpoint by the entropy a scan there is expected to remove.
//
// Sensor model (thesis eq. 3.11-3.12), as interpreted here: a beam that passes through a cell
// observed coverage 0 for it, the cell holding a beam's endpoint observed coverage 1. For a cell
// at distance d (m, from the sensor to the cell centre) the likelihood of bin i is
//   p(obs | c_i) = (1 - u(d)) * N(c_i; obs, sigma^2) + u(d),   u(d) = min(u_max, u_base + u_per_m * d)
// i.e. a Gaussian density around the observed coverage mixed with the uniform density on [0, 1]:
// far cells are less sure to be the ones the beam really crossed. Only ratios between bins
// matter, since the posterior is renormalised. Every bin is then held at a floor so that a long
// run of agreeing observations cannot make a contradicting one powerless.
//
// Beams are split into crossed and endpoint cells by for_each_beam_cell (core/map/beam_model.hpp),
// so max-range, NaN and invalid beams are treated as in every other map: a max-range beam (or one
// cut at usable_range) gives only 'passed' updates, up to its clearing limit, and no endpoint.
//
// Storage is carved once at init: bins floats per cell (contiguous), plus a cached entropy and a
// saturating observation count per cell, so entropy() and observations() are O(1): 4 bins + 5
// bytes per cell, 31 MB for 800 x 800 cells at 11 bins; and 4 bytes per 16 x 16 cells of change
// tracking (40 KB there).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/grid/grid_geometry.hpp"
#include "core/map/beam_model.hpp"
#include "core/math/pose2.hpp"
#include "core/memory/arena.hpp"
#include "core/status.hpp"
#include "hal/laser.hpp"

namespace core {

struct CoverageParams {
  int bins = 11;               // 2 .. config::kMaxCoverageBins
  double sigma = 0.1;          // std dev of the Gaussian around the observed coverage
  double uniform_base = 0.05;  // u(d) = min(uniform_max, uniform_base + uniform_per_m * d)
  double uniform_per_m = 0.02;
  double uniform_max = 0.5;
};

// Binary entropy of an occupancy probability in nats (thesis eq. 3.21); 0 at p = 0 or 1.
double occupancy_entropy(double p);

class CoverageMap {
 public:
  CoverageMap();

  // kInvalidArgument for parameters out of range or an empty geometry, kCapacityExceeded for a
  // grid larger than config::kMaxExploreCells or an arena that cannot hold it. On failure the map
  // stays empty: every query answers "unobserved".
  Status init(Arena& arena, const GridGeometry& geometry, const CoverageParams& params);

  // One scan taken at `robot_pose`; beams used / skipped are in last_counts().
  void integrate(const hal::LaserScan& scan, const Pose2& robot_pose, const BeamModelParams& beams);

  // One Bayesian update of one cell. Cells outside the grid, and non-finite or negative
  // arguments, are ignored; an observed coverage outside [0, 1] is clamped into it.
  void observe(CellIndex c, double observed_coverage, double distance_m);

  // The entropy `c` would have after that observation; the map is not changed. Outside the grid
  // (or for an ignored observation) the cell's current entropy.
  double entropy_after(CellIndex c, double observed_coverage, double distance_m) const;

  // What a beam can do to `c` at `distance_m`, all from one read of the cell: what
  // expected_information_gain needs per cell walked. Outside the grid, an unobserved cell that a
  // beam cannot change.
  struct BeamOutlook {
    double entropy = 0.0;
    double ml_coverage = 0.0;       // the probability that the beam ends in the cell: the
                                    // maximum-likelihood map's coverage (0 when unobserved, so a
                                    // simulated beam crosses unknown space, as in thesis 3.4)
    double entropy_passed = 0.0;    // entropy_after(c, 0, distance_m)
    double entropy_endpoint = 0.0;  // entropy_after(c, 1, distance_m)
  };
  // A cell never observed holds the initial uniform histogram, so its outlook depends on the
  // distance only (through the uniform weight u(d), a float): those are memoised by u's bits in
  // a direct-mapped table carved at init (the bits of computing them; a miss computes). The
  // viewpoints are planning-cell centres, so the distances to the cells repeat from viewpoint to
  // viewpoint: on the 40 m benchmark map 97 % of the unobserved cells walked hit the table. The
  // table is a memo, so outlook() stays const (single-threaded callers only).
  BeamOutlook outlook(CellIndex c, double distance_m) const;
  // outlook() as a walking beam uses it (expected_information_gain): the beam ends in the cell
  // with probability ml_coverage and passes it otherwise, so for an observed cell the entropy
  // after an endpoint is taken only when ml_coverage > 0, the one after a pass only when
  // ml_coverage < 1 (after which the beam stops); the other is the cell's entropy, a gain of 0
  // that the walk multiplies by 0. Most cells a beam walks are believed free or occupied: one
  // trial update instead of two.
  BeamOutlook beam_outlook(CellIndex c, double distance_m) const;

  // A hint that outlook(c, ...) follows soon, for a cell inside the grid: starts loading what it
  // reads (a gain evaluation walks rays across rows, so nearly every histogram it reads is a
  // cache miss). Changes nothing. Forced inline: GCC 12 at -O2 finds a function made of
  // prefetches alone free of side effects and deletes the calls.
  [[gnu::always_inline]] void prefetch(CellIndex c) const {
    const std::size_t i = index(c);
    const float* cell = probs_.data() + i * static_cast<std::size_t>(bins_);
    __builtin_prefetch(observed_.data() + i);
    __builtin_prefetch(cell);
    __builtin_prefetch(cell + (bins_ - 1));
  }

  // Queries outside the grid answer as for a cell never observed.
  double entropy(CellIndex c) const;        // nats, cached
  double mean_coverage(CellIndex c) const;  // expected coverage; 0.5 when unobserved
  double ml_coverage(CellIndex c) const;    // coverage of the most likely bin; ties -> lowest bin
  std::uint8_t observations(CellIndex c) const;  // saturates at 255; 0 = never observed
  std::span<const float> histogram(CellIndex c) const;  // empty outside the grid
  // log(bins), rounded as the cached entropies are: entropy(c) == max_entropy() exactly for a
  // cell never observed.
  double max_entropy() const { return max_entropy_; }

  std::size_t cells_above_entropy(double threshold) const;

  // Bulk read for the planner's snapshot: for the cells x0 .. x0 + n - 1 of row y (inside the
  // grid), the observation count, the cached entropy and, for observed cells only, the mean
  // coverage (mean_coverage() as a float; the value for an unobserved cell is left unwritten).
  // The same values as the per-cell queries, without a call and a bounds check per value.
  void read_row(int y, int x0, int n, std::uint8_t* observations, float* entropy, float* mean) const;

  // Change tracking for callers that keep what they computed from the map (the explorer's gain
  // cache): every integrate() and observe() call is one revision, and each tile of 16 x 16 cells
  // (kTileShift) remembers the last revision that updated one of its cells.
  std::uint32_t revision() const { return revision_; }
  // True when no cell of the box lo .. hi (inclusive, clamped to the grid) was updated after
  // `revision`. Tile-grained, so a true answer is exact and a false one may be a neighbour's
  // update. Always false once the revision counter has saturated (years of scans).
  bool unchanged_since(std::uint32_t revision, CellIndex lo, CellIndex hi) const;
  // The same for the one cell `c`, inside the grid: a test per cell a ray walks.
  bool unchanged_since(std::uint32_t revision, CellIndex c) const {
    if (revision_ == kMaxRevision || tile_revision_.empty()) return false;
    return tile_revision_[static_cast<std::size_t>(c.y >> kTileShift) * static_cast<std::size_t>(tiles_x_) +
                          static_cast<std::size_t>(c.x >> kTileShift)] <= revision;
  }
  static constexpr int kTileShift = 4;  // 16 x 16 cells: 0.8 m at 5 cm
  static constexpr std::uint32_t kMaxRevision = 0xFFFFFFFFu;

  const GridGeometry& geometry() const { return geometry_; }
  int bins() const { return bins_; }
  const BeamCounts& last_counts() const { return last_counts_; }

  // Keeps every bin from dying: contradicting evidence can always move the histogram.
  static constexpr float kBinFloor = 1e-6f;

 private:
  using Bins = std::array<float, config::kMaxCoverageBins>;

  std::size_t index(CellIndex c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(c.x);
  }
  // Gaussian density N(c_i; obs, sigma^2) of every bin; false for an observation to be ignored.
  bool gaussian(double observed_coverage, Bins& out) const;
  float uniform_weight(double distance_m) const;
  // Posterior of `cell` (read a full Bins wide) under the likelihood (1 - u) * gauss + u,
  // floored and normalised, into `out` (bins_ values; may be `cell`); returns its entropy.
  float update(const float* cell, const Bins& gauss, float u, float* out) const;
  float mean_of(const float* cell) const;  // reads a full Bins width
  void observe_at(CellIndex c, const Bins& gauss, double distance_m);
  void next_revision() {
    if (revision_ != kMaxRevision) ++revision_;
  }

  GridGeometry geometry_{};
  CoverageParams params_{};
  int bins_ = CoverageParams{}.bins;
  std::size_t lanes_ = config::kMaxCoverageBins;  // bins_ rounded up to a multiple of 4
  double max_entropy_ = 0.0;
  // cells * bins_, then kMaxCoverageBins floats of slack: any cell can be read a full Bins wide
  // (the lanes past bins_ are multiplied by a zero likelihood or coverage), so the update runs
  // in fixed-width loops the compiler vectorises.
  std::span<float> probs_{};
  std::span<float> entropy_{};          // cells
  std::span<std::uint8_t> observed_{};  // cells
  std::span<std::uint32_t> tile_revision_{};  // tiles_x_ * tiles_y_: the last revision that updated the tile
  int tiles_x_ = 0;
  int tiles_y_ = 0;
  std::uint32_t revision_ = 0;
  // outlook() of an unobserved cell by the bits of u(d); u_bits = kNoEntry when empty.
  struct UniformOutlook {
    std::uint32_t u_bits;
    float passed;
    float endpoint;
  };
  static constexpr std::uint32_t kNoEntry = 0xFFFFFFFFu;  // a NaN: never the bits of a weight
  static constexpr std::size_t kUniformOutlooks = std::size_t{1} << 14;  // 192 KiB
  std::span<UniformOutlook> uniform_outlook_{};
  // outlook()'s two entropies of a cell inside the grid at uniform weight u.
  void entropies_after(const float* cell, float u, float& passed, float& endpoint) const;
  // One of them (gauss_[0] or gauss_[1]), with the same bits.
  float entropy_after_at(const float* cell, const Bins& gauss, float u) const;
  // Gaussian density of each bin for the two observations a laser makes (coverage 0 and 1), so
  // the per-cell update of integrate() needs no exp. Lanes past bins_ are 0 in all three.
  Bins gauss_[2]{};
  Bins active_{};    // 1 for a lane that is a bin
  Bins coverage_{};  // c_i
  BeamCounts last_counts_{};
};

}  // namespace core
