#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "core/math/rng.hpp"
#include "core/slam/scan_matcher.hpp"
#include "sim_hal/robot/sim_laser.hpp"
#include "tests/support/box_world.hpp"
#include "tests/support/laser_scans.hpp"
#include "tests/support/reference_slam_map.hpp"

namespace {
// A 12 m x 8 m room with an inner wall stub and two boxes.
test_support::BoxWorld room_world() {
  test_support::BoxWorld w(240, 160);
  w.box(120, 4, 124, 70).box(40, 100, 60, 120).box(180, 30, 190, 60);
  return w;
}

struct MatcherFixture {
  test_support::BoxWorld room = room_world();
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{8} << 20);
  core::Arena arena{buffer};
  core::SlamPatchPool pool;
  core::SlamMap map;
  sim::SimLaser laser;
  MatcherFixture() {
    REQUIRE(pool.init(arena, 128, core::SlamCell{}, "t") == core::Status::kOk);
    core::GridGeometry mg = room.g;
    mg.width = 256;
    REQUIRE(map.init(arena, pool, mg) == core::Status::kOk);
    sim::LaserSpec spec = sim::LaserSpec::sick_lms();
    spec.fov_deg = 360.0;
    spec.beams = 361;
    spec.dropout_probability = 0.0;
    REQUIRE(laser.init(room.view(), spec, 7, {}));
  }
  // The map from scans at three poses; returns the time of the next scan.
  hal::TimeUs build_map() {
    hal::TimeUs t = 0;
    for (const core::Pose2& p : {core::Pose2{3.0, 4.0, 0.0}, core::Pose2{5.0, 3.0, 1.0}, core::Pose2{8.0, 5.0, -2.0}}) {
      map.integrate(scan_at(p, t), p, {});
      t += 200'000;
    }
    return t;
  }
  hal::LaserScan scan_at(const core::Pose2& p, hal::TimeUs t) {
    laser.tick(t, p);
    hal::LaserScan s;
    REQUIRE(laser.read(t, s) == hal::ReadStatus::kOk);
    return s;
  }
};

// Seeded starts around a true pose: `count` of them, Gaussian with these sigmas.
struct Perturbation {
  int count;
  double xy, theta;  // m, rad
};

// Both matchers optimised from the same seeded starts around each of three true poses in the
// fixture's room, whose map this builds first. visit(truth, start, a's pose, a's evaluations,
// b's pose, b's evaluations) for each start; a runs first.
template <class Visit>
void optimize_both_from_perturbed_starts(MatcherFixture& f, core::ScanMatcher& a, core::ScanMatcher& b,
                                         std::uint64_t seed, Perturbation spread, double rotation_range, Visit&& visit) {
  hal::TimeUs t = f.build_map();
  core::Rng rng(seed);
  for (const core::Pose2& truth : {core::Pose2{6.0, 4.5, 0.3}, core::Pose2{4.0, 5.5, -1.2}, core::Pose2{9.0, 3.0, 2.5}}) {
    const hal::LaserScan scan = f.scan_at(truth, t);
    t += 200'000;
    a.prepare(scan, {}, 0.05);
    b.prepare(scan, {}, 0.05);
    for (int k = 0; k < spread.count; ++k) {
      const core::Pose2 start{truth.x + spread.xy * rng.gaussian(), truth.y + spread.xy * rng.gaussian(),
                              truth.theta + spread.theta * rng.gaussian()};
      core::MatchResult r;
      std::uint32_t a_evals = 0, b_evals = 0;
      const core::Pose2 pa = a.optimize(f.map, start, rotation_range, r, a_evals);
      const core::Pose2 pb = b.optimize(f.map, start, rotation_range, r, b_evals);
      visit(truth, start, pa, a_evals, pb, b_evals);
    }
  }
}
// After a second start was climbed (`won`: it beat the first): the fit never drops, a win raises
// it, and otherwise the result is the first start's, unchanged.
void check_second_start(bool won, double fit_first, double fit_both, const core::Pose2& first, const core::Pose2& both) {
  CHECK(fit_both >= fit_first);
  if (won) {
    CHECK(fit_both > fit_first);
  } else {
    CHECK(both.x == first.x);
    CHECK(both.theta == first.theta);
  }
}
}  // namespace

