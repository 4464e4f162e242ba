// The particle filter's own properties: N_eff and low-variance resampling, refusal on a full
// pool with the estimate unchanged, determinism, and no allocation per update.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <set>
#include <vector>

#include "core/slam/rbpf.hpp"
#include "core/slam/resampling.hpp"
#include "firmware/alloc/alloc_counter.hpp"
#include "sim_hal/robot/sim_laser.hpp"
#include "tests/support/box_world.hpp"

namespace {
// A 20 m x 12 m room with a few obstacles, for scans the filter can match.
test_support::BoxWorld room_world() {
  test_support::BoxWorld w(400, 240);
  w.box(100, 4, 104, 120).box(250, 120, 254, 236).box(180, 40, 200, 60).box(60, 170, 75, 185);
  return w;
}

struct FilterRig {
  test_support::BoxWorld room = room_world();
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{64} << 20);
  core::Arena arena{buffer};
  std::unique_ptr<core::Rbpf> filter = std::make_unique<core::Rbpf>();
  sim::SimLaser laser;
  core::Rng noise{5};

  explicit FilterRig(std::size_t particles, std::size_t pool = 4096, double resample_threshold = 0.5,
                     bool match_gated = true, double observation_gain = 3.0,
                     core::RbpfParams::HeadingGuide heading_guide = core::RbpfParams{}.heading_guide,
                     double follower_retry_fit = core::RbpfParams{}.follower_retry_fit)
      : FilterRig(particles, [&](core::RbpfParams& p) {
          p.heading_guide = heading_guide;
          p.follower_retry_fit = follower_retry_fit;
          p.match_gated_scans = match_gated;
          p.observation_gain = observation_gain;
          p.resample_threshold = resample_threshold;
          p.patch_pool_size = pool;
        }) {}
  // The rig's parameters, changed by `tweak` before init.
  FilterRig(std::size_t particles, const std::function<void(core::RbpfParams&)>& tweak) {
    core::RbpfParams p;
    p.particles = particles;
    p.start = {2.0, 7.5, 0.0};
    p.map_geometry = {0.0, 0.0, 0.05, 512, 256};
    p.patch_pool_size = 4096;
    p.trajectory_nodes = 4096;
    p.linear_update = 0.5;
    tweak(p);
    REQUIRE(filter->init(arena, p) == core::Status::kOk);
    sim::LaserSpec spec = sim::LaserSpec::sick_lms();
    spec.dropout_probability = 0.0;
    REQUIRE(laser.init(room.view(), spec, 3, {}));
  }
  hal::LaserScan scan_at(const core::Pose2& p, hal::TimeUs t) {
    laser.tick(t, p);
    hal::LaserScan s;
    REQUIRE(laser.read(t, s) == hal::ReadStatus::kOk);
    return s;
  }
  // Drives along y = 7.5 (clear of every obstacle) with odometry that under-reports 5 % of the
  // distance and knows nothing of a small lateral weave.
  core::UpdateResult step(int i) {
    const core::Pose2 truth{2.0 + 0.6 * i, 7.5 + 0.1 * std::sin(i), 0.02 * i};
    const core::Pose2 odom{0.95 * 0.6 * i, 0.0, 0.02 * i};
    return filter->update(scan_at(truth, hal::TimeUs{i} * 1'000'000), odom, hal::TimeUs{i} * 1'000'000);
  }
};
}  // namespace

TEST_CASE("rbpf: weights are normalised and N_eff lies in [1, N]", "[rbpf]") {
  FilterRig rig(16);
  for (int i = 0; i < 12; ++i) rig.step(i);
  double sum = 0.0, sq = 0.0;
  for (const double w : rig.filter->normalized_weights()) {
    sum += w;
    sq += w * w;
  }
  CHECK(sum == Approx(1.0));
  CHECK(rig.filter->stats().last_neff == Approx(1.0 / sq));
  CHECK(rig.filter->stats().last_neff >= 1.0);
  CHECK(rig.filter->stats().last_neff <= 16.0 + 1e-9);
  CHECK(rig.filter->stats().updates == 11);
}

TEST_CASE("rbpf: the observation gain divides the log weights", "[rbpf]") {
  // Without resampling the draws are the same whatever the gain, so the weights of gain 3 are
  // those of gain 1 to the power 1/3 (GMapping's ogain, thesis eq. 6.21 tempered).
  FilterRig sharp(8, 4096, 0.0, true, 1.0), soft(8, 4096, 0.0, true, 3.0);
  for (int i = 0; i < 8; ++i) {
    sharp.step(i);
    soft.step(i);
  }
  REQUIRE(sharp.filter->stats().resamplings == 0);
  const auto ws = sharp.filter->normalized_weights(), wt = soft.filter->normalized_weights();
  bool differ = false;
  for (std::size_t i = 1; i < 8; ++i) {
    CHECK(soft.filter->pose(i).x == sharp.filter->pose(i).x);
    const double log_sharp = std::log(ws[i] / ws[0]);
    CHECK(std::log(wt[i] / wt[0]) == Approx(log_sharp / 3.0).margin(1e-9));
    differ = differ || std::abs(log_sharp) > 0.1;
  }
  CHECK(differ);  // the scans did tell the particles apart
  CHECK(soft.filter->stats().last_neff > sharp.filter->stats().last_neff);
  core::RbpfParams bad;
  bad.observation_gain = 0.0;
  core::Rbpf other;
  CHECK(other.init(sharp.arena, bad) == core::Status::kInvalidArgument);
}

