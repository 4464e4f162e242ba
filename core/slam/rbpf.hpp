#pragma once
// Rao-Blackwellized particle filter for grid SLAM (thesis ch. 6): each particle carries a pose,
// a weight, a trajectory (a leaf in the shared TrajectoryPool) and its own map (a table of
// copy-on-write patches in the shared pool).
//
// Per processed scan: the odometry since the last update is the control u; for each particle the
// scan is matched against its map starting from the odometry prediction; around the matched mode
// K poses are evaluated and weighted by observation likelihood times motion prior, giving the
// Gaussian improved proposal (mean, covariance, normaliser eta; eqs. 6.15-6.21); the new pose is
// drawn from it and the weight multiplied by eta. If matching fails the particle samples the
// motion model and is weighted by the observation likelihood. Resampling (low variance) happens
// only when N_eff = 1 / sum w^2 drops below a threshold. All storage is carved at init; an update
// that could exhaust a pool is refused before anything changes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/map/beam_model.hpp"
#include "core/math/rng.hpp"
#include "core/slam/motion_model.hpp"
#include "core/slam/scan_matcher.hpp"
#include "core/slam/slam_map.hpp"
#include "core/slam/trajectory_pool.hpp"

namespace core {

struct RbpfParams {
  std::size_t particles = 30;
  // The odometry error model of the proposal's prior, the heading search's range and the match
  // bound (plausible_sigmas): GMapping's defaults, which are about twice the error of Intel's raw
  // odometry and keep the search wide enough for its worst steps.
  MotionModelParams motion{};
  // The odometry's own error, which a particle whose match failed samples (thesis 6.3.1 and
  // 6.5.4: the odometry proposal). The drawn pose goes into the particle's map unchecked, so a
  // draw from the search's wider model spoils maps: on MIT Killian a failed match at a 42-degree
  // turn drew 27 degrees off and that lineage survived (docs/benchmarks/slam.md). Default: Intel's
  // raw odometry against its corrected log (per-step variances alpha 0.0125 rad^2/rad^2, 0.002
  // rad^2/m^2, 0.005 m^2/m^2, 0.002 m^2/rad^2, the perturbation benchmark's noise), as linear
  // sigmas: srr = sqrt(0.005), srt = sqrt(0.002), str = sqrt(0.002), stt = sqrt(0.0125).
  MotionModelParams fallback_motion{0.071, 0.045, 0.045, 0.112};
  ScanMatcherParams matcher{};
  double fullness = kDefaultFullness;  // occupancy above which a map cell can match a beam (GMapping)
  BeamModelParams beams{};            // map update
  double linear_update = 1.0;          // m travelled before the next update (GMapping linearUpdate)
  double angular_update = 0.5;         // rad turned (GMapping angularUpdate)
  double resample_threshold = 0.5;     // resample when N_eff < threshold * N (GMapping)
  // The matcher's heading search covers 3 sigma of the odometry's rotation error since the pose
  // was last fixed by a scan, at most max_rotation_search; when the odometry turned, up to
  // 3 stt (|rot1| + |rot2|) but at most max_turn_rotation_search. Turning is where the odometry's
  // heading goes wrong most (ACES under Intel-calibrated noise: 0.5-1.0 rad in one update while
  // turning in place), while a wide search on a straight stretch only finds wrong peaks in
  // featureless corridors (FHW); docs/benchmarks/slam.md.
  double max_rotation_search = 0.35;       // rad (3 sigma of Intel's raw odometry per update, about)
  double max_turn_rotation_search = 0.8;   // rad
  // Which heading search guides the others'. The robot turned by one amount since the last
  // update, whatever the particle, and what the odometry got wrong of it the scan tells every
  // particle alike. A guided particle starts from its odometry's prediction moved as far as its
  // guide's match moved the guide's (in the prediction's frame), and searches only the headings
  // from its odometry's to those its guide's search found worth climbing and settled on, and
  // follower_heading_search beyond (follow_proposal(), follower_match); where the scan then
  // fits its map with less than follower_retry_fit of the wide-kernel score it fits the
  // guide's, or its match fails, it searches in full as well and keeps the better fit.
  //  - kLineage (the default): each lineage, the copies one particle left at the last
  //    resampling, is guided by its first member, which searches in full. The lineages keep
  //    their own heading hypotheses, and within one a particle no longer climbs a wrong peak
  //    its relatives did not find. Measured against kNone (docs/benchmarks/slam.md, "Each
  //    lineage's heading search guides the lineage"): 11 % less time; the perturbed ACES and
  //    FHW closer to the reference over 48 seeds (0.289 m against 0.322, 0.230 against 0.247),
  //    MIT Killian over 32 (1.16 m against 1.53), the simulator's tours (0.120 m against
  //    0.162) and exploring with SLAM (98.32 % against 98.16 over 36 runs); Intel the same.
  //  - kBest (--heading-guide best): the best particle guides every other. 10 % less time, but
  //    one shared heading costs the filter its hypotheses: MIT Killian at 30 particles lost its
  //    loops worse (4.8 m against 1.7 m over eight seeds) ("Guided heading search"). With the
  //    followers at the guide's shift it is 5 % faster than kLineage, but the perturbed FHW
  //    loses again (0.266 m against 0.215 over sixteen seeds).
  //  - kNone: every particle searches in full (the default until the eighteenth session).
  enum class HeadingGuide : std::uint8_t { kNone, kLineage, kBest };
  HeadingGuide heading_guide = HeadingGuide::kLineage;
  double follower_heading_search = 0.0525;  // rad, three search steps
  // What a guided particle's match does. kSearch (the default): the heading search around its
  // guide's turns (follower_heading_search), the climb and the alignment. kAlign: only the
  // alignment, from its prediction moved and turned as its guide's match moved and turned the
  // guide's (--follower-match align). Measured (docs/benchmarks/slam.md, "Each lineage's
  // heading search guides the lineage"): kAlign meets the 5 ms goal on Intel (4.90-4.98 ms
  // against 5.75-5.81, ten seeds 0.0637 m), but the lineage guide's gain on the perturbed logs
  // is gone (ACES 0.318 m over 32 seeds against 0.261) and exploring with SLAM maps less.
  enum class FollowerMatch : std::uint8_t { kSearch, kAlign };
  FollowerMatch follower_match = FollowerMatch::kSearch;
  double follower_retry_fit = 0.95;
  // A scan the gating skips is matched against the best particle's map (one particle, the
  // heading search included): the matched pose goes into the gated log instead of the odometry's,
  // and the next update starts every particle's prediction from it (the motion since the last
  // update is the matched one, then odometry). The odometry's error no longer piles up between
  // updates, where gating on its (wrong) rotation let 1 rad of heading error through.
  bool match_gated_scans = true;
  // A match is taken only where the odometry's error model allows it: within plausible_sigmas
  // standard deviations of the odometry's prediction (MotionModelParams::position_tolerance)
  // plus plausible_floor for the matcher's own error; beyond, it counts as failed (thesis
  // 6.5.4: the odometry proposal). Parallel to long walls a scan looks the same wherever the
  // robot is, and the sparse cells that grazing beams left in the map match best exactly where
  // they were made: in the simulator's hall, with exact odometry, the gated scans' matches held
  // the estimate at the start while the robot drove 3 m (docs/benchmarks/slam.md). The bound is
  // loose (1 m of travel: 0.47 m); no Intel match comes near it. 0: no check.
  double plausible_sigmas = 3.0;
  double plausible_floor = 0.05;  // m, one cell
  // Proposal sampling grid around the matched pose (GMapping llsamplerange / llsamplestep,
  // lasamplerange / lasamplestep): 3 x 3 x 3 poses.
  double sample_range_xy = 0.01;
  double sample_step_xy = 0.01;
  double sample_range_theta = 0.005;
  double sample_step_theta = 0.005;
  // Which poses of that grid are scored (thesis eqs. 6.15-6.21 leave the K samples open):
  // kGrid every one (GMapping's 27); kSplit the position grid at the mode's heading and the
  // headings at the mode's position (9 + 2 = 11), which leaves the Gaussian no coupling between
  // heading and position. The split takes 9-10 % less time per Intel update (alternating rounds)
  // and is as accurate, within the seeds' spread, on Intel (twenty seeds), the perturbed ACES and
  // FHW (64 seeds), CSAIL, MIT Killian at 30 particles and exploring; but MIT Killian at 80
  // particles breaks more often (24 seeds: ATE 25.0 m against 14.1 m), so the grid stays the
  // default (docs/benchmarks/slam.md, "Eleven proposal samples").
  enum class ProposalSamples : std::uint8_t { kGrid, kSplit };
  ProposalSamples proposal_samples = ProposalSamples::kGrid;
  // The weights take the log observation likelihood divided by observation_gain * particles,
  // as GMapping's normalize() does (gain 1 / (obsSigmaGain N)). Beams are not independent, so
  // the raw product is far too peaked. GMapping's default `ogain` is 3; with 1 (ours until the
  // eighth session) resampling came 1.6 times as often, and on Intel one seed in ten lost the
  // hypothesis that closes the first loop (seed 2: 0.143 m; with 3, twenty seeds 0.064-0.068 m,
  // docs/benchmarks/slam.md "Observation gain").
  double observation_gain = 3.0;
  Pose2 start{};                       // map-frame pose of the first scan
  std::uint64_t seed = 1;
  GridGeometry map_geometry{};
  // Sized so the default configuration (30 particles, 102.4 m map) reserves under 64 MiB; runs
  // with more particles get more (firmware/run/slam_setup.cpp). 4232 bytes per patch (cells,
  // full-cell bits, count, free-list entry).
  std::size_t patch_pool_size = 14500;
  std::size_t trajectory_nodes = 65536;
  // Scans skipped by the update gating, logged for trajectory.txt (see GatedScan): 24 bytes each,
  // 384 KiB; a longer run counts the rest in unlogged_scans. Intel has 121, FR079 4222, a 15-min
  // exploration at 10 Hz about 8000.
  std::size_t gated_log_capacity = 16384;
};

// A scan the update gating skipped, so that trajectory.txt can hold one pose per processed scan
// (as GMapping logs every scan): its odometry since the last update, the same for every particle,
// and which update it follows (0: the first scan). A particle's pose at that scan is its pose at
// that update (the update-th node of its path) composed with `motion`. Kept outside the
// trajectory tree so that logging it never takes nodes the updates need.
struct GatedScan {
  hal::TimeUs stamp = 0;
  float motion_x = 0.0f, motion_y = 0.0f, motion_theta = 0.0f;
  std::uint32_t after_update = 0;
};

enum class UpdateResult : std::uint8_t {
  kFirstScan,  // the map was started at the start pose
  kSkipped,    // not enough motion since the last update (gating)
  kUpdated,
  kRefused,    // a pool could be exhausted: nothing changed, counted in refused_updates()
  kRejected,   // bad input (non-finite odometry, no usable beams)
  kPending,    // an update is under way: continue_update() carries it on
};

struct RbpfStats {
  std::uint64_t updates = 0;
  std::uint64_t skipped = 0;
  std::uint64_t refused_updates = 0;
  std::uint64_t rejected_inputs = 0;
  std::uint64_t resamplings = 0;
  std::uint64_t match_failures = 0;   // particle-updates that fell back to the motion model
  std::uint64_t gated_matches = 0;    // gated scans whose match fixed the pose (match_gated_scans)
  std::uint64_t implausible_matches = 0;  // matches beyond the odometry's error bound (plausible_sigmas)
  std::uint64_t guided_proposals = 0;     // proposals whose heading search another's guided
  std::uint64_t follower_retries = 0;     // guided matches done again with the full heading search
  std::uint64_t evaluations = 0;      // scan-likelihood evaluations
  std::uint64_t unlogged_scans = 0;   // gated scans beyond the gated log's capacity
  double last_neff = 0.0;
};

class Rbpf {
 public:
  Status init(Arena& arena, const RbpfParams& params);

