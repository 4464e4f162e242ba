#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/explore/coverage_map.hpp"
#include "firmware/alloc/alloc_counter.hpp"

namespace {
// 6.4 m square centred on the origin, 10 cm cells; the sensor sits in cell (32, 32).
constexpr core::GridGeometry kGrid{-3.2, -3.2, 0.1, 64, 64};

struct Fixture {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{4} << 20);
  core::Arena arena{buffer};
  core::CoverageMap map;
  explicit Fixture(int bins = 3, core::GridGeometry g = kGrid) {
    core::CoverageParams p;
    p.bins = bins;
    REQUIRE(map.init(arena, g, p) == core::Status::kOk);
  }
};

double entropy_of(std::span<const float> h) {
  double s = 0.0;
  for (float p : h) s -= static_cast<double>(p) * std::log(static_cast<double>(p));
  return s;
}

// The update as the header states it, in double precision and without any of the map's tricks.
std::vector<double> reference_update(std::vector<double> prior, double obs, double d, const core::CoverageParams& p) {
  const double u = std::min(p.uniform_max, p.uniform_base + p.uniform_per_m * d);
  const auto n = prior.size();
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double c = static_cast<double>(i) / static_cast<double>(n - 1);
    const double gauss = std::exp(-(c - obs) * (c - obs) / (2 * p.sigma * p.sigma)) / (p.sigma * std::sqrt(2 * std::numbers::pi));
    prior[i] *= (1 - u) * gauss + u;
    sum += prior[i];
  }
  double total = 0.0;
  for (double& v : prior) total += (v = std::max(v / sum, 1e-6));
  for (double& v : prior) v /= total;
  return prior;
}

double reference_entropy(const std::vector<double>& h) {
  double s = 0.0;
  for (double v : h) s -= v * std::log(v);
  return s;
}
}  // namespace

TEST_CASE("an unobserved cell has the uniform prior and entropy log(bins)", "[coverage]") {
  Fixture f(11);
  const core::CellIndex c{10, 20};
  REQUIRE(f.map.bins() == 11);
  const auto h = f.map.histogram(c);
  REQUIRE(h.size() == 11);
  for (float p : h) CHECK(p == Approx(1.0 / 11.0));
  CHECK(f.map.max_entropy() == Approx(std::log(11.0)));
  CHECK(f.map.entropy(c) == f.map.max_entropy());
  CHECK(f.map.mean_coverage(c) == Approx(0.5));
  CHECK(f.map.ml_coverage(c) == 0.0);  // all bins tie: the lowest wins
  CHECK(f.map.observations(c) == 0);
  CHECK(f.map.cells_above_entropy(f.map.max_entropy() - 1e-3) == 64u * 64u);
}

TEST_CASE("one 'passed' observation at the sensor moves mass to bin 0 (hand-computed, 3 bins)", "[coverage]") {
  // bins c = 0, 0.5, 1; sigma = 0.1; d = 0 so u = 0.05.
  //   N(c; 0, 0.01) = exp(-c^2 / 0.02) / (0.1 sqrt(2 pi)) = 3.989423, 3.989423 e^-12.5 = 1.4867e-5, ~7.7e-22
  //   L = 0.95 N + 0.05                                  = 3.839952, 0.050014, 0.050000
  //   posterior = L / 3.939966                           = 0.974615, 0.012694, 0.012690
  //   H = -sum p ln p = 0.135908;  mean = 0.5 * 0.012694 + 0.012690 = 0.019037
  Fixture f;
  const core::CellIndex c{5, 5};
  CHECK(f.map.entropy_after(c, 0.0, 0.0) == Approx(0.135908).epsilon(1e-5));
  CHECK(f.map.observations(c) == 0);  // entropy_after changed nothing
  f.map.observe(c, 0.0, 0.0);
  const auto h = f.map.histogram(c);
  REQUIRE(h.size() == 3);
  CHECK(h[0] == Approx(0.974615).epsilon(1e-5));
  CHECK(h[1] == Approx(0.012694).epsilon(1e-4));
  CHECK(h[2] == Approx(0.012690).epsilon(1e-4));
  CHECK(f.map.entropy(c) == Approx(0.135908).epsilon(1e-5));
  CHECK(f.map.entropy(c) == Approx(entropy_of(h)).epsilon(1e-5));
  CHECK(f.map.mean_coverage(c) == Approx(0.019037).epsilon(1e-4));
  CHECK(f.map.ml_coverage(c) == 0.0);
  CHECK(f.map.observations(c) == 1);
  // An endpoint is the mirror image.
  const core::CellIndex e{6, 5};
  f.map.observe(e, 1.0, 0.0);
  CHECK(f.map.histogram(e)[2] == Approx(0.974615).epsilon(1e-5));
  CHECK(f.map.ml_coverage(e) == 1.0);
  CHECK(f.map.mean_coverage(e) == Approx(1.0 - 0.019037).epsilon(1e-5));
}

