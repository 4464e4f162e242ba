#include "core/explore/information_gain.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/grid/ray_trace.hpp"

namespace core {
namespace {
constexpr double kMinSurvival = 1e-4;

// Cells are walked in chunks: the traversal first lists a chunk's cells, then the outlooks are
// taken in the same order, each a few cells after the hardware was asked to fetch that cell
// (CoverageMap::prefetch). Across rows every histogram is a cache miss; the arithmetic and the
// order of every operation are those of a cell-by-cell walk.
constexpr int kChunk = 64;
constexpr int kPrefetchAhead = 8;

double ray_gain(const CoverageMap& map, double x, double y, double x1, double y1) {
  const GridGeometry& g = map.geometry();
  double survival = 1.0;  // P(the beam reaches the current cell)
  double passed = 0.0;    // gain of passing every cell walked so far
  double expected = 0.0;
  // The chunk's cells, then copies of its last one, so that the prefetch ahead needs no test.
  CellIndex chunk[kChunk + kPrefetchAhead];
  int n = 0;
  // Takes the outlooks of chunk[0 .. n); false once the beam is unlikely to get further.
  const auto walk = [&]() {
    for (int k = n; k < n + kPrefetchAhead; ++k) chunk[k] = chunk[n - 1];
    for (int k = 0; k < kPrefetchAhead; ++k) map.prefetch(chunk[k]);
    for (int k = 0; k < n; ++k) {
      map.prefetch(chunk[k + kPrefetchAhead]);
      const CellIndex c = chunk[k];
      const double dx = g.cell_center_x(c.x) - x;
      const double dy = g.cell_center_y(c.y) - y;
      const CoverageMap::BeamOutlook o = map.outlook(c, std::sqrt(dx * dx + dy * dy));
      expected += survival * o.ml_coverage * (passed + o.entropy - o.entropy_endpoint);
      passed += o.entropy - o.entropy_passed;
      survival *= 1.0 - o.ml_coverage;
      if (!(survival >= kMinSurvival)) return false;
    }
    n = 0;
    return true;
  };
  bool going = true;
  trace_ray(g, x, y, x1, y1, [&](CellIndex c, double) {
    chunk[n++] = c;
    if (n == kChunk) going = walk();
    return going;
  });
  if (going && n > 0) (void)walk();
  return std::max(0.0, expected + survival * passed);
}
}  // namespace

double expected_information_gain(const CoverageMap& map, double x, double y, const GainParams& p) {
  if (p.rays <= 0 || !(p.max_range > 0.0) || !std::isfinite(p.max_range)) return 0.0;
  if (!map.geometry().contains(map.geometry().cell_of(x, y))) return 0.0;
  double total = 0.0;
  const double step = 2.0 * std::numbers::pi / p.rays;
  for (int r = 0; r < p.rays; ++r) {
    const double a = step * r;
    total += ray_gain(map, x, y, x + p.max_range * std::cos(a), y + p.max_range * std::sin(a));
  }
  return total;
}

}  // namespace core