  // One scan with the odometry pose measured at its time: begin_update() and continue_update()
  // until it is done, in one call.
  UpdateResult update(const hal::LaserScan& scan, const Pose2& odometry, hal::TimeUs stamp);

  // The same update split into bounded steps, so that a control loop can spread it over several
  // cycles (DESIGN.md section 4): begin_update() gates, matches a gated scan, or prepares the
  // matcher and returns kPending; then each continue_update() computes the proposals of up to
  // `max_particles` more particles (0: all that remain); the one that computes the last of them
  // weighs and resamples (or refuses: kRefused), and the scan goes into up to `max_particles`
  // maps per call after that, the last returning kUpdated. The particles are taken in the same
  // order and draw from the same generator as in one call, so the result is bit-identical
  // however the update is split. `scan` must be the same, unchanged, in every call of one
  // update. While the proposals are pending, current_pose() is the estimate before the update;
  // once they are weighed, the new one. begin_update() refuses a new scan while an update is
  // pending (kRejected, counted in rejected_inputs).
  UpdateResult begin_update(const hal::LaserScan& scan, const Pose2& odometry, hal::TimeUs stamp);
  UpdateResult continue_update(const hal::LaserScan& scan, std::size_t max_particles);
  bool update_pending() const { return pending_.active; }

