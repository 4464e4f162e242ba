#include "core/slam/scan_matcher.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <type_traits>

namespace core {

namespace {

constexpr double kInv256 = 1.0 / 256.0;
constexpr double kNoMatch = 1e300;
// Poses farther than this from the grid origin (in cells) are treated as seeing nothing, which is
// what reading outside the map gives; it keeps the integer cell arithmetic below in range.
constexpr double kFarCells = 1e8;

// floor() for |v| < 2^31 without a library call.
inline int floor_int(double v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<double>(i) ? 1 : 0);
}

// exp(-x) for the score kernel: a cubic Taylor step inside the range the default kernel produces
// (error < 1e-4 for x < 0.2), the library beyond it.
inline double exp_neg(double x) {
  if (x < 0.2) return 1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0)));
  return std::exp(-x);
}

// A pose in grid-cell units.
struct Frame {
  double px, py, c, s;
};

// A pose this far from the grid origin sees nothing (see kFarCells).
bool is_far(const Frame& f) { return !(std::abs(f.px) < kFarCells && std::abs(f.py) < kFarCells); }

Frame frame_of(const GridGeometry& g, const Pose2& pose) {
  const double inv_res = 1.0 / g.resolution;
  return {(pose.x - g.origin_x) * inv_res, (pose.y - g.origin_y) * inv_res, std::cos(pose.theta), std::sin(pose.theta)};
}

// A beam's endpoint (gx, gy) at a pose, in cells, its cell (hx, hy) and the offset (ox, oy) of
// the cell of its point one cell back: the expressions every evaluation uses.
struct BeamCells {
  double gx, gy;
  int hx, hy, ox, oy;
};
template <class B>
inline BeamCells beam_cells(const Frame& f, const B& b) {
  BeamCells e;
  e.gx = f.px + f.c * b.hit_x - f.s * b.hit_y;
  e.gy = f.py + f.s * b.hit_x + f.c * b.hit_y;
  e.hx = floor_int(e.gx);
  e.hy = floor_int(e.gy);
  e.ox = floor_int(f.px + f.c * b.free_x - f.s * b.free_y) - e.hx;
  e.oy = floor_int(f.py + f.s * b.free_x + f.c * b.free_y) - e.hy;
  return e;
}

// The mean endpoint of cell (x, y) in cells, and its squared distance (cells^2) from the endpoint
// (gx, gy): the expressions both the direct and the cached path use, so they agree to the bit.
// The mean is (256 x + 128 + mean_x) / 256: 22 significant bits inside the largest map, so the
// window cache can keep it as a float without rounding.
static_assert(config::kMaxMapCellsPerAxis <= (1 << 15), "cell means must stay exact in float");
inline void mean_of(int x, int y, std::int8_t mean_x, std::int8_t mean_y, double& mx, double& my) {
  mx = static_cast<double>(x) + 0.5 + static_cast<double>(mean_x) * kInv256;
  my = static_cast<double>(y) + 0.5 + static_cast<double>(mean_y) * kInv256;
}

// Reads cells of one map, through a single patch pointer when a block of cells lies in one
// patch (the common case: 32 x 32-cell patches, 3 x 3 windows); there the full-cell bits of
// the patch answer the fullness tests.
struct Reader {
  const SlamPatchMap& map;
  const SlamCell* patch = nullptr;
  const std::uint32_t* rows = nullptr;  // the patch's full-cell bits, row by row
  int base_x = 0, base_y = 0;
  bool fast = false;

  // Focus on the block [x - reach, x + reach] x [y - reach, y + reach]. Returns false when that
  // block lies in a single patch that was never written (every read would be "unknown").
  bool focus(int x, int y, int reach) {
    constexpr int kMask = config::kPatchSide - 1;
    const int lx = x & kMask, ly = y & kMask;
    fast = map.contains({x, y}) && lx >= reach && ly >= reach && lx <= kMask - reach && ly <= kMask - reach;
    if (!fast) return true;
    base_x = x - lx;
    base_y = y - ly;
    patch = map.patch_cells_of({x, y});
    if (patch == nullptr) return false;
    rows = map.patch_summary_of({x, y})->rows.data();
    return true;
  }
  SlamCell at(int x, int y) const {
    return fast ? patch[(y - base_y) * config::kPatchSide + (x - base_x)] : map.get({x, y});
  }
  // Full cells of row y from column x on, `count` (< 32) of them as the low bits: from the
  // focused patch after a fast focus, else from whichever patches the cells lie in.
  std::uint32_t full_bits(int x, int y, int count) const {
    const std::uint32_t mask = (std::uint32_t{1} << count) - 1;
    if (fast) return (rows[y - base_y] >> (x - base_x)) & mask;
    constexpr int kMask = config::kPatchSide - 1;
    std::uint32_t out = 0;
    for (int i = 0; i < count;) {
      // Cells x + i ... x + i + n - 1 lie in one patch, so all inside the map or all outside
      // (the map is whole patches); outside, nothing is full.
      const int cx = x + i, lx = cx & kMask;
      const int n = std::min(count - i, config::kPatchSide - lx);
      if (map.contains({cx, y})) {
        if (const SlamPatchBits* bits = map.patch_summary_of({cx, y})) {
          out |= ((bits->rows[static_cast<std::size_t>(y & kMask)] >> lx) << i) & mask;
        }
      }
      i += n;
    }
    return out;
  }
};

// The endpoint kernel's candidates around endpoint cell (hx, hy), whose "one cell back" neighbour
// is (ox, oy) away: the full cells of the kernel window whose neighbour is not full, each read
// once, as visit(mean_x, mean_y) in cells, row by row and left to right (the cached path's order
// too, so every path takes the same minimum on ties).
template <class Visit>
inline void for_each_candidate(Reader& reader, int k, int hx, int hy, int ox, int oy, Visit&& visit) {
  if (!reader.focus(hx, hy, k + 1)) return;
  const int side = 2 * k + 1;
  for (int y = hy - k; y <= hy + k; ++y) {
    const std::uint32_t full = reader.full_bits(hx - k, y, side);
    if (full == 0) continue;
    std::uint32_t candidates = full & ~reader.full_bits(hx - k + ox, y + oy, side);
    while (candidates != 0) {
      const int x = hx - k + std::countr_zero(candidates);
      candidates &= candidates - 1;
      const SlamCell cell = reader.at(x, y);
      double mx = 0.0, my = 0.0;
      mean_of(x, y, cell.mean_x, cell.mean_y, mx, my);
      visit(mx, my);
    }
  }
}

