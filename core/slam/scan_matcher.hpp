#pragma once
// Scan matching against a particle's own map (thesis 6.3.1; GMapping's endpoint-neighbourhood
// model). For each beam the endpoint is compared with the mean endpoints stored in the cells of
// a small window around it; a cell counts only if it is "full" and the cell one step back along
// the beam is not (so a beam cannot match the far side of a wall). The matched distance d gives
//   score      sum exp(-d^2 / sigma)                  (what hill climbing maximises)
//   likelihood sum -d^2 / likelihood_sigma, or null_likelihood for an unmatched beam
//                                                      (log p(z | m, x) up to a constant)
//
// Speed (docs/benchmarks/slam.md): almost all of an update is spent here, evaluating poses that
// lie within a cell or two of each other (hill-climbing moves, the proposal's sample grid). So a
// pose can be evaluated against a *window cache*: for an anchor pose, the fullness of each beam's
// (2 kernel + 2 margin + 3)^2 block around its endpoint as a bitboard, with the full cells' mean
// endpoints. A beam whose window at the evaluated pose lies inside its cached block finds its
// candidates (full, in the window, not full one cell back) with a few bit operations; any other
// beam reads the map. Both paths run the same arithmetic, so a cached evaluation is bit-identical to
// a direct one (tested); the cache only changes the cost.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/config.hpp"
#include "core/math/pose2.hpp"
#include "core/memory/arena.hpp"
#include "core/slam/slam_map.hpp"
#include "core/status.hpp"
#include "hal/laser.hpp"