TEST_CASE("rbpf: absurd alignment, guidance and motion-model parameters are refused", "[rbpf]") {
  std::vector<std::byte> buffer(std::size_t{1} << 20);
  core::Arena arena{buffer};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto refused = [&](auto&& spoil) {
    core::RbpfParams p;
    spoil(p.matcher);
    core::Rbpf filter;
    return filter.init(arena, p) == core::Status::kInvalidArgument;
  };
  CHECK(refused([](core::ScanMatcherParams& m) { m.refine_tolerance = -1e-3; }));
  CHECK(refused([&](core::ScanMatcherParams& m) { m.refine_angular_tolerance = nan; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.refine_along = -0.3; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.normal_reach = 0.0; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.normal_reach = -0.3; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.normal_flatness = 2.0; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.min_endpoint_spacing = -0.05; }));
  CHECK(refused([&](core::ScanMatcherParams& m) { m.min_endpoint_spacing = nan; }));
  CHECK(refused([](core::ScanMatcherParams& m) { m.min_endpoint_spacing = 5.0; }));
  CHECK_FALSE(refused([](core::ScanMatcherParams& m) { m.min_endpoint_spacing = 0.05; }));
  CHECK_FALSE(refused([](core::ScanMatcherParams&) {}));
  const auto refused_filter = [&](auto&& spoil) {
    core::RbpfParams p;
    spoil(p);
    core::Rbpf filter;
    return filter.init(arena, p) == core::Status::kInvalidArgument;
  };
  CHECK(refused_filter([&](core::RbpfParams& p) { p.follower_heading_search = nan; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.follower_heading_search = 100.0; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.follower_heading_search = -1.0; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.heading_guide = static_cast<core::RbpfParams::HeadingGuide>(7); }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.follower_match = static_cast<core::RbpfParams::FollowerMatch>(7); }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.proposal_samples = static_cast<core::RbpfParams::ProposalSamples>(7); }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.follower_retry_fit = -1.0; }));
  CHECK(refused_filter([&](core::RbpfParams& p) { p.follower_retry_fit = nan; }));
  CHECK(refused_filter([&](core::RbpfParams& p) { p.motion.srr = nan; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.motion.stt = 1e9; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.fallback_motion.str = -0.1; }));
  CHECK(refused_filter([](core::RbpfParams& p) { p.fallback_motion.min_rot_sigma = 0.0; }));
}

TEST_CASE("rbpf: a particle whose match failed samples the fallback odometry model, not the search's", "[rbpf]") {
  // Every match fails the bound (plausible within 1e-9 sigmas and no floor): each particle draws
  // from the odometry proposal, so the spread of the drawn headings is the fallback model's
  // (0.57 m of odometry travel: str 0.1 gives 0.06 rad per rotation, the floors alone 0.002).
  const auto heading_spread = [](const core::MotionModelParams& fallback) {
    FilterRig rig(24, [&](core::RbpfParams& p) {
      p.plausible_sigmas = 1e-9;
      p.plausible_floor = 0.0;
      p.fallback_motion = fallback;
      p.resample_threshold = 0.0;  // keep every draw
    });
    REQUIRE(rig.step(0) == core::UpdateResult::kFirstScan);
    REQUIRE(rig.step(1) == core::UpdateResult::kUpdated);
    CHECK(rig.filter->stats().match_failures == 24);
    double sum = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < 24; ++i) {
      const double t = rig.filter->pose(i).theta;
      sum += t;
      sq += t * t;
    }
    const double mean = sum / 24.0;
    return std::sqrt(std::max(0.0, sq / 24.0 - mean * mean));
  };
  const core::MotionModelParams wide{0.1, 0.2, 0.1, 0.2};
  const core::MotionModelParams floors{0.0, 0.0, 0.0, 0.0};
  const double spread_wide = heading_spread(wide);
  const double spread_floors = heading_spread(floors);
  INFO("heading spread: wide " << spread_wide << " rad, floors only " << spread_floors << " rad");
  CHECK(spread_wide > 0.03);
  CHECK(spread_floors < 0.006);
}

TEST_CASE("rbpf: scan matching corrects biased odometry on synthetic scans", "[rbpf]") {
  FilterRig rig(8);
  for (int i = 0; i < 12; ++i) rig.step(i);
  const core::Pose2 est = rig.filter->pose(rig.filter->best_particle());
  const core::Pose2 truth{2.0 + 0.6 * 11, 7.5 + 0.1 * std::sin(11), 0.22};
  // Odometry alone would be 0.33 m short after 6.6 m.
  CHECK(std::hypot(est.x - truth.x, est.y - truth.y) < 0.1);
  CHECK(std::abs(core::normalize_angle(est.theta - truth.theta)) < 0.03);
}