TEST_CASE("every bin count follows the double-precision reference update", "[coverage]") {
  // 2..16 bins exercise every vector width of the implementation (4, 8, 12 and 16 lanes).
  const double observations[][2] = {{0.0, 0.3}, {0.0, 2.0}, {1.0, 4.0}, {0.3, 1.0}, {0.0, 30.0}, {1.0, 0.1}};
  for (const int bins : {2, 3, 4, 5, 8, 11, 12, 13, 16}) {
    Fixture f(bins);
    core::CoverageParams p;
    std::vector<double> ref(static_cast<std::size_t>(bins), 1.0 / bins);
    const core::CellIndex c{63, 63};  // the last cell: its histogram ends the storage
    for (const auto& o : observations) {
      CHECK(f.map.entropy_after(c, o[0], o[1]) == Approx(reference_entropy(reference_update(ref, o[0], o[1], p))).epsilon(1e-5));
      f.map.observe(c, o[0], o[1]);
      ref = reference_update(ref, o[0], o[1], p);
      const auto h = f.map.histogram(c);
      REQUIRE(h.size() == ref.size());
      double mean = 0.0;
      for (std::size_t i = 0; i < ref.size(); ++i) {
        CHECK(h[i] == Approx(ref[i]).epsilon(1e-4).margin(1e-9));
        mean += ref[i] * static_cast<double>(i) / (bins - 1);
      }
      CHECK(f.map.entropy(c) == Approx(reference_entropy(ref)).epsilon(1e-5));
      CHECK(f.map.mean_coverage(c) == Approx(mean).epsilon(1e-5));
    }
    CHECK(f.map.observations(c) == 6);
  }
}

TEST_CASE("outlook() is entropy, most likely coverage and both entropies after, in one call", "[coverage]") {
  Fixture f(11);
  const core::CellIndex c{20, 30};
  f.map.observe(c, 0.0, 1.0);
  f.map.observe(c, 1.0, 3.0);
  for (const double d : {0.0, 1.5, 40.0}) {
    const core::CoverageMap::BeamOutlook o = f.map.outlook(c, d);
    CHECK(o.entropy == f.map.entropy(c));
    CHECK(o.ml_coverage == f.map.ml_coverage(c));
    CHECK(o.entropy_passed == f.map.entropy_after(c, 0.0, d));
    CHECK(o.entropy_endpoint == f.map.entropy_after(c, 1.0, d));
  }
  const core::CoverageMap::BeamOutlook out = f.map.outlook({-1, 5}, 1.0);
  CHECK(out.entropy == f.map.max_entropy());
  CHECK(out.entropy_passed == f.map.max_entropy());
  CHECK(out.entropy_endpoint == f.map.max_entropy());
  CHECK(out.ml_coverage == 0.0);
}

TEST_CASE("an observation in between is a Gaussian around it", "[coverage]") {
  // obs = 0.5 at d = 0: L = 0.95 N + 0.05 with N = 1.4867e-5, 3.989423, 1.4867e-5, i.e. the
  // mirror of the case above with the peak in the middle bin: 0.012692, 0.974615, 0.012692.
  Fixture f;
  const core::CellIndex c{1, 1};
  f.map.observe(c, 0.5, 0.0);
  CHECK(f.map.histogram(c)[1] == Approx(0.974615).epsilon(1e-5));
  CHECK(f.map.mean_coverage(c) == Approx(0.5).epsilon(1e-5));
  CHECK(f.map.ml_coverage(c) == 0.5);
  f.map.observe(c, 7.0, 0.0);  // clamped to 1
  CHECK(f.map.ml_coverage(c) == 0.5);
  CHECK(f.map.histogram(c)[2] > f.map.histogram(c)[0]);
}