// best / best_x / best_y become the candidate mean (mx, my) if it is nearer to (gx, gy) than best.
inline void take_nearer(double gx, double gy, double mx, double my, double& best, double& best_x, double& best_y) {
  const double d2 = (gx - mx) * (gx - mx) + (gy - my) * (gy - my);
  if (d2 < best) {
    best = d2;
    best_x = mx;
    best_y = my;
  }
}

// One beam scored by reading the map: the smallest d^2 (cells^2) over its candidates; kNoMatch
// if none.
inline double direct_beam(Reader& reader, int k, int hx, int hy, int ox, int oy, double gx, double gy,
                          double& best_x, double& best_y) {
  double best = kNoMatch;
  for_each_candidate(reader, k, hx, hy, ox, oy,
                     [&](double mx, double my) { take_nearer(gx, gy, mx, my, best, best_x, best_y); });
  return best;
}

}  // namespace

void ScanMatcher::set_params(const ScanMatcherParams& p) {
  p_ = p;
  p_.kernel = std::clamp(p_.kernel, 0, kMaxKernel);  // Rbpf::init refuses others; a defence here
  const int k = p_.kernel, m = p_.cache_margin;
  cacheable_ = k >= 0 && m >= 0 && k + m <= kMaxCacheReach;
  window_masks_.fill(0);
  if (!cacheable_) return;
  const int centre = k + m + 1;
  for (int ddy = -m; ddy <= m; ++ddy) {
    for (int ddx = -m; ddx <= m; ++ddx) {
      std::uint64_t mask = 0;
      for (int y = centre + ddy - k; y <= centre + ddy + k; ++y) {
        for (int x = centre + ddx - k; x <= centre + ddx + k; ++x) mask |= std::uint64_t{1} << (y * kBoardSide + x);
      }
      window_masks_[static_cast<std::size_t>((ddy + m) * (2 * m + 1) + ddx + m)] = mask;
    }
  }
}

Status ScanMatcher::init(Arena& arena) {
  windows_ = arena.carve<Window>(config::kMaxBeams, "slam_matcher_cache");
  return windows_.empty() ? Status::kCapacityExceeded : Status::kOk;
}

void ScanMatcher::prepare(const hal::LaserScan& scan, const Pose2& mount, double resolution) {
  count_ = 0;
  kept_count_ = 0;
  double last_kept_x = 0.0, last_kept_y = 0.0;
  resolution_ = resolution;
  const double inv_res = 1.0 / resolution;
  const double spacing = p_.min_endpoint_spacing * inv_res;  // cells
  const std::size_t n = scan.beam_count <= scan.ranges.size() ? scan.beam_count : scan.ranges.size();
  const std::size_t stride = static_cast<std::size_t>(p_.beam_skip < 0 ? 0 : p_.beam_skip) + 1;
  for (std::size_t i = 0; i < n; i += stride) {
    const double r = scan.ranges[i];
    if (!scan.valid[i] || !std::isfinite(r) || r < scan.range_min || r <= resolution || r >= scan.range_max ||
        r > p_.usable_range || r * inv_res > kFarCells) {
      continue;
    }
    const double a = mount.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const double c = std::cos(a), s = std::sin(a);
    const double hit_x = (mount.x + r * c) * inv_res, hit_y = (mount.y + r * s) * inv_res;
    // Every valid beam is prepared, so the surface normals' neighbourhoods stay dense; those the
    // last kept beam stands for are left out of every evaluation.
    bool kept = true;
    if (kept_count_ > 0 && spacing > 0.0) {
      const double dx = hit_x - last_kept_x, dy = hit_y - last_kept_y;
      kept = dx * dx + dy * dy >= spacing * spacing;
    }
    if (kept) {
      last_kept_x = hit_x;
      last_kept_y = hit_y;
      ++kept_count_;
    }
    kept_[count_] = kept;
    const double back = r - resolution;
    beams_[count_++] = {hit_x, hit_y, (mount.x + back * c) * inv_res, (mount.y + back * s) * inv_res};
  }
  const bool aligns_to_lines = p_.refine_to_lines && p_.refine_sigma > 0.0 && p_.refine_iterations > 0;
  if (aligns_to_lines) estimate_normals(p_.normal_reach * inv_res);
  for (Window& w : windows_) w.cached = false;
}

void ScanMatcher::estimate_normals(double reach) {
  // Each endpoint's surface normal from the endpoints of up to two beams on either side that lie
  // within `reach` per beam of it: the direction of least spread of those points. Too few points,
  // or points that do not lie on a line (a corner, clutter), give none.
  constexpr int kSide = 2;
  const int n = static_cast<int>(count_);
  for (int i = 0; i < n; ++i) {
    const Beam& b = beams_[static_cast<std::size_t>(i)];
    double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
    int points = 0;
    for (int j = std::max(0, i - kSide); j <= std::min(n - 1, i + kSide); ++j) {
      const Beam& o = beams_[static_cast<std::size_t>(j)];
      const double dx = o.hit_x - b.hit_x, dy = o.hit_y - b.hit_y;
      const double limit = reach * std::abs(j - i);
      if (dx * dx + dy * dy > limit * limit && j != i) continue;
      sx += dx;
      sy += dy;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
      ++points;
    }
    normals_[static_cast<std::size_t>(i)] = {0.0f, 0.0f};
    if (points < 3) continue;
    const double inv = 1.0 / points;
    const double a = sxx * inv - sx * inv * sx * inv, c = syy * inv - sy * inv * sy * inv;
    const double bxy = sxy * inv - sx * inv * sy * inv;
    const double mid = 0.5 * (a + c), half = std::sqrt(0.25 * (a - c) * (a - c) + bxy * bxy);
    const double small = mid - half, large = mid + half;
    if (!(large > 0.0) || small > p_.normal_flatness * large) continue;
    const double phi = 0.5 * std::atan2(2.0 * bxy, a - c);  // the line's direction
    normals_[static_cast<std::size_t>(i)] = {static_cast<float>(-std::sin(phi)), static_cast<float>(std::cos(phi))};
  }
}