TEST_CASE("scan matcher recovers known offsets on synthetic scans", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  core::ScanMatcher matcher;
  const core::Pose2 truth{6.0, 4.5, 0.3};
  const hal::LaserScan scan = f.scan_at(truth, t);
  matcher.prepare(scan, {}, 0.05);
  const core::Pose2 offsets[] = {{0.08, -0.05, 0.04}, {-0.1, 0.1, -0.05}, {0.0, 0.0, 0.08}, {0.12, 0.0, 0.0}};
  for (const core::Pose2& o : offsets) {
    const core::Pose2 start{truth.x + o.x, truth.y + o.y, truth.theta + o.theta};
    core::MatchResult r;
    std::uint32_t evals = 0;
    const core::Pose2 found = matcher.optimize(f.map, start, 0.2, r, evals);
    INFO("offset " << o.x << " " << o.y << " " << o.theta << " -> found " << found.x - truth.x << " "
                   << found.y - truth.y << " " << found.theta - truth.theta << " evals " << evals << " matched "
                   << r.matched << "/" << r.used);
    // GMapping's score is nearly flat inside a cell (sigma = 0.05 m^2), so hill climbing stops
    // within about half a cell; the proposal's sampling refines from there.
    CHECK(std::hypot(found.x - truth.x, found.y - truth.y) < 0.035);
    CHECK(std::abs(core::normalize_angle(found.theta - truth.theta)) < 0.01);
    CHECK_FALSE(matcher.failed(r));
  }
}

TEST_CASE("scan matcher: endpoint thinning keeps one beam per spacing and counts the beams each stands for", "[matcher]") {
  // 181 beams 1 degree apart, all ending on a circle around the sensor: consecutive endpoints lie
  // 2 r sin(0.5 deg) apart, 1.75 cm at r = 1 m and 5.2 cm at 3 m.
  const auto circle = [](float r) {
    return test_support::uniform_scan(static_cast<float>(-M_PI / 2), static_cast<float>(M_PI / 180), 0.1f, 30.0f, 181, r);
  };
  core::ScanMatcherParams one_cell;
  one_cell.min_endpoint_spacing = 0.05;
  core::ScanMatcher thinned(one_cell);
  core::ScanMatcherParams every_beam;
  every_beam.min_endpoint_spacing = 0.0;
  core::ScanMatcher all(every_beam);

  hal::LaserScan near = circle(1.0f);
  thinned.prepare(near, {}, 0.05);
  all.prepare(near, {}, 0.05);
  CHECK(all.kept_beams() == 181);
  CHECK(all.beams_per_kept() == 1.0);
  // Every third beam: 2 sin(1.5 deg) = 5.24 cm is the first chord of at least 5 cm. The others
  // stay prepared (for the surface normals) but out of every evaluation.
  CHECK(thinned.beams() == 181);
  CHECK(thinned.kept_beams() == 61);
  CHECK(thinned.beams_per_kept() == Approx(181.0 / 61.0));

  // Beams the match cannot use count for nothing: a NaN, one at the range limit, one too close.
  near.ranges[10] = std::numeric_limits<float>::quiet_NaN();
  near.ranges[20] = near.range_max;
  near.ranges[30] = 0.05f;
  all.prepare(near, {}, 0.05);
  CHECK(all.beams() == 178);
  CHECK(all.kept_beams() == 178);

  const hal::LaserScan far = circle(3.0f);
  thinned.prepare(far, {}, 0.05);
  CHECK(thinned.kept_beams() == 181);  // 5.24 cm apart: every beam stays
  CHECK(thinned.beams_per_kept() == 1.0);

  // A scan matched with thinning scores only the kept beams.
  MatcherFixture f;
  const hal::TimeUs t = f.build_map();
  const core::Pose2 truth{6.0, 4.5, 0.3};
  const hal::LaserScan room = f.scan_at(truth, t);
  thinned.prepare(room, {}, 0.05);
  all.prepare(room, {}, 0.05);
  REQUIRE(thinned.kept_beams() < all.kept_beams());
  CHECK(thinned.evaluate(f.map, truth, 1, core::MatchTerms::kScore).used == thinned.kept_beams());
  CHECK(all.evaluate(f.map, truth, 1, core::MatchTerms::kScore).used == all.kept_beams());
  core::MatchResult r;
  std::uint32_t evals = 0;
  const core::Pose2 found = thinned.optimize(f.map, {truth.x + 0.08, truth.y - 0.05, truth.theta + 0.04}, 0.2, r, evals);
  // The alignment, whose counts optimize() reports, takes every beam: aligned on the kept ones,
  // the point-to-point pull of each group's first beam cost the perturbed FHW.
  CHECK(r.used == thinned.beams());
  CHECK(std::hypot(found.x - truth.x, found.y - truth.y) < 0.035);
  CHECK(std::abs(core::normalize_angle(found.theta - truth.theta)) < 0.01);
}