namespace core {

struct ScanMatcherParams {
  double sigma = 0.05;              // m^2 in exp(-d^2/sigma): GMapping `sigma`
  double likelihood_sigma = 0.075;  // GMapping `lsigma`
  // Log-likelihood of a beam that matches nothing: GMapping's nullLikelihood (-0.5) divided by
  // lsigma, which is what its likelihoodAndScore() adds (noHit = nullLikelihood / lsigma).
  double null_likelihood = -0.5 / 0.075;
  int kernel = 1;                   // window half-size in cells: GMapping `kernelSize` (at most kMaxKernel)
  double usable_range = 30.0;       // m; longer beams are not used for matching (GMapping maxUrange)
  int beam_skip = 0;                // use every (beam_skip+1)-th beam (GMapping `lskip`)
  // A beam whose endpoint lies closer than this (m, in the robot frame) to the endpoint of the
  // last beam kept is left out of the heading search, the climb, the proposal and the fit (0:
  // every beam is used). On a near wall consecutive beams end in the same cell: they cost
  // evaluations and add weight, not position (at 5 cm: 31 % of Intel's valid beams, 50 % of
  // CSAIL's 361-beam scans). Each kept beam counts in the weights for the beams it stands for
  // (beams_per_kept()), so they stay as sharp as on every beam. The alignment, the surface
  // normals and the map update take every beam: aligned on the kept beams only, the perturbed
  // FHW lost (0.285 m against 0.228 on seeds 1-16), since the first beam of each group is kept
  // and the alignment's point-to-point part pulls it towards the cell mean its group made.
  // At 5 cm Intel's update takes 18 % less time; Intel (twenty seeds), ACES, FHW and the
  // exploring runs stay within their seed spread, MIT Killian improves (1.69 m against 2.17
  // over 48 seeds; docs/benchmarks/slam.md, "Endpoint thinning on by default").
  double min_endpoint_spacing = 0.05;
  double linear_step = 0.05;        // m, first hill-climbing step (GMapping `lstep`)
  double angular_step = 0.05;       // rad (GMapping `astep`)
  // Step halvings (GMapping `iterations`: 5). Two suffice here (steps 5 and 2.5 cm): below that
  // the alignment takes over, and the climb's finer steps changed nothing on Intel but time.
  int refinements = 2;
  // The climb scores every climb_stride-th beam. On the nearly flat wide kernel every other beam
  // finds the same basin (twenty Intel seeds: 0.0687 m mean against 0.0725 m with every beam,
  // docs/benchmarks/slam.md); the alignment after it uses every beam. 4 lost a seed.
  int climb_stride = 2;
  // After the climb on the wide kernel, an alignment from its result on the sharp kernel
  // exp(-d^2 / refine_sigma) (0: none): each endpoint is paired with the mean of its best cell,
  // weighted by the kernel, the pose is moved to fit the pairs (refine_to_lines below), and that
  // repeats until the pose stops moving (at most refine_iterations times); the best-scoring
  // pose wins. The wide kernel is nearly
  // flat inside its window (0.9-1.0 per matched beam), so it mostly counts matched beams and its
  // climb stops anywhere on a plateau; the sharp one (d = 5 cm scores e^-1) pulls the endpoints
  // onto the cell means. The wide climb keeps its basin for Intel's large odometry errors.
  // Values from ten-seed runs on Intel (docs/benchmarks/slam.md).
  double refine_sigma = 0.0025;  // m^2
  int refine_iterations = 20;
  // The alignment has settled when a pass moves the pose by less than refine_tolerance in x and
  // y (m) and refine_angular_tolerance in heading (rad). The heading settles slowest: where it
  // is seen only by beams that pair once it is nearly right (a corridor ahead), a pass turns the
  // pose by a fraction of a milliradian. Point-to-point needs 1e-4 for both (1e-3 lost accuracy
  // on Intel); point-to-line 1e-3 m, but a 1e-3 rad heading tolerance lost FHW seeds and the
  // corridor test, and 3e-4 lost an Intel seed (docs/benchmarks/slam.md).
  double refine_tolerance = 1e-3;           // m
  double refine_angular_tolerance = 1e-4;   // rad
  // The alignment refines the climb's pose by a cell or two. Where its pairing degenerates (few
  // pairs, most on one wall of a long corridor) one closed-form step can leap metres: on MIT
  // Killian under the perturbation benchmark 337 alignments of one run moved more than 0.3 m,
  // up to 57 m and 3 rad, and the best particle jumped 13 m. No alignment on Intel, ACES, FHW
  // or FR079 moved more than 0.3 m. A step that would leave these bounds around the
  // alignment's start ends it; the best pose visited so far stands.
  double refine_max_shift = 0.3;  // m
  double refine_max_turn = 0.2;   // rad
  // The alignment's model. Point-to-point (false) solves the rigid motion that pulls each
  // endpoint onto its cell mean, in closed form; along a wall the cell means then tug the
  // endpoints sideways, and an endpoint past a wall's mapped end pulls towards its last cell.
  // Point-to-line (true) takes each residual along the scan's local surface normal
  // (Gauss-Newton), plus refine_along times the full residual, which keeps the motion along a
  // featureless corridor determined. Chosen on Intel, the perturbed ACES and FHW and the
  // simulator (docs/benchmarks/slam.md, "The alignment to lines").
  bool refine_to_lines = true;
  double refine_along = 0.3;
  // Surface normals from the endpoints of the two beams on either side within normal_reach of
  // it per beam step; the points must lie on a line: the spread across it at most
  // normal_flatness times the spread along it (both variances).
  double normal_reach = 0.3;       // m
  double normal_flatness = 0.05;
  // Before hill climbing, headings within +-search_range of the start are tried in steps of
  // search_step on every search_stride-th beam, and the climb starts from the best: raw odometry
  // heading errors of 10-25 deg between updates (Intel) are outside hill climbing's basin.
  double rotation_search_step = 0.0175;  // rad (1 deg)
  int rotation_search_stride = 4;
  // The coarse heading score (every 4th beam) can put the right heading below a wrong one, more
  // often the wider the search. So besides its best, up to heading_peaks - 1 other local maxima
  // that score at least peak_ratio of the best and lie at least peak_separation steps from every
  // peak already chosen are climbed and aligned too, and the one whose aligned pose scores best
  // on every beam with the wide kernel wins (1: the best coarse peak only). The wide kernel on
  // every beam says how much of the scan the map explains; the sharp kernel that the alignment
  // maximises rewards a few beams lying exactly on a wall and chose wrong headings on the
  // perturbed logs. Two peaks (ratio 0.9, sharp judge) or three lost seeds of ACES / FHW under
  // the 0.8 rad search; four did not (docs/benchmarks/slam.md).
  int heading_peaks = 4;
  double peak_ratio = 0.8;
  int peak_separation = 5;
  // The start's own heading (the odometry's prediction, or a follower's guided start) is climbed
  // and aligned as one more peak whenever no peak lies within peak_separation of it; the fit
  // judges it with the others. The coarse scores are taken at the start's position, and where
  // that position is off a wrong heading can outscore the right one there: on MIT Killian (seed 4,
  // a 47-degree turn into an unmapped corridor) most particles' lists held only peaks 10-15
  // degrees off, and the few that also climbed near 0 fitted much better (40-55 against 28-38).
  // GMapping climbs from the prediction alone. With min_matched_fraction 0.05: Intel seeds 1-10
  // 0.0633 m against 0.0644, the perturbed ACES and FHW better over 32 seeds each, MIT Killian
  // about the same at 30 particles and better at 80. It costs 6 % more evaluations and 10 % more
  // time per Intel update, 25 % on CSAIL (docs/benchmarks/slam.md, "The start's own heading
  // climbed as well"), so it is off by default (`--start-heading climb`).
  bool climb_start_heading = false;
  // The match fails (no information in the scan, thesis 6.5.4) when fewer than this share of
  // the used beams found a partner in the map. Low, because on sparse logs (MIT Killian: a scan
  // every 1.1 m) a scan entering an unmapped corridor pairs 12-14 % of its beams and still has
  // the right heading, while the odometry fallback scatters the particles' headings and the
  // maps keep the error. With 0.25 instead: Killian 4.83 m mean over four seeds against 1.39 m,
  // ACES seed 3 1.49 m against 0.25 m; Intel, FR079 and the simulator are unchanged; 0.05 scores
  // like 0.10 (docs/benchmarks/slam.md). GMapping falls back only on a zero score. With
  // climb_start_heading, 0.05 (`--start-heading climb` sets both): the climbed start alone lost MIT
  // Killian seed 3 through a failed match at a turn. 0.05 alone lost Killian seeds 18 and 21
  // (6.3, 8.2 m), so the default stays 0.10 (docs/benchmarks/slam.md).
  double min_matched_fraction = 0.10;
  // Window cache: cells of margin around each beam's kernel window at the anchor pose. A beam
  // whose endpoint cell moved at most this far from the anchor's is scored from the cache.
  // kernel + cache_margin must be at most 2 (the cache's 8 x 8 bitboard); beyond that every beam
  // reads the map (same results, slower).
  int cache_margin = 1;
};

// Which sums an evaluation needs: hill climbing uses the score only, the proposal the likelihood
// only (the other stays 0).
enum class MatchTerms : std::uint8_t { kScore, kLikelihood, kBoth };

struct MatchResult {
  double score = 0.0;
  double log_likelihood = 0.0;
  std::uint32_t matched = 0;  // beams that found a full cell in the window
  std::uint32_t used = 0;     // beams considered
  std::uint32_t direct = 0;   // beams scored by reading the map (not from the window cache)
};

class ScanMatcher {
 public:
  // A window row (2 kernel + 1 cells) is read as one 32-bit word of full-cell bits.
  static constexpr int kMaxKernel = 15;
  // Heading peaks one optimisation can climb (heading_peaks is clamped to it).
  static constexpr int kMaxHeadingPeaks = 8;
  // Steps of the heading search on each side (rotation_range / rotation_search_step is clamped to it).
  static constexpr int kMaxHeadingSteps = 64;