namespace {

// The endpoint kernel's contribution of one beam whose nearest full cell lies sqrt(best) cells
// away (kNoMatch: none in the window), shared by the direct and the cached evaluation.
template <MatchTerms kTerms>
struct BeamScorer {
  static constexpr bool kScore = kTerms != MatchTerms::kLikelihood;
  static constexpr bool kLikelihood = kTerms != MatchTerms::kScore;
  double d2_scale, inv_sigma, inv_lsigma, null_likelihood;
  // Adds one beam to `out`; returns its kernel value (0 when unmatched or the score is not wanted).
  double add(MatchResult& out, double best) const {
    double kernel = 0.0;
    if (best < kNoMatch) {
      const double d2 = best * d2_scale;
      ++out.matched;
      if constexpr (kScore) {
        kernel = exp_neg(d2 * inv_sigma);
        out.score += kernel;
      }
      if constexpr (kLikelihood) out.log_likelihood += -d2 * inv_lsigma;
    } else if constexpr (kLikelihood) {
      out.log_likelihood += null_likelihood;
    }
    return kernel;
  }
};

}  // namespace

MatchResult ScanMatcher::evaluate(const SlamMap& map, const Pose2& pose, std::size_t stride, MatchTerms terms) const {
  return score(map, pose, stride, /*use_cache=*/false, p_.sigma, terms);
}

MatchResult ScanMatcher::evaluate_cached(const SlamMap& map, const Pose2& pose, std::size_t stride,
                                         MatchTerms terms) const {
  return score(map, pose, stride, /*use_cache=*/!windows_.empty(), p_.sigma, terms);
}

void ScanMatcher::anchor(const SlamMap& map, const Pose2& pose) {
  if (windows_.empty()) return;
  ++anchors_;
  const GridGeometry& g = map.geometry();
  const Frame f = frame_of(g, pose);
  const bool far = is_far(f);
  const int r = p_.kernel + p_.cache_margin;  // block half-size
  const int side = 2 * r + 3;                 // the block and one cell around it
  Reader reader{map.patches()};
  for (std::size_t i = 0; i < count_; ++i) {
    Window& w = windows_[i];
    w.cached = false;
    if (far || !cacheable_) continue;  // every beam: the alignment uses them all
    const Beam& b = beams_[i];
    w.x = floor_int(f.px + f.c * b.hit_x - f.s * b.hit_y);
    w.y = floor_int(f.py + f.s * b.hit_x + f.c * b.hit_y);
    w.full = 0;
    w.cached = true;
    if (!reader.focus(w.x, w.y, r + 1)) continue;  // a never-written patch: nothing is full
    const int x0 = w.x - r - 1, y0 = w.y - r - 1;
    for (int y = 0; y < side; ++y) {
      std::uint64_t row = reader.full_bits(x0, y0 + y, side);
      w.full |= row << (y * kBoardSide);
      while (row != 0) {
        const int x = std::countr_zero(row);
        row &= row - 1;
        const SlamCell c = reader.at(x0 + x, y0 + y);
        double mx = 0.0, my = 0.0;
        mean_of(x0 + x, y0 + y, c.mean_x, c.mean_y, mx, my);
        w.mean[static_cast<std::size_t>(y * kBoardSide + x)] = {static_cast<float>(mx), static_cast<float>(my)};
      }
    }
  }
}

template <class Sink>
void ScanMatcher::visit(const SlamMap& map, const Pose2& pose, std::size_t stride, bool use_cache, Beams beams,
                        Sink& sink) const {
  const GridGeometry& g = map.geometry();
  const Frame f = frame_of(g, pose);
  const bool far = is_far(f);
  const int k = p_.kernel;
  const int m = p_.cache_margin;
  Reader reader{map.patches()};
  const bool every_beam = beams == Beams::kAll;
  for (std::size_t i = 0; i < count_; i += stride) {
    if (!every_beam && !kept_[i]) continue;
    const Beam& b = beams_[i];
    if (far) {
      sink.beam(i, b, 0.0, 0.0, kNoMatch, 0.0, 0.0, /*direct=*/true);
      continue;
    }
    const auto [gx, gy, hx, hy, ox, oy] = beam_cells(f, b);
    double best = kNoMatch, best_x = 0.0, best_y = 0.0;
    const Window* w = use_cache ? &windows_[i] : nullptr;
    if (w != nullptr && w->cached && std::abs(hx - w->x) <= m && std::abs(hy - w->y) <= m) {
      // The window's full cells whose "one cell back" neighbour is not full, in the order the
      // direct path visits them (row by row), so both take the same minimum.
      const int ddx = hx - w->x, ddy = hy - w->y;
      const int back = oy * kBoardSide + ox;
      const std::uint64_t free_behind = back >= 0 ? ~(w->full >> back) : ~(w->full << -back);
      std::uint64_t candidates = w->full & free_behind &
                                 window_masks_[static_cast<std::size_t>((ddy + m) * (2 * m + 1) + ddx + m)];
      while (candidates != 0) {
        const int bit = std::countr_zero(candidates);
        candidates &= candidates - 1;
        const std::array<float, 2>& mean = w->mean[static_cast<std::size_t>(bit)];
        take_nearer(gx, gy, mean[0], mean[1], best, best_x, best_y);
      }
      sink.beam(i, b, gx, gy, best, best_x, best_y, /*direct=*/false);
    } else {
      best = direct_beam(reader, k, hx, hy, ox, oy, gx, gy, best_x, best_y);
      sink.beam(i, b, gx, gy, best, best_x, best_y, /*direct=*/true);
    }
  }
}