TEST_CASE("rbpf: the split proposal scores the position grid and the two turns only", "[rbpf]") {
  // One particle, so every update is one match and one proposal: the evaluations differ by the
  // 16 poses of the 3 x 3 x 3 grid the split leaves out (those off the mode's heading and off its
  // position), and the estimate still follows the robot.
  using Samples = core::RbpfParams::ProposalSamples;
  FilterRig grid(1, [](core::RbpfParams& p) { p.proposal_samples = Samples::kGrid; });
  FilterRig split(1, [](core::RbpfParams& p) { p.proposal_samples = Samples::kSplit; });
  const core::RbpfStats& g = grid.filter->stats();
  const core::RbpfStats& s = split.filter->stats();
  grid.step(0);
  split.step(0);
  REQUIRE(grid.step(1) == core::UpdateResult::kUpdated);
  REQUIRE(split.step(1) == core::UpdateResult::kUpdated);
  // The same map and start, so the same match; only the proposals' samples differ.
  REQUIRE(g.match_failures == 0);
  CHECK(g.evaluations - s.evaluations == 27 - 11);
  for (int i = 2; i < 12; ++i) {
    grid.step(i);
    split.step(i);
  }
  CHECK(s.updates == 11);
  CHECK(s.match_failures == 0);
  const core::Pose2 truth{2.0 + 0.6 * 11, 7.5 + 0.1 * std::sin(11), 0.22};
  for (const core::Rbpf* f : {grid.filter.get(), split.filter.get()}) {
    const core::Pose2 est = f->pose(f->best_particle());
    CHECK(std::hypot(est.x - truth.x, est.y - truth.y) < 0.1);
    CHECK(std::abs(core::normalize_angle(est.theta - truth.theta)) < 0.03);
  }
}

TEST_CASE("rbpf: an update that could exhaust the patch pool is refused and changes nothing", "[rbpf]") {
  FilterRig rig(8, 48);  // far too few patches for 8 particles' writes
  core::UpdateResult r = core::UpdateResult::kFirstScan;
  int i = 0;
  for (; i < 20 && r != core::UpdateResult::kRefused; ++i) r = rig.step(i);
  REQUIRE(r == core::UpdateResult::kRefused);
  const core::Pose2 before = rig.filter->pose(0);
  const std::size_t in_use = rig.filter->patch_pool().in_use();
  const std::size_t nodes = rig.filter->trajectories().in_use();
  CHECK(rig.step(i) == core::UpdateResult::kRefused);
  CHECK(rig.filter->pose(0).x == before.x);
  CHECK(rig.filter->patch_pool().in_use() == in_use);
  CHECK(rig.filter->trajectories().in_use() == nodes);
  CHECK(rig.filter->patch_pool().exhausted() == 0);  // refused up front, never ran dry mid-update
  CHECK(rig.filter->stats().refused_updates >= 2);
}

TEST_CASE("low-variance resampling selects each particle floor or ceil of N w times", "[rbpf]") {
  core::Rng rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(rng.uniform() * 40);
    std::vector<double> w(n);
    double sum = 0.0;
    for (double& x : w) sum += (x = rng.uniform() * rng.uniform());
    for (double& x : w) x /= sum;
    std::vector<std::size_t> sel(n);
    core::low_variance_select(w, rng.uniform(), sel);
    std::vector<int> copies(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      REQUIRE(sel[k] < n);
      if (k > 0) REQUIRE(sel[k] >= sel[k - 1]);  // ordered: one pass over the weights
      ++copies[sel[k]];
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double expected = static_cast<double>(n) * w[i];
      INFO("trial " << trial << " particle " << i << " expected " << expected);
      CHECK(copies[i] >= static_cast<int>(std::floor(expected - 1e-9)));
      CHECK(copies[i] <= static_cast<int>(std::ceil(expected + 1e-9)));
    }
  }
}

TEST_CASE("rbpf: the trajectory tree holds exactly the nodes the particles descend from", "[rbpf]") {
  FilterRig rig(30);
  for (int i = 0; i < 25; ++i) rig.step(i);
  CHECK(rig.filter->stats().updates == 24);
  // Walk every particle's path: the distinct nodes reached must be all the nodes in use (dead
  // branches went back to the pool) and every path has one node per update plus the root.
  std::set<core::NodeHandle> reachable;
  for (std::size_t p = 0; p < 30; ++p) {
    CHECK(rig.filter->trajectories().depth(rig.filter->leaf(p)) == 25);
    for (core::NodeHandle h = rig.filter->leaf(p); h != core::kNoNode; h = rig.filter->trajectories().node(h).parent) {
      reachable.insert(h);
    }
  }
  CHECK(reachable.size() == rig.filter->trajectories().in_use());
  CHECK(rig.filter->trajectories().in_use() <= 30 * 24 + 1);
}