  // Poses the batched evaluate_cached() scores side by side.
  static constexpr std::size_t kLanes = 4;
  // A batch's last poses, when at most this many are left, go one at a time: a lane pass costs
  // about as much with one or two poses as with four (the climb's five moves are four and one).
  static constexpr std::size_t kMinLaneBatch = 3;

  explicit ScanMatcher(const ScanMatcherParams& p = {}) { set_params(p); }
  void set_params(const ScanMatcherParams& p);
  const ScanMatcherParams& params() const { return p_; }

  // Carves the window cache. Without it every evaluation reads the map (same results, slower).
  Status init(Arena& arena);

  // Precomputes the beam endpoints (and the points one cell back) in the robot frame. Called
  // once per scan; the result is shared by every particle.
  void prepare(const hal::LaserScan& scan, const Pose2& laser_mount, double resolution);

  // `stride` > 1 evaluates every stride-th prepared beam only (coarse searches).
  MatchResult evaluate(const SlamMap& map, const Pose2& pose, std::size_t stride = 1,
                       MatchTerms terms = MatchTerms::kBoth) const;

  // Fills the window cache for `map` around `pose`. evaluate_cached() must then be given the
  // same map, unchanged.
  void anchor(const SlamMap& map, const Pose2& pose);
  // Same result as evaluate(map, pose) (bit for bit), from the cache where it covers a beam.
  MatchResult evaluate_cached(const SlamMap& map, const Pose2& pose, std::size_t stride = 1,
                              MatchTerms terms = MatchTerms::kBoth) const;
  // out[j] = evaluate_cached(map, poses[j], stride, terms) for every j, bit for bit, several poses
  // per pass over the beams: each beam's cached window serves them all, and their arithmetic
  // runs side by side in vector lanes (the hill-climbing moves, the proposal's samples).
  void evaluate_cached(const SlamMap& map, std::span<const Pose2> poses, std::size_t stride, MatchTerms terms,
                       std::span<MatchResult> out) const;