namespace {

// Sums the endpoint kernel and/or the likelihood over the beams.
template <MatchTerms kTerms>
struct ScoreSink {
  static constexpr bool kWantsMean = false;
  BeamScorer<kTerms> scorer;
  MatchResult out{};
  template <class B>
  void beam(std::size_t, const B&, double, double, double best, double, double, bool direct) {
    ++out.used;
    out.direct += direct ? 1u : 0u;
    scorer.add(out, best);
  }
};

// The weighted sums of a 2D rigid alignment of the beam endpoints (robot frame, cells) onto their
// matched cell means (map frame, cells), each weighted by its kernel value, plus the score.
struct AlignSink {
  static constexpr bool kWantsMean = true;
  BeamScorer<MatchTerms::kScore> scorer;
  MatchResult out{};
  double w = 0, px = 0, py = 0, qx = 0, qy = 0, dot = 0, cross = 0;
  template <class B>
  void beam(std::size_t, const B& b, double, double, double best, double mx, double my, bool direct) {
    ++out.used;
    out.direct += direct ? 1u : 0u;
    const double wi = scorer.add(out, best);
    w += wi;
    px += wi * b.hit_x;
    py += wi * b.hit_y;
    qx += wi * mx;
    qy += wi * my;
    dot += wi * (b.hit_x * mx + b.hit_y * my);
    cross += wi * (b.hit_x * my - b.hit_y * mx);
  }
  // The rigid motion that maximises the quadratic bound for this pairing, in closed form;
  // false when no beam paired.
  bool next_pose(const GridGeometry& g, const Pose2&, Pose2& next) const {
    if (!(w > 0.0)) return false;
    const double inv = 1.0 / w;
    const double pxm = px * inv, pym = py * inv, qxm = qx * inv, qym = qy * inv;
    const double a = dot - w * (pxm * qxm + pym * qym);
    const double b = cross - w * (pxm * qym - pym * qxm);
    const double theta = std::atan2(b, a);
    const double c = std::cos(theta), s = std::sin(theta);
    next = {g.origin_x + (qxm - (c * pxm - s * pym)) * g.resolution,
            g.origin_y + (qym - (s * pxm + c * pym)) * g.resolution, theta};
    return true;
  }
};

// Gauss-Newton sums of the point-to-line alignment: each endpoint's residual to its matched cell
// mean is taken along the scan's local surface normal (rotated into the map by the pose), plus
// `along` times the full residual, which pins the motion along walls that point-to-line leaves
// free (a corridor). Beams without a normal (corners, isolated points) count point-to-point.
// Poses are in cells: g = t + R(theta) p for an endpoint p in the robot frame.
struct LineAlignSink {
  static constexpr bool kWantsMean = true;
  BeamScorer<MatchTerms::kScore> scorer;
  Frame f;
  const std::array<float, 2>* normals;  // per prepared beam, robot frame; (0, 0): none
  double along;
  MatchResult out{};
  double w = 0;
  double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0;  // J^T W J
  double g0 = 0, g1 = 0, g2 = 0;                                // J^T W r
  template <class B>
  [[gnu::always_inline]] void beam(std::size_t i, const B&, double gx, double gy, double best, double mx, double my,
                                   bool direct) {
    ++out.used;
    out.direct += direct ? 1u : 0u;
    const double wi = scorer.add(out, best);
    if (!(wi > 0.0)) return;
    w += wi;
    const double ex = gx - mx, ey = gy - my;
    const double jx = f.py - gy, jy = gx - f.px;  // d g / d theta
    const std::array<float, 2>& m = normals[i];
    const bool line = m[0] != 0.0f || m[1] != 0.0f;
    if (line) {
      // J = (nx, ny, n . dg/dtheta), r = n . e
      const double nx = f.c * m[0] - f.s * m[1], ny = f.s * m[0] + f.c * m[1];
      const double nj = nx * jx + ny * jy, r = nx * ex + ny * ey;
      h00 += wi * nx * nx;
      h01 += wi * nx * ny;
      h02 += wi * nx * nj;
      h11 += wi * ny * ny;
      h12 += wi * ny * nj;
      h22 += wi * nj * nj;
      g0 += wi * nx * r;
      g1 += wi * ny * r;
      g2 += wi * nj * r;
      if (!(along > 0.0)) return;
    }
    // The point-to-point share, J = (1, 0, jx) and (0, 1, jy), the zero terms left out.
    const double a = line ? wi * along : wi;
    h00 += a;
    h02 += a * jx;
    h22 += a * jx * jx;
    g0 += a * ex;
    g2 += a * jx * ex;
    h11 += a;
    h12 += a * jy;
    h22 += a * jy * jy;
    g1 += a * ey;
    g2 += a * jy * ey;
  }
  // `at` moved by the Gauss-Newton step; false when no beam paired or the system is singular.
  bool next_pose(const GridGeometry& g, const Pose2& at, Pose2& next) const {
    if (!(w > 0.0)) return false;
    // Cofactors of the symmetric 3 x 3 matrix.
    const double c00 = h11 * h22 - h12 * h12, c01 = h02 * h12 - h01 * h22, c02 = h01 * h12 - h02 * h11;
    const double det = h00 * c00 + h01 * c01 + h02 * c02;
    if (!(std::abs(det) > 1e-12 * (h00 * h11 * h22 + 1e-300))) return false;
    const double c11 = h00 * h22 - h02 * h02, c12 = h01 * h02 - h00 * h12, c22 = h00 * h11 - h01 * h01;
    const double inv = -1.0 / det;
    const double dx = inv * (c00 * g0 + c01 * g1 + c02 * g2);  // cells
    const double dy = inv * (c01 * g0 + c11 * g1 + c12 * g2);
    const double dt = inv * (c02 * g0 + c12 * g1 + c22 * g2);  // rad
    if (!(std::isfinite(dx) && std::isfinite(dy) && std::isfinite(dt))) return false;
    next = {at.x + dx * g.resolution, at.y + dy * g.resolution, normalize_angle(at.theta + dt)};
    return true;
  }
};

}  // namespace