TEST_CASE("rbpf: a scan skipped by the gating is logged with its odometry since the last update", "[rbpf]") {
  FilterRig rig(12, 4096, 0.5, /*match_gated=*/false);
  for (int i = 0; i < 8; ++i) rig.step(i);
  REQUIRE(rig.filter->stats().updates == 7);
  REQUIRE(rig.filter->gated_scans().empty());
  const core::Pose2 last_odom{0.95 * 0.6 * 7, 0.0, 0.02 * 7};
  // 0.2 m further and 0.1 rad turned: under both update thresholds (0.5 m, 0.5 rad).
  const core::Pose2 moved{0.2, 0.0, 0.1};
  const hal::TimeUs stamp = 7'400'000;
  const core::Pose2 truth{2.0 + 0.6 * 7 + 0.2, 7.5, 0.24};
  const std::size_t nodes = rig.filter->trajectories().in_use();
  REQUIRE(rig.filter->update(rig.scan_at(truth, stamp), core::compose(last_odom, moved), stamp) ==
          core::UpdateResult::kSkipped);
  REQUIRE(rig.filter->gated_scans().size() == 1);
  const core::GatedScan& g = rig.filter->gated_scans()[0];
  CHECK(g.stamp == stamp);
  CHECK(g.after_update == 7);
  CHECK(g.motion_x == Approx(0.2).margin(1e-6));
  CHECK(g.motion_y == Approx(0.0).margin(1e-6));
  CHECK(g.motion_theta == Approx(0.1).margin(1e-6));
  // Nothing else changes: no trajectory node is taken, the next update continues as before.
  CHECK(rig.filter->trajectories().in_use() == nodes);
  REQUIRE(rig.step(8) == core::UpdateResult::kUpdated);
  CHECK(rig.filter->trajectories().depth(rig.filter->leaf(0)) == 9);
  CHECK(rig.filter->stats().unlogged_scans == 0);
}

TEST_CASE("rbpf: a gated scan is matched, its heading error does not reach the log or the next update", "[rbpf]") {
  // Turning almost in place (5 cm sideways: the odometry's rot1 and rot2 are large, as in the
  // perturbed logs), the odometry reports 0.7 rad less turning than the truth, which is past
  // the 0.35 rad straight-driving cap of the heading search but inside the turning cap.
  for (const bool match : {true, false}) {
    FilterRig rig(12, 4096, 0.5, match);
    for (int i = 0; i < 8; ++i) rig.step(i);
    const core::Pose2 last_odom{0.95 * 0.6 * 7, 0.0, 0.02 * 7};
    const core::Pose2 last_truth{2.0 + 0.6 * 7, 7.5 + 0.1 * std::sin(7), 0.02 * 7};
    const core::Pose2 true_move{0.0, 0.05, 0.85};
    const core::Pose2 odom_move{0.0, 0.05, 0.15};  // 0.15 rad turned: gated
    const hal::TimeUs stamp = 7'400'000;
    REQUIRE(rig.filter->update(rig.scan_at(core::compose(last_truth, true_move), stamp),
                               core::compose(last_odom, odom_move), stamp) == core::UpdateResult::kSkipped);
    REQUIRE(rig.filter->gated_scans().size() == 1);
    const double logged_turn = rig.filter->gated_scans()[0].motion_theta;
    INFO("matching " << match << ": logged turn " << logged_turn);
    // The current estimate (what the coverage map and the controller use) is the logged one.
    const core::Pose2 now = rig.filter->current_pose(core::compose(last_odom, odom_move));
    const core::Pose2 at_update = rig.filter->pose(rig.filter->best_particle());
    CHECK(std::abs(core::normalize_angle(now.theta - at_update.theta - logged_turn)) < 1e-5);
    if (match) {
      CHECK(rig.filter->stats().gated_matches == 1);
      CHECK(std::abs(logged_turn - 0.85) < 0.03);
    } else {
      CHECK(rig.filter->stats().gated_matches == 0);
      CHECK(logged_turn == Approx(0.15).margin(1e-6));
    }
    // The next update (0.6 m on) starts from the matched heading and lands on the truth. (In
    // this easy room the update's own climb also recovers the 0.7 rad without the match.)
    const hal::TimeUs next = 8'000'000;
    const core::Pose2 truth = core::compose(core::compose(last_truth, true_move), core::Pose2{0.6, 0.0, 0.0});
    const core::Pose2 odom = core::compose(core::compose(last_odom, odom_move), core::Pose2{0.6, 0.0, 0.0});
    REQUIRE(rig.filter->update(rig.scan_at(truth, next), odom, next) == core::UpdateResult::kUpdated);
    const core::Pose2 est = rig.filter->pose(rig.filter->best_particle());
    const double heading_error = std::abs(core::normalize_angle(est.theta - truth.theta));
    INFO("heading error after the update " << heading_error);
    if (match) CHECK(heading_error < 0.03);
  }
}

