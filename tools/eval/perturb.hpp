#pragma once
// Synthetic odometry for real scans: reads a corrected CARMEN log (GMapping's result, taken as
// the reference trajectory), replaces every scan's poses by a noisy odometry trajectory and
// writes (1) the new log, which a SLAM run then sees with only noisy odometry, and (2) a
// Kummerle relations file between reference scan pairs, so kummerle_eval can score that run.
//
// The noisy trajectory starts at the reference's first pose and integrates, scan by scan, the
// reference step perturbed by the odometry model of odometry_noise.hpp. Both pose fields of each
// scan line get the noisy robot pose (ROBOTLASER1: laser pose = noisy robot pose (+) the logged
// laser mount offset). ODOM lines are dropped: in the corrected logs they hold the corrected
// trajectory, which would leak the answer. PARAM, NEFF and comment lines are not copied; the new
// log starts with comment lines recording the input and the parameters.
//
// Relations (between the reference poses of scans i < j, in the robot frame, using the scans'
// ipc timestamps): every pair with j - i <= near_steps, plus far_pairs pairs drawn uniformly among
// those with j - i > near_steps (local accuracy and loop-scale accuracy). The far pairs use their
// own random stream (seed-derived), so changing the relation plan leaves the noise unchanged.
#include <cstdint>
#include <string>
#include <vector>

#include "tools/eval/odometry_noise.hpp"
#include "tools/eval/trajectory_io.hpp"

namespace eval {

struct RelationPlan {
  std::size_t near_steps = 5;
  std::size_t far_pairs = 1000;
};

struct PerturbOptions {
  OdometryNoise noise{};
  std::uint64_t seed = 1;
  RelationPlan relations{};
  // > 0: scan i of the new log (and its relations) gets both stamps i * retime_period seconds,
  // for logs whose stamps are corrupt (MIT Killian's corrected log: -0.45 s, then 4.29e9 s for
  // almost every scan, so no relation could be matched by time).
  double retime_period = 0.0;
};

struct PerturbResult {
  std::size_t scans = 0;
  std::size_t odom_lines_dropped = 0;
  std::vector<StampedPose> reference;  // robot pose of each scan, as logged
  std::vector<StampedPose> noisy;      // the noisy odometry written to the new log
  std::vector<Relation> relations;
};

// Builds the relations of `plan` from a reference trajectory (deterministic given the seed).
std::vector<Relation> make_relations(const std::vector<StampedPose>& reference,
                                     const RelationPlan& plan, std::uint64_t seed);

// Reads `in_path`, writes `out_path` (gzip if it ends in .gz). The relations are returned in the
// result (the CLI writes them). False with `error` on any I/O failure.
bool perturb_log(const std::string& in_path, const std::string& out_path,
                 const PerturbOptions& options, PerturbResult& result, std::string& error);

}  // namespace eval