TEST_CASE("scan matcher: the sharp-kernel alignment lands closer to the truth than the wide climb", "[matcher]") {
  MatcherFixture f;
  core::ScanMatcherParams wide_only;
  wide_only.refine_sigma = 0.0;
  core::ScanMatcher wide(wide_only);
  core::ScanMatcher refined;  // defaults: the wide climb, then the sharp-kernel alignment
  REQUIRE(refined.params().refine_sigma > 0.0);
  double wide_sum = 0.0, refined_sum = 0.0, refined_worst = 0.0, refined_worst_theta = 0.0;
  int trials = 0;
  optimize_both_from_perturbed_starts(
      f, wide, refined, 11, {8, 0.06, 0.03}, 0.1,
      [&](const core::Pose2& truth, const core::Pose2&, const core::Pose2& a, std::uint32_t, const core::Pose2& b,
          std::uint32_t) {
        const double eb = std::hypot(b.x - truth.x, b.y - truth.y);
        wide_sum += std::hypot(a.x - truth.x, a.y - truth.y);
        refined_sum += eb;
        refined_worst = std::max(refined_worst, eb);
        refined_worst_theta = std::max(refined_worst_theta, std::abs(core::normalize_angle(b.theta - truth.theta)));
        ++trials;
      });
  INFO("mean position error: wide " << wide_sum / trials << " m, refined " << refined_sum / trials << " m; refined worst "
                                     << refined_worst << " m, " << refined_worst_theta << " rad");
  // (Measured: wide 26 mm mean; aligned 3.5 mm mean, 6.9 mm / 2.3 mrad worst; point-to-point
  // alignment: 4.0 mm, 11.7 mm / 3.7 mrad.)
  CHECK(refined_sum < 0.25 * wide_sum);
  CHECK(refined_sum / trials < 0.006);
  CHECK(refined_worst < 0.02);
  CHECK(refined_worst_theta < 0.005);
}

TEST_CASE("scan matcher: the point-to-line alignment settles in fewer passes than point-to-point, as close", "[matcher]") {
  MatcherFixture f;
  core::ScanMatcherParams to_points;
  to_points.refine_to_lines = false;
  to_points.refine_tolerance = 1e-4;  // what point-to-point needs (scan_matcher.hpp)
  to_points.refine_angular_tolerance = 1e-4;
  core::ScanMatcher points(to_points);
  core::ScanMatcher lines;
  REQUIRE(lines.params().refine_to_lines);
  double points_error = 0.0, lines_error = 0.0;
  std::uint32_t points_evals = 0, lines_evals = 0;
  optimize_both_from_perturbed_starts(
      f, points, lines, 5, {8, 0.06, 0.03}, 0.0,
      [&](const core::Pose2& truth, const core::Pose2&, const core::Pose2& a, std::uint32_t a_evals, const core::Pose2& b,
          std::uint32_t b_evals) {
        points_error += std::hypot(a.x - truth.x, a.y - truth.y);
        lines_error += std::hypot(b.x - truth.x, b.y - truth.y);
        points_evals += a_evals;
        lines_evals += b_evals;
      });
  INFO("point-to-point: " << points_error / 24 << " m mean, " << points_evals << " evaluations; point-to-line: "
                          << lines_error / 24 << " m, " << lines_evals << " evaluations");
  // (Measured: 4.9 mm in 1130 evaluations against 3.9 mm in 1012, climbs included.)
  CHECK(lines_evals < points_evals);
  CHECK(lines_error <= points_error);
}

TEST_CASE("scan matcher: in a featureless corridor the point-to-line alignment fixes the cross-track offset and stays finite", "[matcher]") {
  // 60 m x 2 m: beyond the 30 m usable range no corridor end is seen, so every normal points
  // across and motion along the corridor is pinned only by refine_along's point-to-point share.
  test_support::BoxWorld corridor(1200, 40);
  std::vector<std::byte> buffer(std::size_t{8} << 20);
  core::Arena arena{buffer};
  core::SlamPatchPool pool;
  core::SlamMap map;
  REQUIRE(pool.init(arena, 128, core::SlamCell{}, "t") == core::Status::kOk);
  core::GridGeometry mg = corridor.g;
  mg.width = 1216;
  mg.height = 64;
  REQUIRE(map.init(arena, pool, mg) == core::Status::kOk);
  sim::SimLaser laser;
  sim::LaserSpec spec = sim::LaserSpec::sick_lms();
  spec.dropout_probability = 0.0;
  REQUIRE(laser.init(corridor.view(), spec, 3, {}));
  hal::TimeUs t = 0;
  const auto scan_at = [&](const core::Pose2& p) {
    laser.tick(t, p);
    hal::LaserScan s;
    REQUIRE(laser.read(t, s) == hal::ReadStatus::kOk);
    t += 200'000;
    return s;
  };
  for (const double x : {26.0, 28.0, 30.0, 32.0, 34.0}) {
    const core::Pose2 p{x, 1.0, 0.0};
    map.integrate(scan_at(p), p, {});
  }
  const core::Pose2 truth{30.2, 1.0, 0.0};
  const hal::LaserScan scan = scan_at(truth);
  for (const double along : {core::ScanMatcherParams{}.refine_along, 0.0}) {  // the default, and none
    core::ScanMatcherParams params;
    params.refine_along = along;
    core::ScanMatcher matcher(params);
    matcher.prepare(scan, {}, 0.05);
    core::MatchResult r;
    std::uint32_t evals = 0;
    const core::Pose2 found = matcher.optimize(map, {truth.x + 0.02, truth.y + 0.04, truth.theta + 0.02}, 0.0, r, evals);
    INFO("refine_along " << along << ": off by " << found.x - truth.x << " " << found.y - truth.y << " "
                         << found.theta - truth.theta);
    REQUIRE(std::isfinite(found.x));
    REQUIRE(std::isfinite(found.y));
    REQUIRE(std::isfinite(found.theta));
    CHECK(std::abs(found.y - truth.y) < 0.01);
    CHECK(std::abs(core::normalize_angle(found.theta - truth.theta)) < 0.005);
    CHECK(std::abs(found.x - truth.x) < 0.15);
  }
}