  // A heading search over +-rotation_range (0: none), hill climbing (GMapping's optimiser: six
  // moves, halving steps), then the sharp-kernel alignment; from the other heading peaks as well
  // when the search found some nearly as good (heading_peaks). Returns the best pose; `best`
  // receives its alignment's score and beam counts (no likelihood); `evaluations` counts map
  // evaluations spent (coarse ones included). Leaves the window cache anchored near the returned pose.
  // hill_climb false: the alignment starts at `start` itself, which another match already put in
  // its basin (RbpfParams::FollowerMatch::kAlign).
  Pose2 optimize(const SlamMap& map, const Pose2& start, double rotation_range, MatchResult& best,
                 std::uint32_t& evaluations, bool hill_climb = true);

  // The heading search's scores: scores[steps + k] = evaluate(map, start turned by k
  // rotation_search_step, rotation_search_stride, kScore).score for |k| <= steps (at most
  // kMaxHeadingSteps; at k = 0 the start itself), bit for bit. Each beam is taken at every
  // heading in turn, so that a window that stays in one cell is read from the map once.
  void heading_scores(const SlamMap& map, const Pose2& start, int steps, double* scores);

  // The window cache no longer serves the evaluated pose: a quarter of its beams read the map
  // directly. Re-anchoring there pays; results never depend on it.
  static bool cache_stale(const MatchResult& r) { return 4 * r.direct > r.used; }
  bool failed(const MatchResult& r) const {
    return r.used == 0 || static_cast<double>(r.matched) < p_.min_matched_fraction * r.used;
  }
  std::size_t beams() const { return count_; }
  // Valid beams of the prepared scan per beam the match uses (1 without thinning, see
  // min_endpoint_spacing).
  double beams_per_kept() const {
    return kept_count_ == 0 ? 1.0 : static_cast<double>(count_) / static_cast<double>(kept_count_);
  }
  std::size_t kept_beams() const { return kept_count_; }
  // Cache fills done since construction (for the benchmark's accounting).
  std::uint64_t anchors() const { return anchors_; }
  // Optimisations that also climbed from other heading peaks, and those where another peak won.
  std::uint64_t second_starts() const { return second_starts_; }
  std::uint64_t second_wins() const { return second_wins_; }
  // The heading offsets from its start of the peaks the last optimize() climbed: the least and
  // the greatest (both 0 without a heading search).
  double last_peaks_low() const { return peaks_low_; }
  double last_peaks_high() const { return peaks_high_; }