TEST_CASE("repeated observations drive the entropy down monotonically", "[coverage]") {
  Fixture f(11);
  const core::CellIndex c{40, 40};
  double last = f.map.entropy(c);
  for (int i = 0; i < 40; ++i) {
    f.map.observe(c, 0.0, 1.0);
    const double h = f.map.entropy(c);
    if (i < 5) CHECK(h < last - 1e-3);
    // From about 20 observations on every bin but 0 sits on the floor, and the entropy stays at
    // that fixed point (1.5e-4) up to float rounding.
    CHECK(h <= last + 1e-6);
    last = h;
  }
  CHECK(last < 1e-3);
  CHECK(f.map.observations(c) == 40);
  CHECK(f.map.mean_coverage(c) < 1e-3);
  for (int i = 0; i < 300; ++i) f.map.observe(c, 0.0, 1.0);
  CHECK(f.map.observations(c) == 255);
}

TEST_CASE("the uniform term grows with distance: a far observation teaches less", "[coverage]") {
  // d = 5 m: u = 0.05 + 0.02 * 5 = 0.15, L = 0.85 N + 0.15 = 3.541009, 0.150013, 0.150000,
  // posterior 0.921892, 0.039055, 0.039052, H = 0.328263 (near: 0.135908).
  Fixture f;
  const core::CellIndex c{3, 3};
  const double near = f.map.entropy_after(c, 0.0, 0.0);
  const double far = f.map.entropy_after(c, 0.0, 5.0);
  CHECK(far == Approx(0.328263).epsilon(1e-5));
  CHECK(near < far);
  CHECK(far < f.map.max_entropy());
  // u is capped at uniform_max = 0.5 (reached at 22.5 m).
  CHECK(f.map.entropy_after(c, 0.0, 50.0) == Approx(f.map.entropy_after(c, 0.0, 500.0)));
  CHECK(f.map.entropy_after(c, 0.0, 22.5) == Approx(f.map.entropy_after(c, 0.0, 500.0)));
  CHECK(f.map.entropy_after(c, 0.0, 10.0) < f.map.entropy_after(c, 0.0, 500.0));
}

TEST_CASE("the bin floor lets a contradicting observation move the histogram", "[coverage]") {
  // 200 'passed' at d = 0 push bins 1 and 2 down to the floor (1e-6); each endpoint then
  // multiplies bin 2 by L2/L0 = 3.84 / 0.05 = 77: after 3 bin 0 still leads (0.688 vs 0.312),
  // after 4 bin 2 does (0.028 vs 0.972). Without the floor bin 2 would be 77^-200 = 0 for good.
  Fixture f;
  const core::CellIndex c{7, 7};
  for (int i = 0; i < 200; ++i) f.map.observe(c, 0.0, 0.0);
  CHECK(f.map.histogram(c)[2] == Approx(1e-6).epsilon(1e-2));
  f.map.observe(c, 1.0, 0.0);
  CHECK(f.map.histogram(c)[2] == Approx(7.6793e-5).epsilon(1e-3));
  f.map.observe(c, 1.0, 0.0);
  f.map.observe(c, 1.0, 0.0);
  CHECK(f.map.ml_coverage(c) == 0.0);
  CHECK(f.map.histogram(c)[0] == Approx(0.688246).epsilon(1e-3));
  f.map.observe(c, 1.0, 0.0);
  CHECK(f.map.ml_coverage(c) == 1.0);
  CHECK(f.map.histogram(c)[2] == Approx(0.972056).epsilon(1e-4));
}