TEST_CASE("scan matcher: the alignment started at the true pose stays there", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  core::ScanMatcher matcher;
  for (const core::Pose2& truth : {core::Pose2{6.0, 4.5, 0.3}, core::Pose2{4.0, 5.5, -1.2}, core::Pose2{9.0, 3.0, 2.5}}) {
    const hal::LaserScan scan = f.scan_at(truth, t);
    t += 200'000;
    matcher.prepare(scan, {}, 0.05);
    core::MatchResult r;
    std::uint32_t evals = 0;
    // No heading search and a climb that finds nothing better: what moves is the alignment.
    const core::Pose2 found = matcher.optimize(f.map, truth, 0.0, r, evals);
    INFO("from the truth " << truth.x << " " << truth.y << " -> off by " << found.x - truth.x << " "
                           << found.y - truth.y << " " << found.theta - truth.theta << " after " << evals << " evaluations");
    CHECK(std::hypot(found.x - truth.x, found.y - truth.y) < 0.01);  // the map and scan carry range noise
    CHECK(std::abs(core::normalize_angle(found.theta - truth.theta)) < 0.003);
    CHECK(r.matched > r.used / 2);
  }
}

TEST_CASE("scan matcher: a scan with a sixth of its beams on the mapped walls still matches", "[matcher]") {
  // Sparse logs (MIT Killian: a scan every 1.1 m) enter unmapped corridors with 10-20 % of the
  // beams on known walls; falling back to the odometry there scattered the particles' headings
  // by 0.3-0.6 rad, and the maps kept the error (docs/benchmarks/slam.md).
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  const core::Pose2 truth{6.0, 4.5, 0.3};
  hal::LaserScan scan = f.scan_at(truth, t);
  // Five beams of six end halfway: in free space, where the map has no wall to pair with.
  for (std::size_t i = 0; i < scan.beam_count; ++i) {
    if (i % 6 != 0) scan.ranges[i] *= 0.5f;
  }
  core::ScanMatcher matcher;
  matcher.prepare(scan, {}, 0.05);
  const core::Pose2 start{truth.x + 0.06, truth.y - 0.04, truth.theta + 0.05};
  core::MatchResult r;
  std::uint32_t evals = 0;
  const core::Pose2 found = matcher.optimize(f.map, start, 0.2, r, evals);
  INFO("matched " << r.matched << " of " << r.used << "; off by " << std::hypot(found.x - truth.x, found.y - truth.y)
                  << " m, " << found.theta - truth.theta << " rad");
  core::ScanMatcherParams old_threshold;
  old_threshold.min_matched_fraction = 0.25;
  REQUIRE(core::ScanMatcher(old_threshold).failed(r));  // the regime the old threshold gave up on
  CHECK_FALSE(matcher.failed(r));
  CHECK(std::hypot(found.x - truth.x, found.y - truth.y) < 0.03);
  CHECK(std::abs(core::normalize_angle(found.theta - truth.theta)) < 0.01);
}