TEST_CASE("rbpf: a guide's heading correction guides the others' search", "[rbpf]") {
  // Turning 0.9 rad, the odometry reports 0.25 rad less: inside the full heading search (0.39
  // rad after that turn), far outside three steps around the odometry's heading. Guided by the
  // best particle, or by the first of the one lineage there is (no resampling since the first
  // scan), every particle still lands on the true heading, for fewer evaluations than every
  // particle searching in full; with a retry threshold no fit reaches, every guided particle is
  // matched again in full.
  using Guide = core::RbpfParams::HeadingGuide;
  struct Counts {
    std::uint64_t evaluations = 0, guided = 0, retries = 0;
  };
  using Match = core::RbpfParams::FollowerMatch;
  const auto run = [](Guide guide, double retry_fit, Match match = Match::kSearch) {
    FilterRig rig(12, [&](core::RbpfParams& p) {
      p.resample_threshold = 0.0;
      p.heading_guide = guide;
      p.follower_retry_fit = retry_fit;
      p.follower_match = match;
    });
    for (int i = 0; i < 8; ++i) rig.step(i);
    const core::Pose2 last_odom{0.95 * 0.6 * 7, 0.0, 0.02 * 7};
    const core::Pose2 last_truth{2.0 + 0.6 * 7, 7.5 + 0.1 * std::sin(7), 0.02 * 7};
    const core::Pose2 truth = core::compose(last_truth, core::Pose2{0.6, 0.0, 0.90});
    const core::Pose2 odom = core::compose(last_odom, core::Pose2{0.6, 0.0, 0.65});
    const core::RbpfStats before = rig.filter->stats();
    REQUIRE(rig.filter->update(rig.scan_at(truth, 8'000'000), odom, 8'000'000) == core::UpdateResult::kUpdated);
    const core::RbpfStats& after = rig.filter->stats();
    REQUIRE(after.resamplings == 0);  // twelve different maps: twelve matches
    for (std::size_t p = 0; p < 12; ++p) {
      INFO("particle " << p << " heading " << rig.filter->pose(p).theta << ", truth " << truth.theta);
      CHECK(std::abs(core::normalize_angle(rig.filter->pose(p).theta - truth.theta)) < 0.03);
    }
    return Counts{after.evaluations - before.evaluations, after.guided_proposals - before.guided_proposals,
                  after.follower_retries - before.follower_retries};
  };
  const double retry = core::RbpfParams{}.follower_retry_fit;
  const Counts full = run(Guide::kNone, retry);
  const Counts best = run(Guide::kBest, retry);
  const Counts lineage = run(Guide::kLineage, retry);
  const Counts always = run(Guide::kBest, 2.0);
  // Aligning only, from the guide's turn and shift: on the true heading as well, for less.
  const Counts align = run(Guide::kLineage, retry, Match::kAlign);
  INFO("evaluations: full " << full.evaluations << ", best " << best.evaluations << ", lineage " << lineage.evaluations
                            << ", always retried " << always.evaluations << ", aligned only " << align.evaluations);
  CHECK(full.guided == 0);
  CHECK(best.guided == 11);
  CHECK(lineage.guided == 11);
  CHECK(best.retries == 0);
  CHECK(lineage.retries == 0);
  CHECK(best.evaluations < full.evaluations);
  CHECK(lineage.evaluations < full.evaluations);
  CHECK(always.retries == 11);
  CHECK(always.evaluations > full.evaluations);
  CHECK(align.guided == 11);
  CHECK(align.retries == 0);
  CHECK(align.evaluations < lineage.evaluations);
}

TEST_CASE("rbpf: a guided particle starts where its guide's match moved the guide", "[rbpf]") {
  // The odometry reports 0.6 m straight on where the robot drove 0.75 m and drifted 0.08 m to
  // the left: every particle's prediction is off the same way, the guide's match finds it, and
  // each follower, started at its prediction moved by the guide's shift, lands on the truth
  // without a full search and for about the evaluations it needs when the odometry is right.
  // (Started where the guide started, 0.17 m off, its climb walks there; moved the wrong way,
  // it fits the scan worse and is matched again in full.)
  const auto run = [](const core::Pose2& true_move, std::uint64_t& evaluations) {
    FilterRig rig(12, 4096, 0.0);
    for (int i = 0; i < 8; ++i) rig.step(i);
    const core::Pose2 last_odom{0.95 * 0.6 * 7, 0.0, 0.02 * 7};
    const core::Pose2 last_truth{2.0 + 0.6 * 7, 7.5 + 0.1 * std::sin(7), 0.02 * 7};
    const core::Pose2 truth = core::compose(last_truth, true_move);
    const core::Pose2 odom = core::compose(last_odom, core::Pose2{0.6, 0.0, 0.0});
    const core::RbpfStats before = rig.filter->stats();
    REQUIRE(rig.filter->update(rig.scan_at(truth, 8'000'000), odom, 8'000'000) == core::UpdateResult::kUpdated);
    REQUIRE(rig.filter->stats().resamplings == 0);
    CHECK(rig.filter->stats().guided_proposals - before.guided_proposals == 11);
    CHECK(rig.filter->stats().follower_retries == before.follower_retries);
    for (std::size_t p = 0; p < 12; ++p) {
      const core::Pose2& x = rig.filter->pose(p);
      INFO("particle " << p << " at " << x.x << ", " << x.y << ", truth " << truth.x << ", " << truth.y);
      CHECK(std::hypot(x.x - truth.x, x.y - truth.y) < 0.04);
    }
    evaluations = rig.filter->stats().evaluations - before.evaluations;
  };
  std::uint64_t right = 0, off = 0;
  run({0.6, 0.0, 0.0}, right);
  run({0.75, 0.08, 0.0}, off);
  // Measured: 118 evaluations more for the error (the guide's longer climb, the followers' few
  // more), 344 with the followers started where the guide started.
  INFO("evaluations: odometry right " << right << ", 0.17 m off " << off);
  CHECK(off < right + 200);
}