TEST_CASE("integrate: crossed cells toward 0, the endpoint toward 1, nothing from bad beams", "[coverage]") {
  Fixture f;
  hal::LaserScan s;
  s.beam_count = 5;
  s.angle_min = 0.0f;
  s.angle_increment = static_cast<float>(std::numbers::pi / 2);  // +x, +y, -x, -y, +x
  s.range_min = 0.1f;
  s.range_max = 10.0f;
  s.ranges = {2.0f, 10.0f, NAN, 1.0f, 0.05f};  // wall, max range, NaN, invalid, below range_min
  s.valid = {1, 1, 1, 0, 1};
  core::BeamModelParams beams;
  beams.max_clear_range = 1.0;
  const core::Pose2 pose{0.05, 0.05, 0.0};  // centre of cell (32, 32)
  const alloc_counter::Scope scope;
  f.map.integrate(s, pose, beams);
  CHECK(scope.allocations() == 0);
  CHECK(f.map.last_counts().beams_used == 2);
  CHECK(f.map.last_counts().beams_skipped == 3);
  const core::GridGeometry& g = f.map.geometry();

  // The wall beam: cells 32..51 passed, the endpoint (2.05, 0.05) is in cell 52.
  // Cell 42 is 1.0 m away: u = 0.07, posterior 0.964284, 0.017860, 0.017856.
  const core::CellIndex mid{42, 32};
  CHECK(f.map.observations(mid) == 1);
  CHECK(f.map.histogram(mid)[0] == Approx(0.964284).epsilon(1e-5));
  CHECK(f.map.ml_coverage(mid) == 0.0);
  for (int x = 33; x < 52; ++x) CHECK(f.map.mean_coverage({x, 32}) < 0.1);
  // Cell 52 is 2.0 m away: u = 0.09, posterior 0.023075, 0.023078, 0.953847.
  const core::CellIndex wall{52, 32};
  CHECK(g.cell_of(2.05, 0.05) == wall);
  CHECK(f.map.observations(wall) == 1);
  CHECK(f.map.histogram(wall)[2] == Approx(0.953847).epsilon(1e-5));
  CHECK(f.map.ml_coverage(wall) == 1.0);
  CHECK(f.map.observations({53, 32}) == 0);

  // The max-range beam clears 1 m along +y and marks no endpoint, not even at its far end.
  CHECK(f.map.mean_coverage(g.cell_of(0.05, 0.55)) < 0.1);
  CHECK(f.map.observations(g.cell_of(0.05, 1.05)) == 1);
  CHECK(f.map.ml_coverage(g.cell_of(0.05, 1.05)) == 0.0);
  CHECK(f.map.observations(g.cell_of(0.05, 1.25)) == 0);

  // NaN (-x), invalid (-y) and too-short beams touched nothing else: the sensor cell saw the
  // two used beams pass, and the only observed cells are on those two beams.
  CHECK(f.map.observations({32, 32}) == 2);
  CHECK(f.map.observations(g.cell_of(-0.45, 0.05)) == 0);
  CHECK(f.map.observations(g.cell_of(0.05, -0.45)) == 0);
  CHECK(f.map.cells_above_entropy(f.map.max_entropy() - 1e-3) == 64u * 64u - (21u + 10u));
}

TEST_CASE("queries outside the grid answer 'unobserved' and updates there are ignored", "[coverage]") {
  Fixture f;
  const core::CellIndex outside[] = {{-1, 0}, {0, -1}, {64, 0}, {0, 64}, {1 << 30, -(1 << 30)}};
  for (const core::CellIndex c : outside) {
    f.map.observe(c, 1.0, 1.0);
    CHECK(f.map.entropy(c) == f.map.max_entropy());
    CHECK(f.map.entropy_after(c, 0.0, 0.0) == f.map.max_entropy());
    CHECK(f.map.mean_coverage(c) == 0.5);
    CHECK(f.map.ml_coverage(c) == 0.0);
    CHECK(f.map.observations(c) == 0);
    CHECK(f.map.histogram(c).empty());
  }
  // Non-finite or negative arguments are ignored, too.
  const core::CellIndex c{2, 2};
  f.map.observe(c, NAN, 1.0);
  f.map.observe(c, 0.0, NAN);
  f.map.observe(c, 0.0, -1.0);
  f.map.observe(c, 0.0, INFINITY);
  CHECK(f.map.observations(c) == 0);
  CHECK(f.map.cells_above_entropy(f.map.max_entropy() - 1e-3) == 64u * 64u);

  // A map that was never initialised is empty but safe.
  core::CoverageMap empty;
  empty.observe({0, 0}, 0.0, 0.0);
  empty.integrate(hal::LaserScan{}, {}, {});
  CHECK(empty.entropy({0, 0}) == empty.max_entropy());
  CHECK(empty.max_entropy() == Approx(std::log(11.0)));
  CHECK(empty.cells_above_entropy(0.0) == 0);
}

