// perturb_log: real scans with synthetic, seeded odometry noise, plus relations to score a run.
//   perturb_log --in LOG --out LOG --relations FILE [--seed N] [--alpha A1,A2,A3,A4]
//               [--scale S] [--drift RAD_PER_M] [--near N] [--far M]
//               [--reference FILE] [--noisy FILE] [--retime S]
// See perturb.hpp and docs/replay.md for the model.
#include <cstdio>

#include "tools/eval/cli_args.hpp"
#include "tools/eval/perturb.hpp"

namespace {

const char* const kUsage =
    "usage: perturb_log --in LOG --out LOG --relations FILE [--seed N] [--alpha A1,A2,A3,A4]\n"
    "                   [--scale S] [--drift RAD_PER_M] [--near N] [--far M]\n"
    "                   [--reference FILE] [--noisy FILE] [--retime S]\n"
    "  --in         corrected CARMEN log (its scan poses are the reference trajectory)\n"
    "  --out        new log with noisy odometry in every scan (.gz to compress)\n"
    "  --relations  relations between reference scan pairs, for kummerle_eval\n"
    "  --alpha      odometry model variances (default 0.05,0.005,0.01,0.005)\n"
    "  --scale      systematic translation scale (default 1)\n"
    "  --drift      systematic heading drift per metre driven, rad/m (default 0)\n"
    "  --near       relate every scan pair up to N scans apart (default 5)\n"
    "  --far        plus M random pairs further apart (default 1000)\n"
    "  --reference  also write the reference trajectory (`t x y theta`)\n"
    "  --noisy      also write the noisy odometry trajectory (the odometry-only baseline)\n"
    "  --retime     give scan i the stamps i * S seconds (for logs with corrupt stamps)\n";

int fail(const std::string& msg) {
  std::fprintf(stderr, "perturb_log: %s\n", msg.c_str());
  return 1;
}

bool parse_alphas(const std::string& text, eval::OdometryNoise& n) {
  double* out[] = {&n.alpha1, &n.alpha2, &n.alpha3, &n.alpha4};
  std::size_t pos = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t comma = text.find(',', pos);
    if ((k < 3) != (comma != std::string::npos)) return false;
    const std::string part = text.substr(pos, k < 3 ? comma - pos : std::string::npos);
    if (!replay::parse_double(part, *out[k]) || !(*out[k] >= 0.0)) return false;
    pos = comma + 1;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  eval::CliArgs args(argc, argv,
                     {"--in", "--out", "--relations", "--seed", "--alpha", "--scale", "--drift",
                      "--near", "--far", "--reference", "--noisy", "--retime"},
                     {});
  if (args.help()) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  eval::PerturbOptions o;
  o.seed = args.count("--seed", o.seed);
  o.noise.trans_scale = args.number("--scale", o.noise.trans_scale);
  o.noise.rot_drift = args.number("--drift", o.noise.rot_drift);
  o.relations.near_steps = args.count("--near", o.relations.near_steps);
  o.relations.far_pairs = args.count("--far", o.relations.far_pairs);
  o.retime_period = args.number("--retime", o.retime_period);
  if (!args.error().empty()) return fail(args.error() + "\n" + kUsage);
  if (args.has("--alpha") && !parse_alphas(args.get("--alpha"), o.noise)) {
    return fail("--alpha needs four non-negative numbers separated by commas");
  }
  if (!(o.retime_period >= 0.0) || !(o.retime_period < 1e6)) return fail("--retime must be in [0, 1e6) seconds");
  if (!args.has("--in") || !args.has("--out") || !args.has("--relations")) {
    return fail(std::string("--in, --out and --relations are required\n") + kUsage);
  }
  std::string error;
  eval::PerturbResult r;
  if (!eval::perturb_log(args.get("--in"), args.get("--out"), o, r, error)) return fail(error);
  if (r.scans == 0) return fail("'" + args.get("--in") + "' has no scans");
  if (!eval::write_relations(args.get("--relations"), r.relations, error)) return fail(error);
  if (args.has("--reference") &&
      !eval::write_trajectory(args.get("--reference"), r.reference, error)) {
    return fail(error);
  }
  if (args.has("--noisy") && !eval::write_trajectory(args.get("--noisy"), r.noisy, error)) {
    return fail(error);
  }
  std::fprintf(stderr, "perturb_log: %zu scans, %zu relations, %zu ODOM lines dropped\n", r.scans,
               r.relations.size(), r.odom_lines_dropped);
  return 0;
}
