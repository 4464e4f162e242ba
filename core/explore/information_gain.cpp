#include "core/explore/information_gain.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/grid/ray_trace.hpp"

namespace core {
namespace {
constexpr double kMinSurvival = 1e-4;

double ray_gain(const CoverageMap& map, double x, double y, double x1, double y1) {
  const GridGeometry& g = map.geometry();
  double survival = 1.0;  // P(the beam reaches the current cell)
  double passed = 0.0;    // gain of passing every cell walked so far
  double expected = 0.0;
  trace_ray(g, x, y, x1, y1, [&](CellIndex c, double) {
    const double dx = g.cell_center_x(c.x) - x;
    const double dy = g.cell_center_y(c.y) - y;
    const CoverageMap::BeamOutlook o = map.outlook(c, std::sqrt(dx * dx + dy * dy));
    expected += survival * o.ml_coverage * (passed + o.entropy - o.entropy_endpoint);
    passed += o.entropy - o.entropy_passed;
    survival *= 1.0 - o.ml_coverage;
    return survival >= kMinSurvival;
  });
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