TEST_CASE("scan matcher: the alignment never moves the pose beyond its bounds", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  const core::Pose2 truth{6.0, 4.5, 0.3};
  const hal::LaserScan scan = f.scan_at(truth, t);
  // A climb that cannot move (micrometre steps), so what moves the pose is the alignment.
  core::ScanMatcherParams still;
  still.linear_step = 1e-6;
  still.angular_step = 1e-6;
  core::ScanMatcherParams bounded = still;
  bounded.refine_max_shift = 0.015;
  bounded.refine_max_turn = 0.005;
  core::ScanMatcher free_matcher(still), bounded_matcher(bounded);
  free_matcher.prepare(scan, {}, 0.05);
  bounded_matcher.prepare(scan, {}, 0.05);
  for (const core::Pose2& o : {core::Pose2{0.04, -0.02, 0.0}, core::Pose2{-0.035, 0.0, 0.01}, core::Pose2{0.0, 0.04, -0.01}}) {
    const core::Pose2 start{truth.x + o.x, truth.y + o.y, truth.theta + o.theta};
    core::MatchResult r;
    std::uint32_t evals = 0;
    const core::Pose2 unbounded = free_matcher.optimize(f.map, start, 0.0, r, evals);
    const core::Pose2 held = bounded_matcher.optimize(f.map, start, 0.0, r, evals);
    INFO("offset " << o.x << " " << o.y << " " << o.theta << ": unbounded alignment ends "
                   << std::hypot(unbounded.x - truth.x, unbounded.y - truth.y) << " m from the truth, the bounded one "
                   << std::hypot(held.x - start.x, held.y - start.y) << " m from its start");
    // The default bounds (0.3 m, 0.2 rad) let the alignment reach the truth from here ...
    CHECK(std::hypot(unbounded.x - truth.x, unbounded.y - truth.y) < 0.01);
    // ... the tight ones stop it on the way, never past them.
    CHECK(std::hypot(held.x - start.x, held.y - start.y) <= bounded.refine_max_shift + 1e-5);
    CHECK(std::abs(core::normalize_angle(held.theta - start.theta)) <= bounded.refine_max_turn + 1e-5);
    CHECK(std::hypot(held.x - truth.x, held.y - truth.y) > 0.015);
  }
}

TEST_CASE("scan matcher: other heading peaks are climbed too, and the best fit on every beam wins", "[matcher]") {
  MatcherFixture f;
  core::ScanMatcherParams one_peak;
  one_peak.heading_peaks = 1;
  one_peak.climb_start_heading = false;  // the coarse search's peaks only (the next test adds the start's)
  core::ScanMatcherParams many_peaks = one_peak;
  many_peaks.heading_peaks = core::ScanMatcher::kMaxHeadingPeaks;
  many_peaks.peak_ratio = 0.01;  // every other local maximum qualifies
  core::ScanMatcher single(one_peak), many(many_peaks);
  int wins = 0;
  std::uint64_t won_before = 0;
  optimize_both_from_perturbed_starts(
      f, single, many, 3, {6, 0.05, 0.2}, 0.35,
      [&](const core::Pose2&, const core::Pose2& start, const core::Pose2& a, std::uint32_t e1, const core::Pose2& b,
          std::uint32_t e2) {
        const double fit_a = single.evaluate(f.map, a).score, fit_b = many.evaluate(f.map, b).score;
        INFO("start " << start.x << " " << start.y << " " << start.theta << ": one peak " << fit_a << ", many " << fit_b);
        CHECK(e2 > e1);
        const bool won = many.second_wins() > won_before;
        check_second_start(won, fit_a, fit_b, a, b);
        wins += won ? 1 : 0;
        won_before = many.second_wins();
      });
  CHECK(many.second_starts() == 18);
  CHECK(single.second_starts() == 0);
  INFO("another peak won " << wins << " of " << many.second_starts());
  CHECK(many.second_wins() == static_cast<std::uint64_t>(wins));
}

TEST_CASE("scan matcher: the start's own heading is climbed too when no peak lies near it, and the better fit wins",
          "[matcher]") {
  MatcherFixture f;
  core::ScanMatcherParams coarse_only;
  coarse_only.heading_peaks = 1;
  coarse_only.climb_start_heading = false;
  core::ScanMatcherParams with_start = coarse_only;
  with_start.climb_start_heading = true;
  core::ScanMatcher without(coarse_only), with(with_start);
  // Starts 0.1-0.3 rad off, so the coarse search's single peak usually lies away from the start's
  // heading; the start's own heading is then climbed as well, from the same position.
  int far_peaks = 0, start_wins = 0;
  std::uint64_t starts_before = 0, wins_before = 0;
  optimize_both_from_perturbed_starts(
      f, without, with, 5, {8, 0.05, 0.2}, 0.35,
      [&](const core::Pose2& truth, const core::Pose2& start, const core::Pose2& a, std::uint32_t e1,
          const core::Pose2& b, std::uint32_t e2) {
        const double fit_a = without.evaluate(f.map, a).score, fit_b = with.evaluate(f.map, b).score;
        INFO("start " << start.x << " " << start.y << " " << start.theta << ": coarse peak " << fit_a << ", with the start "
                      << fit_b);
        const bool climbed = with.second_starts() > starts_before;
        if (!climbed) {
          // The peak lay within peak_separation of the start: nothing changes.
          CHECK(e2 == e1);
          CHECK(b.x == a.x);
          CHECK(b.theta == a.theta);
        } else {
          ++far_peaks;
          CHECK(e2 > e1);
          const bool won = with.second_wins() > wins_before;
          check_second_start(won, fit_a, fit_b, a, b);
          start_wins += won ? 1 : 0;
        }
        // Either way the match ends near the truth in this well-mapped room.
        CHECK(std::abs(core::normalize_angle(b.theta - truth.theta)) < 0.05);
        starts_before = with.second_starts();
        wins_before = with.second_wins();
      });
  INFO("the start's heading was climbed " << far_peaks << " times and won " << start_wins);
  CHECK(without.second_starts() == 0);
  CHECK(with.second_starts() == static_cast<std::uint64_t>(far_peaks));
  CHECK(far_peaks > 0);
}