TEST_CASE("init refuses a grid beyond kMaxExploreCells, bad parameters and a small arena", "[coverage]") {
  std::vector<std::byte> buffer(std::size_t{16} << 20);
  core::Arena arena{buffer};
  core::CoverageMap map;
  core::CoverageParams p;
  p.bins = 2;
  CHECK(map.init(arena, {0.0, 0.0, 0.05, 1025, 1024}, p) == core::Status::kCapacityExceeded);
  CHECK(map.geometry().width == 0);
  CHECK(map.init(arena, {0.0, 0.0, 0.05, 1024, 1024}, p) == core::Status::kOk);  // exactly the limit
  CHECK(map.geometry().width == 1024);
  for (const int bins : {1, 17}) {
    core::CoverageParams bad;
    bad.bins = bins;
    CHECK(map.init(arena, kGrid, bad) == core::Status::kInvalidArgument);
  }
  core::CoverageParams bad;
  bad.sigma = 0.0;
  CHECK(map.init(arena, kGrid, bad) == core::Status::kInvalidArgument);
  bad = {};
  bad.uniform_max = 1.5;
  CHECK(map.init(arena, kGrid, bad) == core::Status::kInvalidArgument);
  CHECK(map.init(arena, {0.0, 0.0, 0.0, 10, 10}, {}) == core::Status::kInvalidArgument);
  CHECK(map.init(arena, {0.0, 0.0, 0.1, 0, 10}, {}) == core::Status::kInvalidArgument);
  // 11 bins of 1024 x 1024 cells need 44 MiB; the arena has 3 MiB left.
  CHECK(map.init(arena, {0.0, 0.0, 0.05, 1024, 1024}, {}) == core::Status::kCapacityExceeded);
  CHECK(map.entropy({0, 0}) == map.max_entropy());
}

TEST_CASE("occupancy entropy is the binary entropy in nats", "[coverage]") {
  CHECK(core::occupancy_entropy(0.5) == Approx(std::log(2.0)));
  CHECK(core::occupancy_entropy(0.25) == Approx(0.5623351446));  // -(.25 ln .25 + .75 ln .75)
  CHECK(core::occupancy_entropy(0.0) == 0.0);
  CHECK(core::occupancy_entropy(1.0) == 0.0);
  CHECK(core::occupancy_entropy(NAN) == 0.0);
}

TEST_CASE("with the default model a cell seen once stays above the 1-nat threshold, three times below",
          "[coverage]") {
  // What scan counting with n = 1 leaves (thesis table 3.1) can only show as high-entropy cells if
  // one observation does not already bring a cell below the exploration threshold (1.0 nats,
  // ExploreParams::entropy_threshold). docs/exploration.md quotes these values.
  core::GridGeometry g{0.0, 0.0, 0.05, 8, 8};
  for (const double d : {0.5, 2.0, 5.0, 10.0, 20.0}) {
    for (const double obs : {0.0, 1.0}) {
      INFO("distance " << d << " coverage " << obs);
      Fixture f(11, g);
      f.map.observe({1, 1}, obs, d);
      CHECK(f.map.entropy({1, 1}) > 1.2);
      f.map.observe({1, 1}, obs, d);
      if (d <= 10.0) CHECK(f.map.entropy({1, 1}) < 1.0);  // twice is enough up to about 13 m
      f.map.observe({1, 1}, obs, d);
      CHECK(f.map.entropy({1, 1}) < 1.0);
    }
  }
}