MatchResult ScanMatcher::score(const SlamMap& map, const Pose2& pose, std::size_t stride, bool use_cache, double sigma,
                               MatchTerms terms) const {
  const GridGeometry& g = map.geometry();
  const double d2_scale = g.resolution * g.resolution;
  const double inv_sigma = 1.0 / sigma, inv_lsigma = 1.0 / p_.likelihood_sigma;
  const auto run = [&](auto terms_tag) {
    ScoreSink<decltype(terms_tag)::value> sink{{d2_scale, inv_sigma, inv_lsigma, p_.null_likelihood}};
    visit(map, pose, stride, use_cache, Beams::kKept, sink);
    return sink.out;
  };
  switch (terms) {
    case MatchTerms::kScore: return run(std::integral_constant<MatchTerms, MatchTerms::kScore>{});
    case MatchTerms::kLikelihood: return run(std::integral_constant<MatchTerms, MatchTerms::kLikelihood>{});
    case MatchTerms::kBoth: break;
  }
  return run(std::integral_constant<MatchTerms, MatchTerms::kBoth>{});
}

// The lane vectors are wider than the baseline's registers. GCC warns that passing them differs
// from an AVX build's ABI; they never cross a call that is not inlined.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace {

// Lanes of the batched evaluation: one pose each. GCC's generic vectors compile to whatever
// the target has (two SSE2 registers each on the x86-64 baseline, one AVX2 register) with the
// scalar code's IEEE operations, in the scalar code's order per lane, so each lane's sums are
// the scalar evaluation's to the bit.
constexpr std::size_t kLaneCount = ScanMatcher::kLanes;
using LaneDouble = double __attribute__((vector_size(8 * kLaneCount)));
using LaneInt = std::int64_t __attribute__((vector_size(8 * kLaneCount)));
using LaneInt32 = std::int32_t __attribute__((vector_size(4 * kLaneCount)));
using LaneBits = std::uint64_t __attribute__((vector_size(8 * kLaneCount)));
// Every lane set to v.
template <class Lanes, class T>
[[gnu::always_inline]] inline Lanes splat(T v) {
  return Lanes{} + v;
}

// exp_neg(d2 * inv_sigma) per lane, computed as BeamScorer::add() does for a matched beam (the
// library's exp only in the lanes of matched beams beyond the polynomial's range).
[[gnu::always_inline]] inline LaneDouble lane_kernel(LaneDouble d2, LaneInt hit, double inv_sigma) {
  const LaneDouble x = d2 * inv_sigma;
  LaneDouble kernel = 1.0 - x * (1.0 - x * (0.5 - x * (1.0 / 6.0)));
  const LaneInt beyond = hit & (x >= 0.2);
  for (std::size_t l = 0; l < kLaneCount; ++l) {
    if (beyond[l] != 0) kernel[l] = std::exp(-x[l]);
  }
  return kernel;
}

// best becomes each lane's nearer d^2 (cells^2) to the candidate mean (mx, my) where `take` is set.
[[gnu::always_inline]] inline void take_nearer_lanes(LaneDouble gx, LaneDouble gy, double mx, double my, LaneInt take,
                                                     LaneDouble& best) {
  const LaneDouble d2 = (gx - mx) * (gx - mx) + (gy - my) * (gy - my);
  best = (take & (d2 < best)) ? d2 : best;
}

// Kernels up to this size share one map read between lanes (the default is 1).
constexpr int kLaneKernel = 2;
constexpr std::size_t kLaneCandidates = (2 * kLaneKernel + 1) * (2 * kLaneKernel + 1);

// floor_int() per lane: truncate, then step down where that rounded up.
[[gnu::always_inline]] inline LaneInt32 floor_lanes(LaneDouble v) {
  const LaneInt32 i = __builtin_convertvector(v, LaneInt32);
  const LaneInt up = v < __builtin_convertvector(i, LaneDouble);
  return i + __builtin_convertvector(up, LaneInt32);
}

}  // namespace