TEST_CASE("scan matcher: a heading 0.6 rad off is recovered by the 0.8 rad search of a turn", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  core::ScanMatcher matcher;
  int recovered = 0;
  for (const core::Pose2& truth : {core::Pose2{6.0, 4.5, 0.3}, core::Pose2{4.0, 5.5, -1.2}, core::Pose2{9.0, 3.0, 2.5}}) {
    const hal::LaserScan scan = f.scan_at(truth, t);
    t += 200'000;
    matcher.prepare(scan, {}, 0.05);
    for (const double offset : {0.6, -0.6}) {
      const core::Pose2 start{truth.x + 0.03, truth.y - 0.03, truth.theta + offset};
      core::MatchResult r;
      std::uint32_t evals = 0;
      const core::Pose2 wide = matcher.optimize(f.map, start, 0.8, r, evals);
      INFO("truth heading " << truth.theta << " offset " << offset << ": off by "
                            << core::normalize_angle(wide.theta - truth.theta));
      CHECK(std::abs(core::normalize_angle(wide.theta - truth.theta)) < 0.01);
      CHECK(std::hypot(wide.x - truth.x, wide.y - truth.y) < 0.035);
      recovered += std::abs(core::normalize_angle(wide.theta - truth.theta)) < 0.01 ? 1 : 0;
    }
  }
  CHECK(recovered == 6);
}

namespace {
// The matcher's scoring written out plainly (metric units, one beam at a time, every cell read
// through the map), as the reference the optimised evaluation must reproduce.
core::MatchResult reference_evaluate(const core::SlamMap& map, const hal::LaserScan& scan,
                                     const core::ScanMatcherParams& p, const core::Pose2& pose) {
  core::MatchResult out;
  const core::GridGeometry& g = map.geometry();
  const auto full = [&](core::CellIndex c) {
    const core::SlamCell s = map.cell(c);
    const float fullness = static_cast<float>(core::kDefaultFullness);
    return s.visits != 0 && static_cast<float>(s.hits) > fullness * static_cast<float>(s.visits);
  };
  for (std::size_t i = 0; i < scan.beam_count; ++i) {
    const double r = scan.ranges[i];
    if (!scan.valid[i] || !std::isfinite(r) || r < scan.range_min || r <= g.resolution || r >= scan.range_max ||
        r > p.usable_range) {
      continue;
    }
    const double a = pose.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const double hx = pose.x + r * std::cos(a), hy = pose.y + r * std::sin(a);
    const double back = r - g.resolution;
    const core::CellIndex hit = g.cell_of(hx, hy);
    const core::CellIndex free = g.cell_of(pose.x + back * std::cos(a), pose.y + back * std::sin(a));
    double best = 1e300;
    for (int dy = -p.kernel; dy <= p.kernel; ++dy) {
      for (int dx = -p.kernel; dx <= p.kernel; ++dx) {
        const core::CellIndex c{hit.x + dx, hit.y + dy};
        if (!full(c) || full({c.x + free.x - hit.x, c.y + free.y - hit.y})) continue;
        double mx = 0.0, my = 0.0;
        map.cell_mean(c, map.cell(c), mx, my);
        best = std::min(best, (hx - mx) * (hx - mx) + (hy - my) * (hy - my));
      }
    }
    ++out.used;
    if (best < 1e300) {
      ++out.matched;
      out.score += std::exp(-best / p.sigma);
      out.log_likelihood += -best / p.likelihood_sigma;
    } else {
      out.log_likelihood += p.null_likelihood;
    }
  }
  return out;
}
}  // namespace

