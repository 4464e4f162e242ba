#pragma once
// The command-line contract of `onboard` (docs/cli.md; DESIGN.md section 6). Every flag may also
// be given in a --config file as `name = value` lines (flags on the command line win).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/math/pose2.hpp"

namespace firmware {

enum class HalKind { kSim, kReplay, kLinux };
enum class Mode { kMap, kSlam, kExplore, kLocalize };

struct EStopPress {
  double start_s = 0.0;
  double duration_s = 0.0;
};

struct Options {
  HalKind hal = HalKind::kSim;
  Mode mode = Mode::kMap;
  std::string world = "office";
  std::string log;
  std::string out = "out";
  std::string config;
  std::uint64_t seed = 1;
  int particles = 30;
  double usable_range = 30.0;  // m: beams longer than this are not matched nor marked as hits
  double observation_gain = 3.0;  // SLAM weights: log-likelihood / (gain * particles) (GMapping ogain)
  double match_spacing = 0.05;  // SLAM: core::ScanMatcherParams::min_endpoint_spacing (m)
  double match_bound = 3.0;  // SLAM: matches beyond K sigma of the odometry's error are failed ones
  std::string heading_guide = "lineage";  // SLAM: none|lineage|best, core::RbpfParams::heading_guide
  std::string follower_match = "search";  // SLAM: search|align, core::RbpfParams::follower_match
  std::string proposal_samples = "grid";  // SLAM: grid|split, core::RbpfParams::proposal_samples
  std::string start_heading = "peaks";    // SLAM: peaks|climb, core::ScanMatcherParams::climb_start_heading
  // SLAM: the odometry error a particle whose match failed samples (core::RbpfParams::
  // fallback_motion: srr, srt, str, stt); default: the core's (Intel's raw odometry).
  std::optional<std::array<double, 4>> fallback_noise;
  // SLAM: particles per estimate run (core::ControllerConfig::slam_particles_per_cycle; 0: the
  // whole update in one run); default kDefaultSlamParticlesPerCycle on the robot and in the
  // simulator, 0 in replay (firmware/run/slam_setup.hpp).
  std::optional<int> slam_particles_per_cycle;
  // --hal replay and --hal linux without --world (the simulator's world fixes its map): the
  // side of the square map in metres (default firmware::kDefaultMapSizeM, rounded up to whole
  // patches) and its centre in the map frame (default: the start pose).
  std::optional<double> map_size_m;
  std::optional<std::pair<double, double>> map_centre;
  std::optional<double> duration_s;  // default: 300 s simulated; the whole log in replay
  std::optional<core::Pose2> start;
  std::string laser = "sick";         // sim: sick | hokuyo; linux: scip:PATH[@BAUD] | sick:PATH[@BAUD]
  std::optional<double> laser_rate_hz;  // sim: scans per second (default: the laser's, 10)
  std::string pose_source = "truth";  // truth | odometry (map mode)
  std::string odometry_noise = "typical";  // none | typical
  std::vector<EStopPress> estop_presses;
  // --mode explore (docs/exploration.md).
  std::string strategy = "ig_cl";       // cl | ig | ig_win | ig_cl | count
  double alpha = 0.4;                   // ig_cl: weight of the information gain
  int count_n = 1;                      // count: a cell is explored after this many observations
  std::string measure = "continuous";   // continuous | viewpoints (core::Measurement)
  std::string explore_pose = "slam";    // slam: the SLAM estimate; truth: the true pose (thesis ch. 3)
  double entropy_threshold = 1.0;       // nats: a cell is explored below it
  bool realtime = false;
  bool world_given = false;  // --world was set (linux: the route and map frame come from it)

  // --hal linux (docs/drivers.md).
  std::string can;           // socketcan:IFNAME | unix:PATH
  std::string gpio;          // gpiochip for the e-stop and LED lines ("" = none)
  int estop_line = -1;       // line offset on --gpio (required with --gpio)
  int led_line = -1;         // line offset on --gpio (-1 = no LED)
  std::string estop_file;    // test seam: e-stop asserted while this file starts with '1'
  double estop_debounce_ms = 50.0;  // a release counts after this long released
  int left_node = 0;
  int right_node = 1;
  double wheel_radius = 0.1;  // m
  double track = 0.4;         // m
  double gear_ratio = 1.0;    // motor turns per wheel turn
  int left_sign = 1;
  int right_sign = 1;
  std::string scan_times;     // file: monotonic us of each cycle that received a scan
  bool help = false;
  bool progress = true;  // shown only when stderr is a terminal
};

// True for a --laser device string (scip:... or sick:...), false for a simulator preset.
bool is_laser_device(const std::string& laser);

// Returns an empty string on success, otherwise the message to print (exit status 2).
std::string parse_options(int argc, const char* const* argv, Options& out);

const char* help_text();
const char* to_string(Mode m);
const char* to_string(HalKind h);

}  // namespace firmware
