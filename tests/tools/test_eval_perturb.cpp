// Perturbation mode: the odometry step algebra, the noise model's variances, determinism (same
// seed => same bytes), zero noise => zero error, and the relations plan.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "sim_hal/replay/log_source.hpp"
#include "tools/eval/kummerle.hpp"
#include "tools/eval/perturb.hpp"

namespace {

constexpr double kPi = std::numbers::pi;

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("onboard_test_perturb_" + std::to_string(::getpid()) + "_" + name);
}

std::string slurp(const std::filesystem::path& p) {
  std::string bytes;
  if (std::FILE* f = std::fopen(p.c_str(), "rb")) {
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.append(buf, n);
    std::fclose(f);
  }
  return bytes;
}

std::string data(const char* rel) { return std::string(ONBOARD_SHARED_DATA) + "/" + rel; }

// A small corrected-style log: a loop of 40 scans with ODOM lines in between.
std::filesystem::path write_small_log() {
  const auto path = temp_path("small.log");
  std::ofstream out(path);
  out << "# small test log\nPARAM robot_x 1 0 h 0\n";
  for (int i = 0; i < 40; ++i) {
    const double a = 2 * kPi * i / 40.0;
    const double x = 3 * std::cos(a), y = 3 * std::sin(a), th = a + kPi / 2;
    const double t = 100.0 + 0.25 * i;
    out << "ODOM " << x << " " << y << " " << th << " 0 0 0 " << t - 0.1 << " h " << t - 0.1
        << "\n";
    out << "FLASER 4 1 2 nan 81.83 " << x << " " << y << " " << th << " " << x << " " << y << " "
        << th << " " << t << " h " << t << "\n";
  }
  return path;
}

}  // namespace

TEST_CASE("Odometry steps decompose and recompose poses exactly", "[eval]") {
  const core::Pose2 a{1.0, -2.0, 0.3};
  for (const core::Pose2 b : {core::Pose2{2.0, -1.0, 1.0}, core::Pose2{0.0, -2.5, -3.0},  // reverse
                              core::Pose2{1.0, -2.0, 2.0},  // turn on spot
                              core::Pose2{-5.0, 4.0, 3.1}}) {
    const auto s = eval::step_between(a, b);
    const auto c = eval::apply_step(a, s);
    CHECK(c.x == Approx(b.x).margin(1e-12));
    CHECK(c.y == Approx(b.y).margin(1e-12));
    CHECK(std::abs(core::normalize_angle(c.theta - b.theta)) < 1e-12);
  }
  CHECK(eval::step_between(a, {1.0, -2.0, 2.0}).rot1 == 0.0);
}

TEST_CASE("Odometry noise has the variances of the model", "[eval]") {
  eval::OdometryNoise n;
  n.alpha1 = 0.1;
  n.alpha2 = 0.02;
  n.alpha3 = 0.05;
  n.alpha4 = 0.01;
  const eval::OdometryStep step{0.2, 0.5, -0.1};
  core::Rng rng(7);
  const int kSamples = 200000;
  double s1 = 0, s2 = 0, s3 = 0, q1 = 0, q2 = 0, q3 = 0;
  for (int i = 0; i < kSamples; ++i) {
    const auto p = eval::perturb_step(step, n, rng);
    s1 += p.rot1 - step.rot1;
    s2 += p.trans - step.trans;
    s3 += p.rot2 - step.rot2;
    q1 += (p.rot1 - step.rot1) * (p.rot1 - step.rot1);
    q2 += (p.trans - step.trans) * (p.trans - step.trans);
    q3 += (p.rot2 - step.rot2) * (p.rot2 - step.rot2);
  }
  const double var_rot1 = 0.1 * 0.04 + 0.02 * 0.25;
  const double var_trans = 0.05 * 0.25 + 0.01 * (0.04 + 0.01);
  const double var_rot2 = 0.1 * 0.01 + 0.02 * 0.25;
  CHECK(std::abs(s1 / kSamples) < 0.001);
  CHECK(std::abs(s2 / kSamples) < 0.001);
  CHECK(std::abs(s3 / kSamples) < 0.001);
  CHECK(q1 / kSamples == Approx(var_rot1).epsilon(0.02));
  CHECK(q2 / kSamples == Approx(var_trans).epsilon(0.02));
  CHECK(q3 / kSamples == Approx(var_rot2).epsilon(0.02));

  // Systematic terms only: scale and drift, no randomness.
  eval::OdometryNoise sys{0, 0, 0, 0, 1.1, 0.02};
  const auto p = eval::perturb_step(step, sys, rng);
  CHECK(p.trans == Approx(0.55));
  CHECK(p.rot2 == Approx(-0.1 + 0.01));
  CHECK(p.rot1 == step.rot1);
  // A reverse step (rot1 near pi) gets the noise of a small rotation, not of a half turn.
  const eval::OdometryStep back{kPi - 0.01, 0.0, 0.0};
  eval::OdometryNoise rot_only{1.0, 0, 0, 0, 1.0, 0.0};
  double q = 0;
  for (int i = 0; i < 10000; ++i) {
    const double d = eval::perturb_step(back, rot_only, rng).rot1 - back.rot1;
    q += d * d;
  }
  CHECK(q / 10000 == Approx(1e-4).epsilon(0.1));
}