TEST_CASE("rbpf: a lineage is the copies of one particle at the last resampling", "[rbpf]") {
  // Resampling at every update (threshold above 1): right after an update every lineage is a
  // run of copies of one survivor, at its pose, and the next update matches each lineage once
  // (copies share their first's proposal), so nothing is guided.
  FilterRig rig(12, 4096, 2.0);
  std::size_t most_lineages = 0;
  for (int i = 0; i < 8; ++i) {
    rig.step(i);
    std::size_t lineages = 0;
    for (std::size_t p = 0; p < 12; ++p) {
      const std::size_t first = rig.filter->lineage(p);
      INFO("update " << i << " particle " << p << " lineage " << first);
      REQUIRE(first <= p);
      CHECK(rig.filter->lineage(first) == first);
      CHECK((p == 0 || first == p || first == rig.filter->lineage(p - 1)));  // contiguous
      CHECK(rig.filter->pose(p).x == rig.filter->pose(first).x);
      CHECK(rig.filter->pose(p).theta == rig.filter->pose(first).theta);
      if (first == p) {
        ++lineages;
        if (p > 0) CHECK(rig.filter->pose(p).x != rig.filter->pose(p - 1).x);  // another survivor's draw
      }
    }
    most_lineages = std::max(most_lineages, lineages);
  }
  CHECK(most_lineages > 1);
  CHECK(rig.filter->stats().resamplings >= 7);
  CHECK(rig.filter->stats().guided_proposals == 0);
}

TEST_CASE("rbpf: in a featureless corridor a match against the odometry's bound falls back to the odometry", "[rbpf]") {
  // A 60 m corridor 3 m wide, its ends out of the 30 m laser's reach: the scan is the same
  // wherever the robot stands on its axis, and the map's sparse cells from grazing beams match
  // best where they were made. The odometry is exact; the robot drives 2 m.
  for (const double sigmas : {3.0, 0.0}) {
    test_support::BoxWorld corridor(1200, 60);
    corridor.box(0, 0, 1199, 1).box(0, 58, 1199, 59);
    std::vector<std::byte> buffer(std::size_t{64} << 20);
    core::Arena arena{buffer};
    auto filter = std::make_unique<core::Rbpf>();
    core::RbpfParams p;
    p.particles = 1;
    p.start = {20.0, 1.5, 0.0};
    p.map_geometry = {0.0, 0.0, 0.05, 1216, 64};
    p.patch_pool_size = 4096;
    p.trajectory_nodes = 4096;
    p.plausible_sigmas = sigmas;
    REQUIRE(filter->init(arena, p) == core::Status::kOk);
    sim::SimLaser laser;
    sim::LaserSpec spec = sim::LaserSpec::sick_lms();
    spec.dropout_probability = 0.0;
    REQUIRE(laser.init(corridor.view(), spec, 3, {}));
    core::Pose2 odometry{};
    for (int i = 0; i <= 20; ++i) {
      const core::Pose2 truth{20.0 + 0.1 * i, 1.5, 0.0};
      const hal::TimeUs t = hal::TimeUs{i} * 100'000;
      laser.tick(t, truth);
      hal::LaserScan scan;
      REQUIRE(laser.read(t, scan) == hal::ReadStatus::kOk);
      odometry = {0.1 * i, 0.0, 0.0};
      filter->update(scan, odometry, t);
    }
    const double x = filter->current_pose(odometry).x;
    INFO("bound " << sigmas << " sigmas: estimate x " << x << " (truth 22.0), implausible matches "
                  << filter->stats().implausible_matches);
    if (sigmas > 0.0) {
      // Inside the bound the matches still pull back (about 0.23 m here): the bound stops the
      // estimate from standing still, it does not make the corridor observable.
      CHECK(std::abs(x - 22.0) < 0.3);
      CHECK(filter->stats().implausible_matches > 0);
    } else {
      CHECK(std::abs(x - 22.0) > 1.0);  // without the bound the matches hold it at the start
    }
  }
}

TEST_CASE("rbpf: gated scans beyond the gated log's capacity are counted, updates go on", "[rbpf]") {
  test_support::BoxWorld room = room_world();
  std::vector<std::byte> buffer(std::size_t{64} << 20);
  core::Arena arena{buffer};
  auto filter = std::make_unique<core::Rbpf>();
  core::RbpfParams p;
  p.particles = 4;
  p.start = {2.0, 7.5, 0.0};
  p.map_geometry = {0.0, 0.0, 0.05, 512, 256};
  p.patch_pool_size = 512;
  p.linear_update = 0.5;
  p.gated_log_capacity = 2;
  REQUIRE(filter->init(arena, p) == core::Status::kOk);
  sim::SimLaser laser;
  sim::LaserSpec spec = sim::LaserSpec::sick_lms();
  spec.dropout_probability = 0.0;
  REQUIRE(laser.init(room.view(), spec, 3, {}));
  const auto scan = [&](double x, hal::TimeUs t) {
    laser.tick(t, {x, 7.5, 0.0});
    hal::LaserScan s;
    REQUIRE(laser.read(t, s) == hal::ReadStatus::kOk);
    return s;
  };
  REQUIRE(filter->update(scan(2.0, 0), {0.0, 0.0, 0.0}, 0) == core::UpdateResult::kFirstScan);
  for (int k = 1; k <= 3; ++k) {  // 5 cm steps: gated
    const hal::TimeUs t = k * 100'000;
    REQUIRE(filter->update(scan(2.0 + 0.05 * k, t), {0.05 * k, 0.0, 0.0}, t) == core::UpdateResult::kSkipped);
  }
  CHECK(filter->gated_scans().size() == 2);
  CHECK(filter->stats().unlogged_scans == 1);
  CHECK(filter->gated_scans()[1].after_update == 0);
  CHECK(filter->update(scan(2.6, 1'000'000), {0.6, 0.0, 0.0}, 1'000'000) == core::UpdateResult::kUpdated);
  // An absurd capacity is refused at init.
  core::RbpfParams too_big = p;
  too_big.gated_log_capacity = core::config::kMaxLoggedPoses + 1;
  core::Rbpf other;
  CHECK(other.init(arena, too_big) == core::Status::kCapacityExceeded);
}