  // The best particle's pose at its last update, moved by the matched gated scan since (if any)
  // and the odometry after it.
  Pose2 current_pose(const Pose2& odometry) const;
  std::size_t best_particle() const;
  const SlamMap& map(std::size_t particle) const { return current_[particle].map; }
  const Pose2& pose(std::size_t particle) const { return current_[particle].pose; }
  // The first of the particle's lineage: the copies of one particle at the last resampling (or
  // at the first scan), which HeadingGuide::kLineage lets it guide.
  std::size_t lineage(std::size_t particle) const { return lineage_[particle]; }
  NodeHandle leaf(std::size_t particle) const { return current_[particle].leaf; }
  const TrajectoryPool& trajectories() const { return trajectories_; }
  const ScanMatcher& matcher() const { return matcher_; }
  std::span<const GatedScan> gated_scans() const { return {gated_.data(), gated_count_}; }
  const SlamPatchPool& patch_pool() const { return pool_; }
  std::span<const double> normalized_weights() const { return {weights_.data(), params_.particles}; }
  const RbpfStats& stats() const { return stats_; }
  const RbpfParams& params() const { return params_; }

 private:
  struct Particle {
    Pose2 pose{};
    double log_weight = 0.0;
    SlamMap map;
    NodeHandle leaf = kNoNode;
  };

