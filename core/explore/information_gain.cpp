#include "core/explore/information_gain.hpp"

#include <algorithm>
#include <climits>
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

void extend(CellBox& box, CellIndex c) {
  box.lo = {std::min(box.lo.x, c.x), std::min(box.lo.y, c.y)};
  box.hi = {std::max(box.hi.x, c.x), std::max(box.hi.y, c.y)};
}

// `cells`: the number of outlooks taken; `read` grows by their cells.
double ray_gain(const CoverageMap& map, double x, double y, double x1, double y1, long& cells, CellBox& read) {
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
      ++cells;
      extend(read, c);
      const double dx = g.cell_center_x(c.x) - x;
      const double dy = g.cell_center_y(c.y) - y;
      const CoverageMap::BeamOutlook o = map.beam_outlook(c, std::sqrt(dx * dx + dy * dy));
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

// True when none of the first `cells` cells of the ray changed after `revision`; `read` grows by them.
bool ray_unchanged(const CoverageMap& map, double x, double y, double x1, double y1, long cells,
                   std::uint32_t revision, CellBox& read) {
  long k = 0;
  bool unchanged = true;
  trace_ray(map.geometry(), x, y, x1, y1, [&](CellIndex c, double) {
    if (!map.unchanged_since(revision, c)) {
      unchanged = false;
      return false;
    }
    extend(read, c);
    return ++k < cells;
  });
  return unchanged && k == cells;
}
}  // namespace

double expected_information_gain(const CoverageMap& map, double x, double y, const GainParams& p, GainRecord* record) {
  GainRecord none;
  GainRecord& rec = record != nullptr ? *record : none;
  const auto rays = static_cast<std::size_t>(p.rays > 0 ? p.rays : 0);
  const bool keep = rec.ray_gain.size() >= rays && rec.ray_cells.size() >= rays;
  const bool usable = rec.valid && keep;
  rec.valid = false;
  if (p.rays <= 0 || !(p.max_range > 0.0) || !std::isfinite(p.max_range)) return 0.0;
  if (!map.geometry().contains(map.geometry().cell_of(x, y))) return 0.0;
  const std::uint32_t revision = map.revision();
  if (usable && map.unchanged_since(rec.revision, rec.read.lo, rec.read.hi)) {
    rec.valid = true;
    rec.revision = revision;
    return rec.total;
  }
  CellBox read{{INT_MAX, INT_MAX}, {INT_MIN, INT_MIN}};
  double total = 0.0;
  const double step = 2.0 * std::numbers::pi / p.rays;
  for (int r = 0; r < p.rays; ++r) {
    const double a = step * r;
    const double x1 = x + p.max_range * std::cos(a), y1 = y + p.max_range * std::sin(a);
    const auto i = static_cast<std::size_t>(r);
    if (usable && rec.ray_cells[i] != GainRecord::kUnknownCells &&
        ray_unchanged(map, x, y, x1, y1, rec.ray_cells[i], rec.revision, read)) {
      total += rec.ray_gain[i];
      continue;
    }
    long cells = 0;
    const double g = ray_gain(map, x, y, x1, y1, cells, read);
    total += g;
    if (keep) {
      rec.ray_gain[i] = g;
      rec.ray_cells[i] = cells < GainRecord::kUnknownCells ? static_cast<std::uint16_t>(cells) : GainRecord::kUnknownCells;
    }
  }
  if (keep) {
    rec.valid = true;
    rec.revision = revision;
    rec.total = total;
    rec.read = read;
  }
  return total;
}

}  // namespace core