namespace {
// The update and its entropy as the map computed them before its kernels were written in vectors
// (a loop over the lanes, lanes past the bins multiplied by 0): the vector kernels must give these
// bits, so that decisions do not change.
struct LaneReference {
  using Lanes = std::array<float, core::config::kMaxCoverageBins>;
  int bins;
  Lanes active{}, gauss0{}, gauss1{};
  float h_max;
  core::CoverageParams p;

  explicit LaneReference(const core::CoverageParams& params)
      : bins(params.bins), h_max(static_cast<float>(std::log(params.bins))), p(params) {
    const double norm = 1.0 / (p.sigma * std::sqrt(2.0 * std::numbers::pi));
    for (int i = 0; i < bins; ++i) {
      active[static_cast<std::size_t>(i)] = 1.0f;
      const float c = static_cast<float>(static_cast<double>(i) / static_cast<double>(bins - 1));
      for (const int obs : {0, 1}) {
        const double dc = static_cast<double>(c) - obs;
        (obs == 0 ? gauss0 : gauss1)[static_cast<std::size_t>(i)] =
            static_cast<float>(norm * std::exp(-dc * dc / (2.0 * p.sigma * p.sigma)));
      }
    }
  }

  static float lane_sum(const Lanes& x, std::size_t n) {
    std::array<float, 4> s{};
    for (std::size_t j = 0; j < n; j += 4) {
      for (std::size_t k = 0; k < 4; ++k) s[k] += x[j + k];
    }
    return (s[0] + s[2]) + (s[1] + s[3]);
  }

  static float x_log_x(float x) {
    const auto bits = std::bit_cast<std::uint32_t>(x);
    const std::uint32_t offset = bits - 0x3F3504F3u;
    const float e = static_cast<float>(static_cast<std::int32_t>(offset) >> 23);
    const float f = std::bit_cast<float>(bits - (offset & 0xFF800000u)) - 1.0f;
    const float z = f * f;
    const float p01 = 3.3333331174e-1f - 2.4999993993e-1f * f;
    const float p23 = 2.0000714765e-1f - 1.6668057665e-1f * f;
    const float p45 = 1.4249322787e-1f - 1.2420140846e-1f * f;
    const float p67 = 1.1676998740e-1f - 1.1514610310e-1f * f;
    const float z2 = z * z;
    const float poly = (p01 + p23 * z) + z2 * ((p45 + p67 * z) + z2 * 7.0376836292e-2f);
    const float ln = f + (poly * f * z - 0.5f * z - 2.12194440e-4f * e) + 0.693359375f * e;
    return x * ln;
  }

  // The clamped entropy after observing coverage 0 or 1 at distance d; `post` gets the posterior.
  float update(const Lanes& prior, int obs, double d, Lanes& post) const {
    const std::size_t n = (static_cast<std::size_t>(bins) + 3) / 4 * 4;
    const Lanes& gauss = obs == 0 ? gauss0 : gauss1;
    const auto u = static_cast<float>(std::min(p.uniform_max, p.uniform_base + p.uniform_per_m * d));
    const float w = 1.0f - u;
    Lanes q{};
    for (std::size_t i = 0; i < n; ++i) q[i] = prior[i] * (w * gauss[i] + u * active[i]);
    const float inv_sum = 1.0f / lane_sum(q, n);
    for (std::size_t i = 0; i < n; ++i) q[i] = std::max(q[i] * inv_sum, core::CoverageMap::kBinFloor * active[i]);
    const float total = lane_sum(q, n);
    const float inv_total = 1.0f / total;
    Lanes xl{};
    for (std::size_t i = 0; i < n; ++i) xl[i] = x_log_x(q[i]);
    const float h = (total - 1.0f) - inv_total * lane_sum(xl, n);
    post = {};
    for (std::size_t i = 0; i < static_cast<std::size_t>(bins); ++i) post[i] = q[i] * inv_total;
    return std::clamp(h, 0.0f, h_max);
  }
};
}  // namespace