// On x86-64 the lanes are compiled twice, for the baseline and for AVX2 (one register per lane
// vector instead of two, and per-lane shifts), and the loader picks what the CPU has. The two
// run the same IEEE operations (no FMA), so they give the same bits (tools/check_isa_determinism.sh,
// in CI, compares a baseline-only build's trajectory with this one's). One function per choice of
// sums, each with its own frame (inlined into one, the three exceeded the stack limit under ASan).
template <MatchTerms kTerms>
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(ONBOARD_NO_VECTOR_CLONES)
__attribute__((target_clones("avx2", "default")))
#endif
bool ScanMatcher::score_lanes(const SlamMap& map, const Pose2* poses, std::size_t count, std::size_t stride,
                              MatchResult* out) const {
  constexpr bool kScore = kTerms != MatchTerms::kLikelihood;
  constexpr bool kLikelihood = kTerms != MatchTerms::kScore;
  const GridGeometry& g = map.geometry();
  const double d2_scale = g.resolution * g.resolution;
  const double inv_sigma = 1.0 / p_.sigma, inv_lsigma = 1.0 / p_.likelihood_sigma;
  const double null_likelihood = p_.null_likelihood;
  // Unused lanes repeat the last pose; their results are dropped.
  LaneDouble px, py, c, s;
  for (std::size_t l = 0; l < kLanes; ++l) {
    const Frame f = frame_of(g, poses[l < count ? l : count - 1]);
    if (is_far(f)) return false;  // a pose that sees nothing: the caller takes them one at a time
    px[l] = f.px;
    py[l] = f.py;
    c[l] = f.c;
    s[l] = f.s;
  }
  const int k = p_.kernel;
  const int m = p_.cache_margin;
  Reader reader{map.patches()};
  LaneDouble score{}, likelihood{};
  LaneInt matched{}, direct{};
  std::uint32_t used = 0;
  for (std::size_t i = 0; i < count_; i += stride) {
    if (!kept_[i]) continue;
    const Beam& b = beams_[i];
    const Window& w = windows_[i];
    // beam_cells() per lane.
    const LaneDouble gx = px + c * b.hit_x - s * b.hit_y;
    const LaneDouble gy = py + s * b.hit_x + c * b.hit_y;
    const LaneInt32 hx = floor_lanes(gx), hy = floor_lanes(gy);
    const LaneInt32 ox = floor_lanes(px + c * b.free_x - s * b.free_y) - hx;
    const LaneInt32 oy = floor_lanes(py + s * b.free_x + c * b.free_y) - hy;
    LaneDouble best = splat<LaneDouble>(kNoMatch);
    // The cached path's candidate bits per lane (full, in the window, free behind), for the
    // lanes whose endpoint cell lies within the margin of the anchor's; the others read the map.
    const LaneInt ddx = __builtin_convertvector(hx, LaneInt) - w.x;
    const LaneInt ddy = __builtin_convertvector(hy, LaneInt) - w.y;
    const LaneInt inside = (ddx >= -m) & (ddx <= m) & (ddy >= -m) & (ddy <= m) & (w.cached ? -1 : 0);
    const LaneInt back = __builtin_convertvector(oy * kBoardSide + ox, LaneInt);
    const LaneBits full = splat<LaneBits>(w.full);
    const LaneBits ahead = full >> __builtin_convertvector(back > 0 ? back : 0, LaneBits);
    const LaneBits behind = full << __builtin_convertvector(back < 0 ? -back : 0, LaneBits);
    const LaneInt shift = inside & ((ddy + m) * (2 * m + 1) + ddx + m);
    LaneBits window;
    for (std::size_t l = 0; l < kLanes; ++l) window[l] = window_masks_[static_cast<std::size_t>(shift[l])];
    const LaneBits candidates = full & ~(back >= 0 ? ahead : behind) & window & __builtin_convertvector(inside, LaneBits);
    std::uint64_t any = 0;
    std::int64_t all_inside = -1;
    for (std::size_t l = 0; l < kLanes; ++l) {
      any |= candidates[l];
      all_inside &= inside[l];
    }
    if (all_inside == 0) {
      // Lanes whose endpoint cell and back offset agree read the same candidates: read once,
      // each lane takes its minimum over them in the order they were read.
      int read_for = -1;
      std::size_t found = 0;
      std::array<std::array<double, 2>, kLaneCandidates> means;
      for (std::size_t l = 0; l < kLanes; ++l) {
        if (inside[l] != 0) continue;
        ++direct[l];
        const bool same = read_for >= 0 && hx[l] == hx[read_for] && hy[l] == hy[read_for] && ox[l] == ox[read_for] &&
                          oy[l] == oy[read_for];
        if (!same) {
          if (k > kLaneKernel) {
            double best_x = 0.0, best_y = 0.0;
            best[l] = direct_beam(reader, k, hx[l], hy[l], ox[l], oy[l], gx[l], gy[l], best_x, best_y);
            continue;
          }
          found = 0;
          for_each_candidate(reader, k, hx[l], hy[l], ox[l], oy[l], [&](double mx, double my) { means[found++] = {mx, my}; });
          read_for = static_cast<int>(l);
        }
        double lane_best = kNoMatch, best_x = 0.0, best_y = 0.0;
        for (std::size_t q = 0; q < found; ++q) take_nearer(gx[l], gy[l], means[q][0], means[q][1], lane_best, best_x, best_y);
        best[l] = lane_best;
      }
    }
    // The union of the lanes' candidates in bit order: each lane takes its own in the order the
    // scalar path visits them, so it keeps the same minimum.
    for (std::uint64_t rest = any; rest != 0; rest &= rest - 1) {
      const int bit = std::countr_zero(rest);
      const std::array<float, 2>& mean = w.mean[static_cast<std::size_t>(bit)];
      take_nearer_lanes(gx, gy, mean[0], mean[1], -__builtin_convertvector((candidates >> bit) & 1, LaneInt), best);
    }
    // BeamScorer::add() per lane.
    ++used;
    const LaneInt hit = best < kNoMatch;
    matched -= hit;
    const LaneDouble d2 = best * d2_scale;
    if constexpr (kScore) score = hit ? score + lane_kernel(d2, hit, inv_sigma) : score;
    if constexpr (kLikelihood) likelihood = hit ? likelihood + -d2 * inv_lsigma : likelihood + null_likelihood;
  }
  for (std::size_t l = 0; l < count; ++l) {
    MatchResult& r = out[l];
    r = MatchResult{};
    r.used = used;
    r.matched = static_cast<std::uint32_t>(matched[l]);
    r.direct = static_cast<std::uint32_t>(direct[l]);
    if constexpr (kScore) r.score = score[l];
    if constexpr (kLikelihood) r.log_likelihood = likelihood[l];
  }
  return true;
}

void ScanMatcher::evaluate_cached(const SlamMap& map, std::span<const Pose2> poses, std::size_t stride, MatchTerms terms,
                                  std::span<MatchResult> out) const {
  for (std::size_t j = 0; j < poses.size(); j += kLanes) {
    const std::size_t n = std::min(kLanes, poses.size() - j);
    bool done = false;
    if (!windows_.empty() && n >= kMinLaneBatch) {
      switch (terms) {
        case MatchTerms::kScore: done = score_lanes<MatchTerms::kScore>(map, &poses[j], n, stride, &out[j]); break;
        case MatchTerms::kLikelihood:
          done = score_lanes<MatchTerms::kLikelihood>(map, &poses[j], n, stride, &out[j]);
          break;
        case MatchTerms::kBoth: done = score_lanes<MatchTerms::kBoth>(map, &poses[j], n, stride, &out[j]); break;
      }
    }
    if (done) continue;
    // No cache, a short tail, or a pose that sees nothing: one at a time (the same results).
    for (std::size_t l = 0; l < n; ++l) out[j + l] = evaluate_cached(map, poses[j + l], stride, terms);
  }
}