  // The improved proposal of one particle (eqs. 6.15-6.21), before the draw: the matched mode,
  // the Gaussian around it and the weight gain log eta; or `failed` when matching found no
  // information (then the motion model is sampled, 6.5.4).
  struct Proposal {
    bool failed = false;
    Pose2 mode{};
    double mean[3] = {0.0, 0.0, 0.0};         // offset of the Gaussian's mean from the mode
    double chol[3][3] = {{0.0}, {0.0}, {0.0}};  // lower Cholesky factor of its covariance
    double gain = 0.0;
    double fit = 0.0;  // the wide kernel's score of the mode on every beam (when asked for)
  };
  // The matcher starts from the odometry's prediction moved by `correction` (x ahead and y to
  // the left in the prediction's frame, m; theta a turn, rad) and searches headings within
  // `search` of that; `fit`: also score the mode for Proposal::fit.
  // hill_climb: as ScanMatcher::optimize().
  void compute_proposal(Particle& p, const OdometryDelta& u, const Pose2& correction, double search, bool fit,
                        Proposal& out, bool hill_climb = true);
  // What a guide's match corrected of its odometry's prediction: the heading turns it found
  // worth climbing (0 included) and settled on, the least and the greatest; and the shift of
  // its position, in the prediction's frame (x ahead, y to the left).
  struct Guidance {
    double low = 0.0, high = 0.0;
    double shift_x = 0.0, shift_y = 0.0;
    double settled = 0.0;  // the turn its match settled on
  };
  // The guidance of the match compute_proposal() just made for `guide`.
  Guidance guidance_of(const Particle& guide, const OdometryDelta& u, const Proposal& q) const;
  // A particle's proposal guided by its guide's heading corrections (see heading_guide), with
  // the full search as the fallback.
  void follow_proposal(Particle& p, const OdometryDelta& u, double search, const Guidance& guidance,
                       double guide_fit, Proposal& out);
  // The heading search range for a scan at `odometry` (see max_rotation_search).
  double heading_search(const Pose2& odometry) const;
  // The motion since the last update as the filter believes it: up to the last gated scan whose
  // match fixed the pose, that match; odometry from there.
  Pose2 motion_since_update(const Pose2& odometry) const;
  // Whether `mode` lies within the error bound of odometry motion u around `predicted` (the
  // pose u leads to).
  bool plausible(const Pose2& predicted, const OdometryDelta& u, const Pose2& mode) const;
  // Matches a gated scan against the best particle's map; on success records the fix and returns
  // true with `moved` (the matched motion since the last update). `u_odometry`: the odometry's
  // motion since the update.
  bool match_gated(const hal::LaserScan& scan, const Pose2& odometry, const OdometryDelta& u_odometry,
                   const Pose2& since, Pose2& moved);
  Pose2 draw(Particle& p, const Proposal& q, const OdometryDelta& u, double& log_weight_gain);
  // Appends a scan skipped by the gating to the gated log (a refused update logs nothing).
  void log_gated(const Pose2& moved, hal::TimeUs stamp);
  bool enough_capacity(const hal::LaserScan& scan, std::span<const Pose2> poses);
  void normalize();
  void resample();
  // The scan into the maps of the particles from `from` on (a group of copies from its first),
  // at their poses (after resampling): up to max_maps integrations (0: all). Returns the first
  // particle not done (the particle count when all are).
  std::size_t integrate_scan(const hal::LaserScan& scan, std::size_t from, std::size_t max_maps);