TEST_CASE("rbpf: same inputs and seed give bit-identical poses, updates allocate nothing", "[rbpf][alloc]") {
  // Every heading guide (the default is the lineage's).
  using Guide = core::RbpfParams::HeadingGuide;
  for (const Guide guide : {Guide::kLineage, Guide::kBest, Guide::kNone}) {
    INFO("heading guide " << static_cast<int>(guide));
    FilterRig a(10, 4096, 0.5, true, 3.0, guide), b(10, 4096, 0.5, true, 3.0, guide);
    a.step(0);
    b.step(0);
    const alloc_counter::Scope scope;
    for (int i = 1; i < 10; ++i) {
      a.step(i);
      b.step(i);
    }
    CHECK(scope.allocations() == 0);
    for (std::size_t p = 0; p < 10; ++p) {
      CHECK(a.filter->pose(p).x == b.filter->pose(p).x);
      CHECK(a.filter->pose(p).y == b.filter->pose(p).y);
      CHECK(a.filter->pose(p).theta == b.filter->pose(p).theta);
    }
  }
}

TEST_CASE("rbpf: an update spread over calls is bit-identical to one call and refuses a new scan meanwhile", "[rbpf]") {
  // Every heading guide: the lineages' (whose guides may be matched in an earlier call than
  // the particles they guide), the best particle's (matched in begin_update()) and none; 3
  // particles per call leaves a remainder of one at 10 particles.
  using Guide = core::RbpfParams::HeadingGuide;
  for (const Guide guide : {Guide::kLineage, Guide::kBest, Guide::kNone}) {
    INFO("heading guide " << static_cast<int>(guide));
    FilterRig whole(10, 4096, 0.5, true, 3.0, guide), split(10, 4096, 0.5, true, 3.0, guide);
    std::uint64_t pending_steps = 0;
    hal::LaserScan last{};
    for (int i = 0; i < 12; ++i) {
      const core::UpdateResult expected = whole.step(i);
      const core::Pose2 truth{2.0 + 0.6 * i, 7.5 + 0.1 * std::sin(i), 0.02 * i};
      const core::Pose2 odom{0.95 * 0.6 * i, 0.0, 0.02 * i};
      const hal::TimeUs t = hal::TimeUs{i} * 1'000'000;
      const hal::LaserScan scan = split.scan_at(truth, t);
      last = scan;
      core::UpdateResult r = split.filter->begin_update(scan, odom, t);
      while (r == core::UpdateResult::kPending) {
        ++pending_steps;
        REQUIRE(split.filter->update_pending());
        // Meanwhile the estimate is the one before the update, and a new scan is refused.
        const std::uint64_t rejected = split.filter->stats().rejected_inputs;
        CHECK(split.filter->begin_update(scan, odom, t) == core::UpdateResult::kRejected);
        CHECK(split.filter->stats().rejected_inputs == rejected + 1);
        r = split.filter->continue_update(scan, 3);
      }
      REQUIRE(r == expected);
      CHECK_FALSE(split.filter->update_pending());
    }
    // ceil(10 / 3) calls for the proposals, at least one for the maps (copies share one integration)
    CHECK(pending_steps >= 5 * (whole.filter->stats().updates));
    CHECK(whole.filter->stats().updates >= 8);
    for (std::size_t p = 0; p < 10; ++p) {
      CHECK(whole.filter->pose(p).x == split.filter->pose(p).x);
      CHECK(whole.filter->pose(p).y == split.filter->pose(p).y);
      CHECK(whole.filter->pose(p).theta == split.filter->pose(p).theta);
      CHECK(whole.filter->normalized_weights()[p] == split.filter->normalized_weights()[p]);
    }
    // Nothing pending: continuing is refused and counted.
    const std::uint64_t rejected = split.filter->stats().rejected_inputs;
    CHECK(split.filter->continue_update(last, 3) == core::UpdateResult::kRejected);
    CHECK(split.filter->stats().rejected_inputs == rejected + 1);
  }
}

TEST_CASE("rbpf: copies of one particle share one match and proposal, only the draws differ", "[rbpf]") {
  // After the first scan every particle holds the same map at the same pose, so the second
  // update matches once for all of them: exactly the evaluations of a one-particle filter.
  FilterRig one(1), many(12);
  one.step(0);
  many.step(0);
  REQUIRE(one.step(1) == core::UpdateResult::kUpdated);
  REQUIRE(many.step(1) == core::UpdateResult::kUpdated);
  CHECK(one.filter->stats().match_failures == 0);
  CHECK(many.filter->stats().evaluations == one.filter->stats().evaluations);
  std::set<double> xs;
  for (std::size_t p = 0; p < 12; ++p) xs.insert(many.filter->pose(p).x);
  CHECK(xs.size() == 12);  // one Gaussian, twelve different draws
  // The maps now differ (each integrated the scan at its own draw): without a resampling in
  // between, the next update matches every particle separately.
  if (many.filter->stats().resamplings == 0) {
    const std::uint64_t before = many.filter->stats().evaluations;
    many.step(2);
    CHECK(many.filter->stats().evaluations - before > 6 * before);
  }
}

