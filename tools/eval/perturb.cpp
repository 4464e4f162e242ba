#include "tools/eval/perturb.hpp"

#include <memory>

#include "core/math/rng.hpp"
#include "sim_hal/replay/log_source.hpp"
#include "tools/eval/carmen_writer.hpp"

namespace eval {
namespace {

// Distinct stream for relation sampling (golden-ratio constant, as splitmix64 uses).
constexpr std::uint64_t kRelationStream = 0x9E3779B97F4A7C15ull;

std::string header(const std::string& in_path, const PerturbOptions& o) {
  const OdometryNoise& n = o.noise;
  return "# perturbed odometry (onboard tools/eval/perturb_log) from " + in_path + "\n" +
         "# seed " + std::to_string(o.seed) + " alpha " + format_number(n.alpha1) + " " +
         format_number(n.alpha2) + " " + format_number(n.alpha3) + " " + format_number(n.alpha4) +
         " trans_scale " + format_number(n.trans_scale) + " rot_drift " +
         format_number(n.rot_drift) + "\n" +
         "# both pose fields of every scan hold the noisy odometry; ODOM lines were dropped";
}

}  // namespace

std::vector<Relation> make_relations(const std::vector<StampedPose>& reference,
                                     const RelationPlan& plan, std::uint64_t seed) {
  std::vector<Relation> out;
  const std::size_t n = reference.size();
  auto add = [&](std::size_t i, std::size_t j) {
    out.push_back(
        {reference[i].t, reference[j].t, core::relative(reference[i].pose, reference[j].pose)});
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n && j - i <= plan.near_steps; ++j) add(i, j);
  }
  if (n <= plan.near_steps + 1) return out;  // no far pair exists
  core::Rng rng(seed ^ kRelationStream);
  const auto pick = [&] { return static_cast<std::size_t>(rng.next_u64() % n); };
  // Bounded: a pair is rejected only when too close, which is rare for any useful log.
  for (std::size_t tries = 0, made = 0; made < plan.far_pairs && tries < 50 * plan.far_pairs + 100;
       ++tries) {
    std::size_t i = pick();
    std::size_t j = pick();
    if (i > j) std::swap(i, j);
    if (j - i <= plan.near_steps) continue;
    add(i, j);
    ++made;
  }
  return out;
}

bool perturb_log(const std::string& in_path, const std::string& out_path,
                 const PerturbOptions& options, PerturbResult& result, std::string& error) {
  result = {};
  auto source = std::make_unique<replay::LogSource>();
  auto record = std::make_unique<replay::Record>();
  if (!source->open(in_path.c_str())) {
    error = source->error();
    return false;
  }
  CarmenWriter writer;
  if (!writer.open(out_path, error)) return false;
  writer.write_line(header(in_path, options));

  core::Rng rng(options.seed);
  core::Pose2 prev_ref{};
  core::Pose2 noisy{};
  replay::SourceStatus st;
  while ((st = source->next(*record)) == replay::SourceStatus::kRecord) {
    replay::Record& r = *record;
    if (!replay::is_scan(r.kind)) {
      ++result.odom_lines_dropped;
      continue;
    }
    if (options.retime_period > 0.0) {
      r.ipc_timestamp = r.logger_timestamp = static_cast<double>(result.scans) * options.retime_period;
    }
    const core::Pose2 ref{r.odom.x, r.odom.y, r.odom.theta};
    noisy = result.scans == 0
                ? ref
                : apply_step(noisy, perturb_step(step_between(prev_ref, ref), options.noise, rng));
    prev_ref = ref;
    // The laser mount offset as logged, kept on the noisy pose.
    const core::Pose2 laser = core::compose(noisy, core::relative(ref, r.laser_pose));
    const bool flaser = r.kind == replay::MessageKind::kFlaser;
    writer.write_line(format_scan_line(r, flaser ? noisy : laser, noisy));
    result.reference.push_back({r.ipc_timestamp, ref});
    result.noisy.push_back({r.ipc_timestamp, noisy});
    ++result.scans;
  }
  if (st == replay::SourceStatus::kError) {
    error = source->error();
    std::string ignored;
    writer.close(ignored);
    return false;
  }
  if (!writer.close(error)) return false;
  result.relations = make_relations(result.reference, options.relations, options.seed);
  return true;
}

}  // namespace eval