TEST_CASE("scan matcher evaluation agrees with the plain reference, the window cache and the lanes change nothing", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  const core::Pose2 truth{6.0, 4.5, 0.3};
  const hal::LaserScan scan = f.scan_at(truth, t);
  // The default (kernel 1, margin 1) and the other shapes the cache's 8 x 8 bitboard holds
  // (kernel + margin <= 2); beyond it (1 + 2) the matcher keeps no cache and reads the map.
  // Every beam (the plain reference's model) and thinned (the default): the cache and the lanes
  // must change nothing either way.
  for (const double spacing : {0.0, core::ScanMatcherParams{}.min_endpoint_spacing})
  for (const auto& [kernel, margin] : {std::pair{1, 1}, std::pair{0, 2}, std::pair{2, 0}, std::pair{0, 0}, std::pair{1, 2}}) {
    INFO("spacing " << spacing << " kernel " << kernel << " margin " << margin);
    core::ScanMatcherParams params;
    params.min_endpoint_spacing = spacing;
    params.kernel = kernel;
    params.cache_margin = margin;
    core::ScanMatcher matcher(params);
    REQUIRE(matcher.init(f.arena) == core::Status::kOk);
    matcher.prepare(scan, {}, 0.05);
    core::Rng rng(11);
    std::size_t cached_beams = 0, total_beams = 0;
    for (int a = 0; a < 20; ++a) {
      // Anchors up to 10 cm / 0.05 rad from the truth, poses up to 2 cells / 0.03 rad from the
      // anchor (some beams inside the cache, some outside).
      const core::Pose2 anchor{truth.x + 0.1 * (2 * rng.uniform() - 1), truth.y + 0.1 * (2 * rng.uniform() - 1),
                               truth.theta + 0.05 * (2 * rng.uniform() - 1)};
      matcher.anchor(f.map, anchor);
      std::array<core::Pose2, 30> poses;
      for (core::Pose2& x : poses) {
        x = {anchor.x + 0.1 * (2 * rng.uniform() - 1), anchor.y + 0.1 * (2 * rng.uniform() - 1),
             anchor.theta + 0.03 * (2 * rng.uniform() - 1)};
      }
      // The batched evaluation, in lanes, for every choice of sums and a coarse stride; any
      // count of poses (a partial last batch).
      for (const core::MatchTerms terms : {core::MatchTerms::kBoth, core::MatchTerms::kScore, core::MatchTerms::kLikelihood}) {
        for (const std::size_t stride : {std::size_t{1}, std::size_t{2}}) {
          const std::size_t count = 30 - 7 * (stride - 1);
          std::array<core::MatchResult, 30> batch;
          matcher.evaluate_cached(f.map, {poses.data(), count}, stride, terms, {batch.data(), count});
          for (std::size_t j = 0; j < count; ++j) {
            const core::MatchResult one = matcher.evaluate_cached(f.map, poses[j], stride, terms);
            REQUIRE(batch[j].score == one.score);
            REQUIRE(batch[j].log_likelihood == one.log_likelihood);
            REQUIRE(batch[j].matched == one.matched);
            REQUIRE(batch[j].used == one.used);
            REQUIRE(batch[j].direct == one.direct);
          }
        }
      }
      for (const core::Pose2& x : poses) {
        const core::MatchResult direct = matcher.evaluate(f.map, x);
        const core::MatchResult cached = matcher.evaluate_cached(f.map, x);
        // The cache only decides where cells are read from: bit-identical results.
        REQUIRE(cached.score == direct.score);
        REQUIRE(cached.log_likelihood == direct.log_likelihood);
        REQUIRE(cached.matched == direct.matched);
        if (spacing == 0.0) {
          // The optimised arithmetic (cell units, tabulated fullness, polynomial exp) against the
          // plain one: the same beams match (up to an endpoint exactly on a cell border), the
          // same values to rounding.
          const core::MatchResult ref = reference_evaluate(f.map, scan, matcher.params(), x);
          CHECK(std::abs(static_cast<double>(direct.matched) - static_cast<double>(ref.matched)) <= 1.0);
          CHECK(direct.used == ref.used);
          CHECK(direct.score == Approx(ref.score).epsilon(1e-3));
          CHECK(direct.log_likelihood == Approx(ref.log_likelihood).epsilon(1e-3));
        } else {
          CHECK(direct.used == matcher.kept_beams());
        }
        cached_beams += cached.used - cached.direct;
        total_beams += cached.used;
      }
    }
    if (kernel + margin <= 2) {
      // Both paths were exercised (without a margin only poses in the anchor's endpoint cells
      // are cached).
      CHECK(cached_beams > (margin > 0 ? total_beams / 4 : 0));
      CHECK(cached_beams < total_beams);
    } else {
      CHECK(cached_beams == 0);
    }
  }
}