 private:
  // Hill climbing on every climb_stride-th beam, scored with the kernel exp(-d^2 / sigma), from the window cache.
  Pose2 climb(const SlamMap& map, const Pose2& start, MatchResult& result, std::uint32_t& evaluations);
  // The one evaluation loop behind every score: per beam, the nearest full cell mean in its window
  // (from the window cache with use_cache where it covers the beam, else read from the map; same
  // arithmetic either way) goes to sink.beam(index, beam, endpoint_x, endpoint_y, d2 or kNoMatch,
  // mean_x, mean_y, direct), the endpoint at `pose` in cells (0, 0 for a pose that sees nothing).
  // Only the kept beams (min_endpoint_spacing) with kKept, every beam with kAll.
  enum class Beams { kKept, kAll };
  template <class Sink>
  void visit(const SlamMap& map, const Pose2& pose, std::size_t stride, bool use_cache, Beams beams,
             Sink& sink) const;
  MatchResult score(const SlamMap& map, const Pose2& pose, std::size_t stride, bool use_cache, double sigma,
                    MatchTerms terms) const;
  // Up to kLanes poses side by side (evaluate_cached()'s batches); false, with nothing written,
  // when a pose lies so far out that it sees nothing.
  template <MatchTerms kTerms>
  bool score_lanes(const SlamMap& map, const Pose2* poses, std::size_t count, std::size_t stride, MatchResult* out) const;
  // Alignment on the kernel exp(-d^2 / sigma): pair each endpoint with its nearest cell mean,
  // fit the pose to the kernel-weighted pairs (to lines or to points, refine_to_lines), repeat
  // until it settles; the best pose wins.
  Pose2 align(const SlamMap& map, const Pose2& start, double sigma, int iterations, MatchResult& result,
              std::uint32_t& evaluations);
  // normals_ of the prepared beams (see normal_reach), reach in cells.
  void estimate_normals(double reach);
  // Climb and alignment from `start` (the cache anchored there first).
  Pose2 climb_and_align(const SlamMap& map, const Pose2& start, MatchResult& result, std::uint32_t& evaluations,
                        bool hill_climb);
  // The heading search's local maxima to climb, best first (see heading_peaks); returns how many.
  int heading_peaks(const double* scores, int steps, int best_k, int* peaks) const;

  struct Beam {
    double hit_x, hit_y;    // endpoint in the robot frame, in cells
    double free_x, free_y;  // one cell back along the beam, in cells
  };
  // A beam's cached block: the cells within kernel + cache_margin of its endpoint cell at the
  // anchor pose, plus one cell around them (the "behind" cells of the border), as a bitboard of
  // full cells, 8 bits per row, block cell (bx, by) at bit by * 8 + bx with the anchor endpoint
  // cell at (r + 1, r + 1), r = kernel + cache_margin; and the mean endpoint of each full cell.
  // With the bitboard, the candidates of an evaluated endpoint (full, inside its window, free
  // behind) are a few AND and shift operations, and only those are visited.
  static constexpr int kBoardSide = 8;
  // Bits a block can use: it is at most kBoardSide - 1 cells wide and high.
  static constexpr int kBoardCells = (kBoardSide - 1) * kBoardSide;
  struct Window {
    std::int32_t x = 0, y = 0;  // anchor endpoint cell
    std::uint64_t full = 0;
    bool cached = false;
    // (x, y) of each full cell's mean endpoint in cells, per bit: computed once at the anchor
    // rather than from the cell's byte offsets at every evaluation (float holds it exactly).
    std::array<std::array<float, 2>, kBoardCells> mean{};
  };
  // Cells around a block centre that lie in the kernel window, per offset of the evaluated
  // endpoint cell from the anchor's: window_masks_[(ddy + margin) * (2 margin + 1) + ddx + margin].
  static constexpr int kMaxCacheReach = (kBoardSide - 3) / 2;  // kernel + cache_margin
  static constexpr int kMaxWindowShifts = (2 * kMaxCacheReach + 1) * (2 * kMaxCacheReach + 1);

  ScanMatcherParams p_;
  std::array<Beam, config::kMaxBeams> beams_{};
  std::array<std::array<float, 2>, config::kMaxBeams> normals_{};  // robot frame; (0, 0): none
  std::size_t count_ = 0;
  // Which beams the evaluations use (min_endpoint_spacing), and how many.
  std::array<bool, config::kMaxBeams> kept_{};
  std::size_t kept_count_ = 0;
  double resolution_ = 0.05;
  std::span<Window> windows_{};
  std::array<std::uint64_t, kMaxWindowShifts> window_masks_{};
  bool cacheable_ = false;  // kernel + cache_margin <= kMaxCacheReach
  // heading_scores() scratch: each heading's cosine and sine and its sums, and the candidate
  // means of one beam's window (at most (2 kernel + 1)^2).
  std::array<std::array<double, 2>, 2 * kMaxHeadingSteps + 1> heading_turns_{};
  std::array<MatchResult, 2 * kMaxHeadingSteps + 1> heading_results_{};
  std::array<std::array<double, 2>, (2 * kMaxKernel + 1) * (2 * kMaxKernel + 1)> candidate_means_{};
  std::uint64_t anchors_ = 0;
  std::uint64_t second_starts_ = 0, second_wins_ = 0;
  double peaks_low_ = 0.0, peaks_high_ = 0.0;
};

}  // namespace core