Pose2 ScanMatcher::align(const SlamMap& map, const Pose2& start, double sigma, int iterations, MatchResult& result,
                         std::uint32_t& evaluations) {
  const GridGeometry& g = map.geometry();
  const BeamScorer<MatchTerms::kScore> scorer{g.resolution * g.resolution, 1.0 / sigma, 1.0 / p_.likelihood_sigma,
                                              p_.null_likelihood};
  Pose2 current = start;
  Pose2 best_pose = start;
  MatchResult best{};
  best.score = -1.0;
  // Every beam at `current` paired into a fresh sink, the cache re-anchored first when it no
  // longer serves the pose; its score and the next pose.
  const auto pair = [&](auto make, Pose2& next, bool& stepped) {
    auto sink = make();
    visit(map, current, 1, !windows_.empty(), Beams::kAll, sink);
    ++evaluations;
    if (cache_stale(sink.out)) {
      anchor(map, current);
      sink = make();
      visit(map, current, 1, !windows_.empty(), Beams::kAll, sink);
    }
    stepped = sink.next_pose(g, current, next);
    return sink.out;
  };
  for (int it = 0; it <= iterations; ++it) {
    Pose2 next = current;
    bool stepped = false;
    const MatchResult scored =
        p_.refine_to_lines
            ? pair([&] { return LineAlignSink{scorer, frame_of(g, current), normals_.data(), p_.refine_along}; }, next,
                   stepped)
            : pair([&] { return AlignSink{scorer}; }, next, stepped);
    // Each step fits the current pairing, so the score rises while the pairing holds. Where the
    // pairing changes (an endpoint finds another cell mean) a step can lose a little; stopping
    // there left a 5 mm mean and a 7 mrad worst heading error on the synthetic test with the
    // point-to-point step, where running on to convergence gives 4 mm and 3.7 mrad: run on and
    // keep the best.
    if (scored.score > best.score) {
      best = scored;
      best_pose = current;
    }
    if (it == iterations || !stepped) break;
    if (std::hypot(next.x - start.x, next.y - start.y) > p_.refine_max_shift ||
        std::abs(normalize_angle(next.theta - start.theta)) > p_.refine_max_turn) {
      break;  // not a refinement any more: the pairing has degenerated
    }
    const bool converged = std::abs(next.x - current.x) < p_.refine_tolerance &&
                           std::abs(next.y - current.y) < p_.refine_tolerance &&
                           std::abs(normalize_angle(next.theta - current.theta)) < p_.refine_angular_tolerance;
    current = next;
    if (converged) break;
  }
  result = best;
  return best_pose;
}

Pose2 ScanMatcher::climb(const SlamMap& map, const Pose2& start, MatchResult& result, std::uint32_t& evaluations) {
  const double sigma = p_.sigma;
  const std::size_t stride = static_cast<std::size_t>(p_.climb_stride < 1 ? 1 : p_.climb_stride);
  double ldelta = p_.linear_step, adelta = p_.angular_step;
  Pose2 current = start;
  MatchResult current_result = score(map, current, stride, !windows_.empty(), sigma, MatchTerms::kScore);
  if (cache_stale(current_result)) {
    anchor(map, current);
    current_result = score(map, current, stride, !windows_.empty(), sigma, MatchTerms::kScore);
  }
  ++evaluations;
  int refinement = 0;
  double best_score = -1.0;
  int last_move = -1;  // the move the previous pass took, while the steps are unchanged
  // GMapping's loop: take the best of six moves while it improves, else halve the steps.
  // Bounded: every pass improves the score or spends a refinement; capped for safety.
  for (int pass = 0; pass < 64; ++pass) {
    if (best_score >= current_result.score) {
      ++refinement;
      ldelta *= 0.5;
      adelta *= 0.5;
      last_move = -1;
    }
    if (!(current_result.score > best_score) && refinement >= p_.refinements) break;
    best_score = current_result.score;
    // Re-centre the cache once the climb has walked away from it (a quarter of the beams read
    // the map directly at the current pose); the results do not depend on where it is.
    if (cache_stale(current_result)) {
      anchor(map, current);
      current_result.direct = 0;  // (only steers re-anchoring) the current pose is now cached
    }
    Pose2 best_local = current;
    MatchResult best_local_result = current_result;
    int best_move = -1;
    const Pose2 moves[6] = {{ldelta, 0, 0}, {-ldelta, 0, 0}, {0, ldelta, 0}, {0, -ldelta, 0}, {0, 0, adelta}, {0, 0, -adelta}};
    Pose2 candidates[6];
    int candidate_move[6];
    std::size_t n = 0;
    for (int j = 0; j < 6; ++j) {
      // The move opposite to the one just taken leads back to the pose it improved on, whose
      // score is known to be lower: GMapping evaluates it anyway, we do not.
      if (last_move >= 0 && j == (last_move ^ 1)) continue;
      const Pose2& mv = moves[j];
      candidates[n] = {current.x + mv.x, current.y + mv.y, normalize_angle(current.theta + mv.theta)};
      candidate_move[n++] = j;
    }
    MatchResult results[6];
    evaluate_cached(map, {candidates, n}, stride, MatchTerms::kScore, {results, n});
    evaluations += static_cast<std::uint32_t>(n);
    for (std::size_t q = 0; q < n; ++q) {
      if (results[q].score > best_local_result.score) {
        best_local_result = results[q];
        best_local = candidates[q];
        best_move = candidate_move[q];
      }
    }
    last_move = best_move;
    current = best_local;
    current_result = best_local_result;
  }
  result = current_result;
  return current;
}

Pose2 ScanMatcher::climb_and_align(const SlamMap& map, const Pose2& start, MatchResult& result,
                                   std::uint32_t& evaluations, bool hill_climb) {
  anchor(map, start);  // re-anchored as the climb walks
  const bool refine = p_.refine_sigma > 0.0 && p_.refine_iterations > 0;
  Pose2 pose = start;
  if (hill_climb) {
    pose = climb(map, start, result, evaluations);
  } else if (!refine) {
    // Without a climb or an alignment the start's own score is the result (the alignment
    // writes its own).
    result = score(map, start, 1, !windows_.empty(), p_.sigma, MatchTerms::kScore);
    ++evaluations;
  }
  if (refine) pose = align(map, pose, p_.refine_sigma, p_.refine_iterations, result, evaluations);
  return pose;
}

int ScanMatcher::heading_peaks(const double* scores, int steps, int best_k, int* peaks) const {
  const int wanted = std::clamp(p_.heading_peaks, 1, kMaxHeadingPeaks);
  peaks[0] = best_k;
  int count = 1;
  const double floor = p_.peak_ratio * scores[steps + best_k];
  while (count < wanted) {
    double next = -1.0;
    int next_k = 0;
    for (int k = -steps; k <= steps; ++k) {
      const double s = scores[steps + k];
      const bool peak = (k == -steps || s >= scores[steps + k - 1]) && (k == steps || s >= scores[steps + k + 1]);
      if (!peak || !(s > next) || s < floor) continue;
      bool apart = true;
      for (int q = 0; q < count; ++q) apart = apart && std::abs(k - peaks[q]) >= p_.peak_separation;
      if (apart) {
        next = s;
        next_k = k;
      }
    }
    if (next < 0.0) break;
    peaks[count++] = next_k;
  }
  return count;
}