TEST_CASE("scan matcher: the heading search's scores are its evaluations, bit for bit", "[matcher]") {
  MatcherFixture f;
  hal::TimeUs t = f.build_map();
  const core::Pose2 truth{6.0, 4.5, 0.3};
  const hal::LaserScan scan = f.scan_at(truth, t);
  core::Rng rng(9);
  // The default search (every 4th beam, 1-degree steps), every beam, and a wider kernel.
  for (const auto& [stride, kernel] : {std::pair{4, 1}, std::pair{1, 1}, std::pair{4, 2}}) {
    core::ScanMatcherParams params;
    params.rotation_search_stride = stride;
    params.kernel = kernel;
    core::ScanMatcher matcher(params);
    matcher.prepare(scan, {}, 0.05);
    for (int trial = 0; trial < 4; ++trial) {
      const core::Pose2 start{truth.x + 0.1 * (2 * rng.uniform() - 1), truth.y + 0.1 * (2 * rng.uniform() - 1),
                              truth.theta + 0.5 * (2 * rng.uniform() - 1)};
      const int steps = trial == 0 ? core::ScanMatcher::kMaxHeadingSteps : 20 + 10 * trial;
      double scores[2 * core::ScanMatcher::kMaxHeadingSteps + 1];
      matcher.heading_scores(f.map, start, steps, scores);
      double best = 0.0;
      for (int k = -steps; k <= steps; ++k) {
        const core::Pose2 turned{start.x, start.y,
                                 k == 0 ? start.theta
                                        : core::normalize_angle(start.theta + k * params.rotation_search_step)};
        INFO("stride " << stride << " kernel " << kernel << " heading step " << k);
        REQUIRE(scores[steps + k] ==
                matcher.evaluate(f.map, turned, static_cast<std::size_t>(stride), core::MatchTerms::kScore).score);
        best = std::max(best, scores[steps + k]);
      }
      CHECK(best > 0.0);
    }
    // Far outside the map nothing is seen, as by evaluate().
    double far_scores[3];
    matcher.heading_scores(f.map, {1e12, 0.0, 0.0}, 1, far_scores);
    CHECK(far_scores[0] == 0.0);
    CHECK(far_scores[2] == 0.0);
  }
}

TEST_CASE("slam map integration writes exactly the cells of the generic beam traversal and keeps the full-cell bits", "[matcher]") {
  MatcherFixture f;
  test_support::ReferenceSlamMap reference;
  REQUIRE(reference.map.init(f.arena, f.pool, f.map.geometry(), "t") == core::Status::kOk);
  std::size_t reference_refused = 0;
  hal::TimeUs t = 0;
  core::Rng rng(3);
  // Enough scans that visit counts saturate (255 -> halving) in the cells near the poses.
  for (int i = 0; i < 300; ++i) {
    const core::Pose2 p{3.0 + 6.0 * rng.uniform(), 2.0 + 4.0 * rng.uniform(), 6.28 * rng.uniform()};
    const hal::LaserScan scan = f.scan_at(p, t);
    t += 100'000;
    CHECK(f.map.integrate(scan, p, {}) == 0);
    reference_refused += reference.integrate(scan, p);
  }
  const core::GridGeometry& g = f.map.geometry();
  std::size_t differing = 0, saturated = 0, hit_cells = 0, full_cells = 0, wrong_bits = 0, hit_not_full = 0;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const core::SlamCell a = f.map.cell({x, y}), b = reference.map.get({x, y});
      if (a.hits != b.hits || a.visits != b.visits || a.mean_x != b.mean_x || a.mean_y != b.mean_y) ++differing;
      if (b.visits >= 128) ++saturated;
      if (b.hits > 0) ++hit_cells;
      // GMapping's test in float, written out: hits > fullness * visits.
      const bool full = b.visits != 0 && static_cast<float>(b.hits) > static_cast<float>(core::kDefaultFullness) *
                                                                          static_cast<float>(b.visits);
      const core::SlamPatchBits* bits = f.map.patches().patch_summary_of({x, y});
      const bool bit = bits != nullptr && ((bits->rows[static_cast<std::size_t>(y % 32)] >> (x % 32)) & 1u) != 0;
      full_cells += full;
      hit_not_full += b.hits > 0 && !full;
      wrong_bits += bit != full;
    }
  }
  CHECK(reference_refused == 0);
  CHECK(differing == 0);
  CHECK(wrong_bits == 0);
  CHECK(full_cells > 500);
  CHECK(hit_not_full > 0);  // cells that were hit, then passed often enough to count as free
  CHECK(saturated > 0);
  CHECK(hit_cells > 500);
}