TEST_CASE("Perturbation with zero noise reproduces the reference: zero error", "[eval]") {
  const auto in = write_small_log();
  const auto out = temp_path("zero.log");
  eval::PerturbOptions o;
  o.noise = {0, 0, 0, 0, 1.0, 0.0};
  o.relations = {3, 50};
  eval::PerturbResult r;
  std::string error;
  REQUIRE(eval::perturb_log(in, out, o, r, error));
  CHECK(r.scans == 40);
  CHECK(r.odom_lines_dropped == 40);
  CHECK(r.relations.size() == 3 * 37 + 2 + 1 + 50);
  for (std::size_t i = 0; i < r.scans; ++i) {
    CHECK(r.noisy[i].pose.x == Approx(r.reference[i].pose.x).margin(1e-12));
    CHECK(r.noisy[i].pose.y == Approx(r.reference[i].pose.y).margin(1e-12));
  }
  // Score the written log's poses against the relations.
  std::vector<eval::StampedPose> written;
  {
    replay::LogSource src;
    REQUIRE(src.open(out.c_str()));
    replay::Record rec;
    while (src.next(rec) == replay::SourceStatus::kRecord) {
      REQUIRE(rec.kind == replay::MessageKind::kFlaser);
      CHECK(rec.laser_pose.x == rec.odom.x);  // both pose fields hold the same pose
      CHECK(rec.laser_pose.theta == rec.odom.theta);
      CHECK(rec.scan.beam_count == 4);
      CHECK(std::isnan(rec.scan.ranges[2]));
      CHECK(rec.scan.ranges[3] == 81.83f);
      written.push_back({rec.ipc_timestamp, {rec.odom.x, rec.odom.y, rec.odom.theta}});
    }
    CHECK(src.stats().malformed == 0);
    CHECK(src.stats().comments == 3);
  }
  REQUIRE(written.size() == 40);
  CHECK(written[5].t == 101.25);
  const auto s = eval::evaluate(eval::PoseTrack(written), r.relations, nullptr, {});
  CHECK(s.used == r.relations.size());
  CHECK(s.trans.max < 1e-9);
  CHECK(s.rot.max < 1e-9);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

TEST_CASE("Perturbation of the Intel corrected log: zero noise scores zero", "[eval]") {
  const auto out = temp_path("intel_zero.log.gz");
  eval::PerturbOptions o;
  o.noise = {0, 0, 0, 0, 1.0, 0.0};
  eval::PerturbResult r;
  std::string error;
  REQUIRE(eval::perturb_log(data("intel/intel.gfs.log"), out, o, r, error));
  CHECK(r.scans == 910);
  CHECK(r.odom_lines_dropped == 14541);
  const auto s = eval::evaluate(eval::PoseTrack(r.noisy), r.relations, nullptr, {});
  CHECK(s.used > 4000);
  CHECK(s.trans.max < 1e-9);
  CHECK(s.rot.max < 1e-9);
  std::filesystem::remove(out);
}

TEST_CASE("Perturbation is deterministic given the seed", "[eval]") {
  const auto in = write_small_log();
  eval::PerturbOptions o;  // default noise
  std::string error;
  auto run = [&](std::uint64_t seed, const char* name, eval::PerturbResult& r) {
    o.seed = seed;
    const auto out = temp_path(name);
    REQUIRE(eval::perturb_log(in, out, o, r, error));
    const auto rel = temp_path(std::string(name) + ".rel");
    REQUIRE(eval::write_relations(rel, r.relations, error));
    std::string bytes = slurp(out) + "|" + slurp(rel);
    std::filesystem::remove(out);
    std::filesystem::remove(rel);
    return bytes;
  };
  eval::PerturbResult a, b, c;
  const std::string first = run(42, "a.log", a);
  const std::string again = run(42, "b.log", b);
  const std::string other = run(43, "c.log", c);
  CHECK(first == again);
  CHECK(first != other);
  // Noise is really there, and it makes the raw odometry score worse than zero.
  const auto s = eval::evaluate(eval::PoseTrack(a.noisy), a.relations, nullptr, {});
  CHECK(s.trans.mean > 1e-3);
  std::filesystem::remove(in);
}

TEST_CASE("Perturbation with --retime stamps scan i at i * period, in the log and the relations", "[eval]") {
  const auto in = write_small_log();
  const auto out = temp_path("retime.log");
  eval::PerturbOptions o;
  o.retime_period = 0.25;
  eval::PerturbResult r;
  std::string error;
  REQUIRE(eval::perturb_log(in, out, o, r, error));
  REQUIRE(r.scans == 40);
  for (std::size_t i = 0; i < r.scans; ++i) {
    CHECK(r.reference[i].t == 0.25 * static_cast<double>(i));
    CHECK(r.noisy[i].t == r.reference[i].t);
  }
  for (const eval::Relation& rel : r.relations) {
    CHECK(rel.t1 * 4.0 == std::floor(rel.t1 * 4.0));  // on the new grid of stamps
    CHECK(rel.t2 > rel.t1);
  }
  replay::LogSource src;
  REQUIRE(src.open(out.c_str()));
  replay::Record rec;
  std::size_t k = 0;
  while (src.next(rec) == replay::SourceStatus::kRecord) {
    CHECK(rec.ipc_timestamp == 0.25 * static_cast<double>(k));
    CHECK(rec.logger_timestamp == rec.ipc_timestamp);
    ++k;
  }
  CHECK(k == 40);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

TEST_CASE("Relations plan: all near pairs plus seeded far pairs", "[eval]") {
  std::vector<eval::StampedPose> ref;
  for (int i = 0; i < 50; ++i) ref.push_back({static_cast<double>(i), {0.1 * i, 0.0, 0.0}});
  const auto rels = eval::make_relations(ref, {5, 100}, 9);
  const std::size_t near = 5 * 45 + 4 + 3 + 2 + 1;
  REQUIRE(rels.size() == near + 100);
  for (std::size_t k = near; k < rels.size(); ++k) {
    CHECK(rels[k].t2 - rels[k].t1 > 5.0);
    CHECK(rels[k].delta.x == Approx(0.1 * (rels[k].t2 - rels[k].t1)));
  }
  const auto again = eval::make_relations(ref, {5, 100}, 9);
  for (std::size_t k = 0; k < rels.size(); ++k) CHECK(again[k].t1 == rels[k].t1);
  // A log too short for far pairs still terminates.
  const std::vector<eval::StampedPose> tiny(ref.begin(), ref.begin() + 4);
  CHECK(eval::make_relations(tiny, {5, 100}, 9).size() == 6);
}

TEST_CASE("Perturbation reports a missing input log", "[eval]") {
  eval::PerturbResult r;
  std::string error;
  CHECK_FALSE(eval::perturb_log("/no/such.log", temp_path("x.log"), {}, r, error));
  CHECK(error.find("/no/such.log") != std::string::npos);
}