TEST_CASE("the vector kernels give the bits of a loop over the lanes, at every bin count", "[coverage]") {
  // 2 .. 16 bins: 4, 8, 12 and 16 lanes, with the lanes past the bins read from the next cell.
  for (int bins = 2; bins <= core::config::kMaxCoverageBins; ++bins) {
    INFO("bins " << bins);
    Fixture f(bins);
    core::CoverageParams params;
    params.bins = bins;
    const LaneReference ref(params);
    std::mt19937 rng(static_cast<unsigned>(bins));
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int cell = 0; cell < 40; ++cell) {
      const core::CellIndex c{cell % 8, cell / 8};
      LaneReference::Lanes h{};
      for (int i = 0; i < bins; ++i) h[static_cast<std::size_t>(i)] = 1.0f / static_cast<float>(bins);
      const int times = cell % 7;  // 0: the initial histogram, memoised by outlook()
      for (int k = 0; k < times; ++k) {
        const int obs = uni(rng) < 0.3 ? 1 : 0;
        const double d = 10.0 * uni(rng);
        LaneReference::Lanes post;
        const float expected_h = ref.update(h, obs, d, post);
        f.map.observe(c, obs, d);
        h = post;
        CHECK(static_cast<float>(f.map.entropy(c)) == expected_h);
        const std::span<const float> got = f.map.histogram(c);
        CHECK(std::equal(got.begin(), got.end(), h.begin()));
      }
      for (const double d : {0.0, 0.3, 2.71, 7.9, 30.0}) {
        LaneReference::Lanes scratch;
        const core::CoverageMap::BeamOutlook o = f.map.outlook(c, d);
        CHECK(static_cast<float>(o.entropy_passed) == ref.update(h, 0, d, scratch));
        CHECK(static_cast<float>(o.entropy_endpoint) == ref.update(h, 1, d, scratch));
      }
    }
  }
}

TEST_CASE("change tracking: a revision per update call, and a box unchanged until one of its cells is updated",
          "[coverage]") {
  Fixture f(11);
  const std::uint32_t r0 = f.map.revision();
  CHECK(f.map.unchanged_since(r0, {0, 0}, {63, 63}));
  f.map.observe({40, 10}, 0.0, 1.0);
  const std::uint32_t r1 = f.map.revision();
  CHECK(r1 == r0 + 1);
  CHECK_FALSE(f.map.unchanged_since(r0, {0, 0}, {63, 63}));
  CHECK_FALSE(f.map.unchanged_since(r0, {40, 10}, {40, 10}));
  CHECK_FALSE(f.map.unchanged_since(r0, core::CellIndex{40, 10}));
  CHECK(f.map.unchanged_since(r1, {0, 0}, {63, 63}));
  CHECK(f.map.unchanged_since(r1, core::CellIndex{40, 10}));
  // Far from the update (another tile): unchanged since before it.
  CHECK(f.map.unchanged_since(r0, {0, 32}, {20, 63}));
  CHECK(f.map.unchanged_since(r0, core::CellIndex{5, 50}));
  // A box reaching past the grid is clamped to it.
  CHECK(f.map.unchanged_since(r0, {-100, 40}, {1000, 1000}));
  CHECK_FALSE(f.map.unchanged_since(r0, {-100, -100}, {1000, 1000}));
  // An ignored observation (outside the grid) still counts as a call: a conservative answer.
  f.map.observe({-1, 3}, 0.0, 1.0);
  CHECK(f.map.revision() == r1 + 1);
  CHECK(f.map.unchanged_since(r1, {0, 0}, {63, 63}));
  // A scan is one revision, however many cells it updates.
  hal::LaserScan scan{};
  scan.angle_min = 0.0f;
  scan.angle_increment = 0.01f;
  scan.range_max = 10.0f;
  scan.beam_count = 3;
  for (std::size_t i = 0; i < 3; ++i) {
    scan.ranges[i] = 1.0f;
    scan.valid[i] = 1;
  }
  const std::uint32_t r2 = f.map.revision();
  f.map.integrate(scan, core::Pose2{}, core::BeamModelParams{});
  CHECK(f.map.revision() == r2 + 1);
  CHECK_FALSE(f.map.unchanged_since(r2, core::CellIndex{32, 32}));  // the sensor's cell, passed
}