void ScanMatcher::heading_scores(const SlamMap& map, const Pose2& start, int steps, double* scores) {
  steps = std::clamp(steps, 0, kMaxHeadingSteps);
  const std::size_t stride = static_cast<std::size_t>(p_.rotation_search_stride < 1 ? 1 : p_.rotation_search_stride);
  const std::size_t n = static_cast<std::size_t>(2 * steps + 1);
  const GridGeometry& g = map.geometry();
  const BeamScorer<MatchTerms::kScore> scorer{g.resolution * g.resolution, 1.0 / p_.sigma, 1.0 / p_.likelihood_sigma,
                                              p_.null_likelihood};
  // frame_of() of each heading: the start's position, the heading's cosine and sine.
  const Frame at = frame_of(g, start);
  for (int k = -steps; k <= steps; ++k) {
    const double theta = k == 0 ? start.theta : normalize_angle(start.theta + k * p_.rotation_search_step);
    const std::size_t j = static_cast<std::size_t>(steps + k);
    heading_turns_[j] = {std::cos(theta), std::sin(theta)};
    heading_results_[j] = MatchResult{};
  }
  if (!is_far(at)) {
    const int kernel = p_.kernel;
    Reader reader{map.patches()};
    for (std::size_t i = 0; i < count_; i += stride) {
      if (!kept_[i]) continue;
      const Beam& b = beams_[i];
      // The beam at every heading in turn: a near beam's endpoint stays in its cell for several
      // headings, and then its candidates, read once, serve them all.
      std::size_t found = 0;
      bool read = false;
      int read_at[4] = {0, 0, 0, 0};  // the endpoint cell and the back offset they were read for
      for (std::size_t j = 0; j < n; ++j) {
        const BeamCells e = beam_cells(Frame{at.px, at.py, heading_turns_[j][0], heading_turns_[j][1]}, b);
        if (!read || e.hx != read_at[0] || e.hy != read_at[1] || e.ox != read_at[2] || e.oy != read_at[3]) {
          found = 0;
          for_each_candidate(reader, kernel, e.hx, e.hy, e.ox, e.oy,
                             [&](double mx, double my) { candidate_means_[found++] = {mx, my}; });
          read = true;
          read_at[0] = e.hx;
          read_at[1] = e.hy;
          read_at[2] = e.ox;
          read_at[3] = e.oy;
        }
        double best = kNoMatch, best_x = 0.0, best_y = 0.0;
        for (std::size_t q = 0; q < found; ++q) {
          take_nearer(e.gx, e.gy, candidate_means_[q][0], candidate_means_[q][1], best, best_x, best_y);
        }
        scorer.add(heading_results_[j], best);
      }
    }
  }
  for (std::size_t j = 0; j < n; ++j) scores[j] = heading_results_[j].score;
}

Pose2 ScanMatcher::optimize(const SlamMap& map, const Pose2& start, double rotation_range, MatchResult& best,
                            std::uint32_t& evaluations, bool hill_climb) {
  evaluations = 0;
  // The start turned by k heading-search steps.
  const auto turned = [&](int k) {
    return Pose2{start.x, start.y, normalize_angle(start.theta + k * p_.rotation_search_step)};
  };
  int peaks[kMaxHeadingPeaks] = {0};
  int count = 1;
  if (rotation_range > 0.0 && p_.rotation_search_step > 0.0) {
    const int steps = static_cast<int>(std::fmin(rotation_range / p_.rotation_search_step, kMaxHeadingSteps));
    double scores[2 * kMaxHeadingSteps + 1];  // turned(k) at scores[steps + k] (the start itself at k = 0)
    heading_scores(map, start, steps, scores);
    evaluations += static_cast<std::uint32_t>(2 * steps + 1);
    int best_k = 0;
    // Outward from the start, so that among equal scores the smallest correction wins.
    for (int k = 1; k <= steps; ++k) {
      for (const int sign : {1, -1}) {
        const int j = sign * k;
        if (scores[steps + j] > scores[steps + best_k]) best_k = j;
      }
    }
    count = heading_peaks(scores, steps, best_k, peaks);
    if (p_.climb_start_heading) {
      bool near = false;
      for (int q = 0; q < count; ++q) near = near || std::abs(peaks[q]) < p_.peak_separation;
      if (!near && count < kMaxHeadingPeaks) peaks[count++] = 0;
    }
  }
  peaks_low_ = peaks_high_ = 0.0;
  for (int q = 0; q < count; ++q) {
    peaks_low_ = std::fmin(peaks_low_, peaks[q] * p_.rotation_search_step);
    peaks_high_ = std::fmax(peaks_high_, peaks[q] * p_.rotation_search_step);
  }
  Pose2 pose = climb_and_align(map, turned(peaks[0]), best, evaluations, hill_climb);
  if (count == 1) return pose;
  ++second_starts_;
  // Judged on every beam with the wide kernel, each right after its alignment (the cache is
  // anchored there).
  double fit = evaluate_cached(map, pose, 1, MatchTerms::kScore).score;
  ++evaluations;
  int winner = 0;
  for (int q = 1; q < count; ++q) {
    MatchResult other;
    const Pose2 alt = climb_and_align(map, turned(peaks[q]), other, evaluations, hill_climb);
    const double alt_fit = evaluate_cached(map, alt, 1, MatchTerms::kScore).score;
    ++evaluations;
    if (alt_fit > fit) {
      fit = alt_fit;
      best = other;
      pose = alt;
      winner = q;
    }
  }
  if (winner != 0) ++second_wins_;
  if (winner != count - 1) anchor(map, pose);  // callers expect the cache near the returned pose
  return pose;
}

}  // namespace core