TEST_CASE("rbpf: the scan goes into each resampled survivor's map once, its copies share the result", "[rbpf]") {
  // Two filters on the same inputs and seed: one resamples as soon as the weights differ at
  // all (the first update leaves them equal: every particle drew from the same proposal), one
  // never. Up to the third update's draws both take the same random numbers, so each survivor
  // of that resampling must end with exactly the map of the particle it was drawn from in the
  // other filter; but with copies, the scan went into that map once.
  // Observation gain 1 (GMapping's raw weights, three times as sharp as the default's): with the
  // default the particles' matches agree so closely here that their weights stay too even for
  // the resampling to draw any copies.
  constexpr std::size_t kN = 12;
  FilterRig always(kN, 4096, 0.99, true, 1.0), never(kN, 4096, 0.0, true, 1.0);
  for (int i = 0; i < 3; ++i) {
    REQUIRE(always.step(i) != core::UpdateResult::kRefused);
    REQUIRE(never.step(i) != core::UpdateResult::kRefused);
  }
  REQUIRE(always.filter->stats().resamplings == 1);
  REQUIRE(never.filter->stats().resamplings == 0);
  std::set<double> survivors;
  for (std::size_t i = 0; i < kN; ++i) {
    const core::Pose2& pose = always.filter->pose(i);
    survivors.insert(pose.x);
    std::size_t parent = kN;
    for (std::size_t j = 0; j < kN; ++j) {
      if (never.filter->pose(j).x == pose.x && never.filter->pose(j).y == pose.y) parent = j;
    }
    REQUIRE(parent < kN);
    const core::SlamMap& a = always.filter->map(i);
    const core::SlamMap& b = never.filter->map(parent);
    std::size_t differing = 0;
    for (int y = 0; y < a.geometry().height; ++y) {
      for (int x = 0; x < a.geometry().width; ++x) {
        const core::SlamCell ca = a.cell({x, y}), cb = b.cell({x, y});
        differing += (ca.hits != cb.hits || ca.visits != cb.visits || ca.mean_x != cb.mean_x || ca.mean_y != cb.mean_y);
      }
    }
    CHECK(differing == 0);
    // Copies hold the very same patches.
    for (std::size_t j = 0; j < i; ++j) {
      if (always.filter->pose(j).x != pose.x) continue;
      const auto& pa = always.filter->map(i).patches();
      const auto& pb = always.filter->map(j).patches();
      for (int py = 0; py < pa.patches_y(); ++py) {
        for (int px = 0; px < pa.patches_x(); ++px) CHECK(pa.patch(px, py) == pb.patch(px, py));
      }
    }
  }
  REQUIRE(survivors.size() < kN);
  // Fewer maps written, fewer patches cloned at the peak.
  CHECK(always.filter->patch_pool().high_water() < never.filter->patch_pool().high_water());
}

TEST_CASE("rbpf: with endpoint thinning each kept beam weighs for the beams it stands for", "[rbpf]") {
  // At 15 cm spacing the drive's scans keep 120-140 of 181 beams. The weights must stay about
  // as sharp as on every beam: the spread of the log weights, never resampled, after the same
  // drive. One seed's spread follows its draws more than the thinning (seeds 1-8, thinned
  // against every beam: 0.71-2.23 times), so the spreads are averaged over eight seeds.
  // Measured: 2.33 every beam, 2.97 thinned; 2.12 thinned without the correction (a temporary
  // switch). Both lie inside the bounds, so this guards the sharpness the thinning leaves, not
  // the correction's factor. Every particle searches its headings in full: never resampled, they
  // are one lineage, whose guide would pull their headings together and narrow the spread.
  const auto log_spread = [](double spacing, std::uint64_t seed) {
    FilterRig rig(16, [&](core::RbpfParams& p) {
      p.seed = seed;
      p.heading_guide = core::RbpfParams::HeadingGuide::kNone;
      p.resample_threshold = 0.0;
      p.matcher.min_endpoint_spacing = spacing;
    });
    for (int i = 0; i < 8; ++i) rig.step(i);
    double lo = 1.0, hi = 0.0;
    for (const double w : rig.filter->normalized_weights()) {
      lo = std::min(lo, w);
      hi = std::max(hi, w);
    }
    REQUIRE(lo > 0.0);
    return std::log(hi / lo);
  };
  double every = 0.0, thinned = 0.0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    every += log_spread(0.0, seed) / 8.0;
    thinned += log_spread(0.15, seed) / 8.0;
  }
  INFO("log(max / min weight), mean of eight seeds: every beam " << every << ", thinned " << thinned);
  REQUIRE(every > 0.5);
  CHECK(thinned > 0.8 * every);
  CHECK(thinned < 1.5 * every);
}