  RbpfParams params_{};
  OdometryMotionModel motion_;
  OdometryMotionModel fallback_;  // fallback_motion
  ScanMatcher matcher_;
  Rng rng_;
  SlamPatchPool pool_;
  FullCellRule full_rule_{kDefaultFullness};  // which cells can match, for every map
  TrajectoryPool trajectories_;
  // Two particle sets: resampling writes the survivors into the other set, then swaps.
  std::array<Particle, config::kMaxParticles> set_a_{};
  std::array<Particle, config::kMaxParticles> set_b_{};
  Particle* current_ = set_a_.data();
  Particle* spare_ = set_b_.data();
  std::array<double, config::kMaxParticles> weights_{};
  std::array<Pose2, config::kMaxParticles> new_poses_{};
  std::array<double, config::kMaxParticles> gains_{};
  std::array<std::size_t, config::kMaxParticles> selected_{};
  // twin_[i] = j < i when particle i is a copy of particle j made by resampling (or the first
  // scan) and neither has changed since: same map, same pose, hence the same match and the same
  // proposal; only the draw from it differs. twin_[i] = i otherwise.
  std::array<std::size_t, config::kMaxParticles> twin_{};
  std::array<Proposal, config::kMaxParticles> proposals_{};
  // lineage_[i]: the first of the particles that were copies of one particle at the last
  // resampling (or at the first scan), particle i among them; the lineage's guide
  // (HeadingGuide::kLineage). lineage_guidance_[j]: guide j's guidance in this update.
  std::array<std::size_t, config::kMaxParticles> lineage_{};
  std::array<Guidance, config::kMaxParticles> lineage_guidance_{};
  // compute_proposal() scratch: the sample poses and their evaluations (scored in one batch).
  std::array<Pose2, config::kMaxProposalSamples> samples_{};
  std::array<MatchResult, config::kMaxProposalSamples> sample_matches_{};
  std::span<GatedScan> gated_{};
  std::size_t gated_count_ = 0;
  std::span<std::uint8_t> touched_{};  // per patch, scratch for the capacity check
  std::span<std::uint8_t> clones_{};  // per pool patch: clones of it counted by the capacity check
  GridGeometry patch_grid_{};
  bool started_ = false;
  Pose2 last_odometry_{};
  // The last gated scan whose match fixed the pose: its odometry and its matched motion since
  // the last update (relative to the pose of the particle it was matched on).
  bool gated_fix_ = false;
  Pose2 fix_odometry_{};
  Pose2 fix_motion_{};
  RbpfStats stats_{};
  // What begin_update() worked out for the particles' proposals, and the next particle to take.
  struct PendingUpdate {
    bool active = false;
    OdometryDelta u{};
    double search = 0.0;
    bool follow = false, led = false;  // HeadingGuide::kBest; its lead's match succeeded
    std::size_t lead = 0;
    Guidance lead_guidance{};
    Pose2 odometry{};
    hal::TimeUs stamp = 0;
    bool integrating = false;  // the proposals are drawn and weighed; the maps take the scan
    std::size_t next = 0;      // the next particle to propose for, or to integrate
  };
  PendingUpdate pending_{};
};

}  // namespace core
