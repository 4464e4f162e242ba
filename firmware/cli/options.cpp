#include "firmware/cli/options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>

#include "core/config.hpp"
#include "firmware/run/map_extent.hpp"

namespace firmware {
namespace {

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

bool parse_u64(const std::string& s, std::uint64_t& out) {
  if (s.empty() || s[0] == '-') return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

// A length for a message: "409.6", "1.6", "102.4".
std::string metres(double m) {
  std::ostringstream out;
  out << m;
  return out.str();
}

bool parse_list(const std::string& s, char sep, std::vector<double>& out) {
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, sep)) {
    double v = 0.0;
    if (!parse_double(part, v)) return false;
    out.push_back(v);
  }
  return !out.empty();
}

// "expected a, b or c" for a flag that takes one of `words`.
std::string expected_one_of(std::initializer_list<const char*> words) {
  std::string out = "expected ";
  std::size_t i = 0;
  for (const char* w : words) {
    if (i > 0) out += i + 1 == words.size() ? " or " : ", ";
    out += w;
    ++i;
  }
  return out;
}

// Applies one `name value` pair; returns an error message or "".
std::string apply(Options& o, const std::string& name, const std::string& value) {
  auto bad = [&](const std::string& what) { return "--" + name + ": " + what + " (got '" + value + "')"; };
  // A flag whose value is one of `words`, kept as that word.
  auto one_of = [&](std::initializer_list<const char*> words, std::string& field) -> std::string {
    for (const char* w : words) {
      if (value == w) {
        field = value;
        return "";
      }
    }
    return bad(expected_one_of(words));
  };
  if (name == "hal") {
    if (value == "sim") o.hal = HalKind::kSim;
    else if (value == "replay") o.hal = HalKind::kReplay;
    else if (value == "linux") o.hal = HalKind::kLinux;
    else return bad("expected sim, replay or linux");
  } else if (name == "mode") {
    if (value == "map") o.mode = Mode::kMap;
    else if (value == "slam") o.mode = Mode::kSlam;
    else if (value == "explore") o.mode = Mode::kExplore;
    else if (value == "localize") o.mode = Mode::kLocalize;
    else return bad("expected map, slam, explore or localize");
  } else if (name == "world") {
    if (value.empty()) return bad("expected a world name or a .yaml path");
    o.world = value;
    o.world_given = true;
  } else if (name == "log") {
    o.log = value;
  } else if (name == "out") {
    if (value.empty()) return bad("expected a directory");
    o.out = value;
  } else if (name == "seed") {
    if (!parse_u64(value, o.seed)) return bad("expected a non-negative integer");
  } else if (name == "particles") {
    std::uint64_t n = 0;
    if (!parse_u64(value, n) || n == 0) return bad("expected a positive integer");
    if (n > core::config::kMaxParticles) {
      return "--particles " + value + " exceeds the compile-time capacity of " +
             std::to_string(core::config::kMaxParticles) + " (core/config.hpp kMaxParticles)";
    }
    o.particles = static_cast<int>(n);
  } else if (name == "usable-range") {
    if (!parse_double(value, o.usable_range) || o.usable_range <= 0.0 || o.usable_range > 1000.0) {
      return bad("expected metres in (0, 1000]");
    }
  } else if (name == "observation-gain") {
    if (!parse_double(value, o.observation_gain) || !(o.observation_gain >= 0.001) || o.observation_gain > 1e6) {
      return bad("expected a gain in [0.001, 1e6]");
    }
  } else if (name == "match-spacing") {
    if (!parse_double(value, o.match_spacing) || !(o.match_spacing >= 0.0) || o.match_spacing > 1.0) {
      return bad("expected metres in [0, 1]");
    }
  } else if (name == "slam-particles-per-cycle") {
    std::uint64_t n = 0;
    if (!parse_u64(value, n) || n > core::config::kMaxParticles) {
      return bad("expected 0 (the whole update in one cycle) or a particle count up to " +
                 std::to_string(core::config::kMaxParticles));
    }
    o.slam_particles_per_cycle = static_cast<int>(n);
  } else if (name == "match-bound") {
    if (!parse_double(value, o.match_bound) || !(o.match_bound >= 0.0) || o.match_bound > 1000.0) {
      return bad("expected standard deviations in [0, 1000] (0: no bound)");
    }
  } else if (name == "map-size") {
    double m = 0.0;
    if (!parse_double(value, m) || m <= 0.0) return bad("expected the map's side in metres, > 0");
    if (!map_patches_for(m)) {
      return "--map-size " + value + " exceeds the compile-time map extent of " + metres(kMaxMapSizeM) +
             " m (core/config.hpp kMaxMapPatchesPerAxis = " + std::to_string(core::config::kMaxMapPatchesPerAxis) +
             " patches of " + metres(kPatchSizeM) + " m)";
    }
    o.map_size_m = m;
  } else if (name == "fallback-noise") {
    std::vector<double> v;
    if (!parse_list(value, ',', v) || v.size() != 4 ||
        !std::all_of(v.begin(), v.end(), [](double x) { return x >= 0.0 && x <= 100.0; })) {
      return bad("expected srr,srt,str,stt: four standard deviations per unit of motion in [0, 100]");
    }
    o.fallback_noise = std::array<double, 4>{v[0], v[1], v[2], v[3]};
  } else if (name == "map-centre") {
    std::vector<double> v;
    if (!parse_list(value, ',', v) || v.size() != 2 || std::abs(v[0]) > 1e6 || std::abs(v[1]) > 1e6) {
      return bad("expected x,y in metres (map frame)");
    }
    o.map_centre = std::make_pair(v[0], v[1]);
  } else if (name == "duration") {
    double d = 0.0;
    if (!parse_double(value, d) || d <= 0.0 || d > 1e6) return bad("expected seconds in (0, 1e6]");
    o.duration_s = d;
  } else if (name == "start") {
    std::vector<double> v;
    if (!parse_list(value, ',', v) || v.size() != 3) return bad("expected x,y,theta (m, m, rad)");
    o.start = core::Pose2{v[0], v[1], core::normalize_angle(v[2])};
  } else if (name == "laser") {
    if (value != "sick" && value != "hokuyo" && !is_laser_device(value)) {
      return bad("expected sick or hokuyo (simulator), or scip:PATH[@BAUD] / sick:PATH[@BAUD] (--hal linux)");
    }
    o.laser = value;
  } else if (name == "laser-rate") {
    double hz = 0.0;
    // At most the control loop's rate: the sense task takes one scan per 10 ms cycle.
    if (!parse_double(value, hz) || !(hz >= 1.0 && hz <= 100.0)) return bad("expected scans per second in [1, 100]");
    o.laser_rate_hz = hz;
  } else if (name == "can") {
    if (value.rfind("socketcan:", 0) != 0 && value.rfind("unix:", 0) != 0) {
      return bad("expected socketcan:IFNAME or unix:PATH");
    }
    o.can = value;
  } else if (name == "gpio") {
    if (value.empty()) return bad("expected a gpiochip, e.g. gpiochip0");
    o.gpio = value;
  } else if (name == "estop-line" || name == "led-line") {
    std::uint64_t n = 0;
    if (!parse_u64(value, n) || n > 1023) return bad("expected a line offset 0..1023");
    (name == "estop-line" ? o.estop_line : o.led_line) = static_cast<int>(n);
  } else if (name == "estop-file") {
    if (value.empty()) return bad("expected a file path");
    o.estop_file = value;
  } else if (name == "estop-debounce-ms") {
    if (!parse_double(value, o.estop_debounce_ms) || o.estop_debounce_ms < 0.0 || o.estop_debounce_ms > 5000.0) {
      return bad("expected milliseconds in [0, 5000]");
    }
  } else if (name == "left-node" || name == "right-node") {
    std::uint64_t n = 0;
    if (!parse_u64(value, n) || n > 63) return bad("expected a CAN Simple node id 0..63");
    (name == "left-node" ? o.left_node : o.right_node) = static_cast<int>(n);
  } else if (name == "wheel-radius" || name == "track" || name == "gear-ratio") {
    double v = 0.0;
    if (!parse_double(value, v) || v <= 0.0 || v > 1000.0) return bad("expected a positive number");
    (name == "wheel-radius" ? o.wheel_radius : name == "track" ? o.track : o.gear_ratio) = v;
  } else if (name == "left-sign" || name == "right-sign") {
    if (value != "1" && value != "+1" && value != "-1") return bad("expected 1 or -1");
    (name == "left-sign" ? o.left_sign : o.right_sign) = value == "-1" ? -1 : 1;
  } else if (name == "scan-times") {
    if (value.empty()) return bad("expected a file path");
    o.scan_times = value;
  } else if (name == "pose-source") {
    return one_of({"truth", "odometry"}, o.pose_source);
  } else if (name == "odometry-noise") {
    return one_of({"none", "typical"}, o.odometry_noise);
  } else if (name == "estop-at") {
    std::vector<double> v;
    if (!parse_list(value, ':', v) || v.size() != 2 || v[0] < 0.0 || v[1] <= 0.0) {
      return bad("expected START:DURATION in seconds");
    }
    o.estop_presses.push_back({v[0], v[1]});
  } else if (name == "strategy") {
    return one_of({"cl", "ig", "ig_win", "ig_cl", "count"}, o.strategy);
  } else if (name == "alpha") {
    if (!parse_double(value, o.alpha) || o.alpha < 0.0 || o.alpha > 1.0) return bad("expected a weight in [0, 1]");
  } else if (name == "count-n") {
    std::uint64_t n = 0;
    if (!parse_u64(value, n) || n < 1 || n > 255) return bad("expected observations 1..255");
    o.count_n = static_cast<int>(n);
  } else if (name == "measure") {
    return one_of({"continuous", "viewpoints"}, o.measure);
  } else if (name == "heading-guide") {
    return one_of({"none", "lineage", "best"}, o.heading_guide);
  } else if (name == "follower-match") {
    return one_of({"search", "align"}, o.follower_match);
  } else if (name == "proposal-samples") {
    return one_of({"grid", "split"}, o.proposal_samples);
  } else if (name == "start-heading") {
    return one_of({"peaks", "climb"}, o.start_heading);
  } else if (name == "explore-pose") {
    return one_of({"slam", "truth"}, o.explore_pose);
  } else if (name == "entropy-threshold") {
    if (!parse_double(value, o.entropy_threshold) || o.entropy_threshold <= 0.0 || o.entropy_threshold > 10.0) {
      return bad("expected nats in (0, 10]");
    }
  } else if (name == "config") {
    o.config = value;
  } else {
    return "unknown option --" + name + " (see --help)";
  }
  return "";
}

bool is_switch(const std::string& name) {
  return name == "help" || name == "realtime" || name == "no-progress" || name == "guided-heading";
}

std::string apply_switch(Options& o, const std::string& name) {
  if (name == "help") o.help = true;
  if (name == "realtime") o.realtime = true;
  if (name == "no-progress") o.progress = false;
  if (name == "guided-heading") o.heading_guide = "best";
  return "";
}

// `name = value` lines; '#' starts a comment.
std::string apply_config_file(Options& o, const std::string& path) {
  std::ifstream in(path);
  if (!in) return "--config: cannot open '" + path + "'";
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    const auto trim = [](std::string s) {
      const auto b = s.find_first_not_of(" \t\r");
      const auto e = s.find_last_not_of(" \t\r");
      return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
    };
    line = trim(line);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    const std::string name = trim(line.substr(0, eq));
    if (name == "config") return path + ":" + std::to_string(number) + ": a config file cannot include another";
    std::string err = eq == std::string::npos
                          ? (is_switch(name) ? apply_switch(o, name) : "expected name = value")
                          : apply(o, name, trim(line.substr(eq + 1)));
    if (!err.empty()) return path + ":" + std::to_string(number) + ": " + err;
  }
  return "";
}

}  // namespace

bool is_laser_device(const std::string& laser) {
  return laser.rfind("scip:", 0) == 0 || laser.rfind("sick:", 0) == 0;
}

std::string parse_options(int argc, const char* const* argv, Options& out) {
  // Two passes: the config file first, so that flags on the command line override it.
  std::vector<std::pair<std::string, std::string>> pairs;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg.size() == 2) return "unexpected argument '" + arg + "' (see --help)";
    std::string name = arg.substr(2);
    std::string value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    } else if (!is_switch(name)) {
      if (i + 1 >= argc) return "--" + name + " needs a value (see --help)";
      value = argv[++i];
    }
    pairs.emplace_back(name, value);
  }
  Options o;
  for (const auto& [name, value] : pairs) {
    if (name == "config") {
      if (std::string err = apply_config_file(o, value); !err.empty()) return err;
    }
  }
  for (const auto& [name, value] : pairs) {
    std::string err = is_switch(name) ? apply_switch(o, name) : apply(o, name, value);
    if (!err.empty()) return err;
  }
  if (o.hal == HalKind::kLinux && !o.help) {
    if (o.can.empty()) return "--hal linux needs --can socketcan:IFNAME or --can unix:PATH";
    bool laser_given = false;
    for (const auto& p : pairs) laser_given = laser_given || p.first == "laser";
    if (!laser_given || !is_laser_device(o.laser)) {
      return "--hal linux needs --laser scip:PATH[@BAUD] or --laser sick:PATH[@BAUD]";
    }
    if (!o.gpio.empty() && o.estop_line < 0) return "--gpio needs --estop-line N (the e-stop input's line offset)";
    if (o.gpio.empty() && (o.estop_line >= 0 || o.led_line >= 0)) return "--estop-line / --led-line need --gpio CHIP";
    if (!o.gpio.empty() && !o.estop_file.empty()) return "--gpio and --estop-file exclude each other";
    if (o.left_node == o.right_node) return "--left-node and --right-node must differ";
  } else if (!o.help && is_laser_device(o.laser)) {
    return "--laser " + o.laser + ": device strings need --hal linux (the simulator takes sick or hokuyo)";
  }
  if (!o.help && o.laser_rate_hz && o.hal != HalKind::kSim) {
    return "--laser-rate sets the simulated laser's rate (--hal sim); a real laser or a log keeps its own";
  }
  // The simulator maps in its world's grid, and so does --hal linux with --world.
  const bool world_map = o.hal == HalKind::kSim || (o.hal == HalKind::kLinux && o.world_given);
  if (!o.help && world_map && (o.map_size_m || o.map_centre)) {
    return std::string("--map-size / --map-centre: the map extent comes from the world's image with ") +
           (o.hal == HalKind::kSim ? "--hal sim" : "--world") + " (they apply to --hal replay and --hal linux)";
  }
  out = o;
  return "";
}

const char* to_string(Mode m) {
  switch (m) {
    case Mode::kMap: return "map";
    case Mode::kSlam: return "slam";
    case Mode::kExplore: return "explore";
    case Mode::kLocalize: return "localize";
  }
  return "?";
}

const char* to_string(HalKind h) {
  switch (h) {
    case HalKind::kSim: return "sim";
    case HalKind::kReplay: return "replay";
    case HalKind::kLinux: return "linux";
  }
  return "?";
}

const char* help_text() {
  return R"(onboard: the robot's mapping controller (Stachniss 2006 algorithms, fixed memory, deterministic)

Usage:
  onboard --hal sim --world NAME|PATH.yaml [--mode map|slam|explore] [options]
  onboard --hal replay --log FILE [--mode slam] [options]
  onboard --hal linux --can socketcan:can0|unix:PATH --laser scip:/dev/ttyACM0[@BAUD]|sick:/dev/ttyUSB0[@BAUD]
          [--gpio gpiochip0 --estop-line N [--led-line N]] [--mode map|slam] [options]

Backends:
  --hal sim|replay|linux   sim: the simulated robot (default); replay: a recorded CARMEN log
                           (--log); linux: the real robot's devices (docs/drivers.md), paced to
                           the monotonic clock, ended by --duration, SIGINT or SIGTERM
  --world NAME|PATH.yaml   built-in world (office, corridor, hall) or a ROS map_server YAML whose
                           image is a PGM next to it (default: office). With --hal linux it is
                           optional and gives the route to drive, the start pose and the map
                           extent; without it the robot stands still and maps from (0, 0, 0)
  --log FILE               a CARMEN log for --hal replay (.clf, .log, .gz; FLASER, ROBOTLASER1,
                           ODOM lines; see docs/replay.md)
Run:
  --mode map|slam|explore|localize
                           map: map with known poses (default): in sim along the world's
                           scripted tour at the true pose, in replay at the log's poses.
                           slam: Rao-Blackwellized particle filter SLAM (--particles).
                           explore (sim): the robot chooses its own goals until the building
                           is mapped, with SLAM unless --explore-pose truth.
                           localize is not in this build yet and exits with 2.
  --duration S             seconds to run at most (default: 300 simulated, 1800 exploring; in
                           replay the whole log); a simulated run also ends when the tour is
                           complete or exploration has terminated
  --seed N                 seed of every random generator (default 1); same seed, same output
  --start X,Y,THETA        initial pose in the world frame (m, m, rad); default: the world's own
  --particles N            particles for SLAM (default 30; at most the compile-time capacity)
  --usable-range M         beams longer than M metres are used only to clear free space, neither
                           matched nor marked as obstacles (default 30; GMapping's maxUrange)
  --observation-gain G     SLAM: the weights take the log-likelihood divided by G times the
                           particle count (default 3, GMapping's ogain; 1 weighs a scan 3 times
                           as strongly and resamples more often)
  --match-spacing M        SLAM: the scan match's heading search, climb, proposal and fit leave
                           out a beam whose endpoint lies within M metres of the last kept
                           beam's; the weights count each kept beam for those it stands for, the
                           alignment and the map take every beam (default 0.05, one cell: 18 %
                           less CPU on Intel; 0: every beam everywhere)
  --match-bound K          SLAM: a scan match farther than K standard deviations of the odometry
                           error model (plus one cell) from the odometry's prediction counts as
                           failed and the odometry proposal is used (default 3; 0: no bound)
  --fallback-noise SRR,SRT,STR,STT
                           SLAM: the odometry's error that a particle whose scan match failed
                           samples (m/m, m/rad, rad/m, rad/rad; default 0.071,0.045,0.045,0.112,
                           Intel's raw odometry; the search keeps GMapping's 0.1,0.2,0.1,0.2)
  --heading-guide none|lineage|best
                           SLAM: whose heading search guides a particle's: the first of its
                           lineage since the last resampling (default), the best particle's
                           (--guided-heading is the same as best; loses heading hypotheses on long
                           loops), or none (every particle searches in full): docs/benchmarks/slam.md
  --follower-match search|align
                           SLAM: a guided particle searches headings around its guide's and climbs
                           before aligning (default), or only aligns from where its guide's match
                           moved it (14 % less time, meets 5 ms on Intel; worse on perturbed logs
                           and exploring: docs/benchmarks/slam.md)
  --proposal-samples grid|split
                           SLAM: the improved proposal scores every pose of its 3 x 3 x 3 grid
                           around the match (default, GMapping's 27), or the position grid at the
                           matched heading and the two turns at the matched position (11 poses;
                           10 % less time, MIT Killian at 80 particles worse: docs/benchmarks/slam.md)
  --start-heading peaks|climb
                           SLAM: the match climbs from the coarse heading search's peaks (default),
                           or also from the start's own heading when no peak lies near it, a match
                           failing only below 5 % paired beams (better on Intel, the perturbed logs
                           and MIT Killian; 10 % more time on Intel, 25 % on CSAIL:
                           docs/benchmarks/slam.md)
  --slam-particles-per-cycle N
                           SLAM: the proposals of N particles, then N maps, per control cycle,
                           an update spanning several cycles so the control task keeps its deadline
                           (default 10 in sim and on the robot, 0 in replay: the whole update
                           in one cycle, the benchmark's time per update); same result either way
  --map-size M             side in metres of the square map (--hal replay, --hal linux without
                           --world; default 102.4), rounded up to whole 1.6 m patches; at most
                           409.6 for SLAM (each particle reserves 8 bytes per patch of it) and
                           204.8 for known-pose mapping (docs/memory.md)
  --map-centre X,Y         the map's centre in the map frame (default: the start pose)
  --out DIR                output folder (default: out); created if missing
  --config FILE            'name = value' lines with any of these options; flags override it
Exploration (--mode explore; docs/exploration.md):
  --strategy cl|ig|ig_win|ig_cl|count
                           viewpoint selection (thesis 3.4): closest frontier, information gain,
                           gain inside a local window, gain against cost (default ig_cl), or
                           scan counting
  --alpha A                ig_cl: weight of the gain against the travel cost (default 0.4)
  --count-n N              count: a cell is explored after N observations (default 1)
  --entropy-threshold H    a cell is explored when its coverage entropy is below H nats
                           (default 1.0; an unobserved cell has log(11) = 2.40)
  --explore-pose slam|truth
                           explore with the SLAM estimate (default) or the true pose
  --measure continuous|viewpoints
                           what the coverage map takes: every scan (default), or only a
                           measurement before each decision, the robot standing and turning to
                           look all around (thesis ch. 3's model); the output map takes
                           every scan either way
Simulation:
  --laser sick|hokuyo      sick: 180 deg, 181 beams, 30 m; hokuyo: 240 deg, 683 beams, 5.6 m
  --laser-rate HZ          simulated scans per second, 1-100 (default 10); e.g. 75 for a SICK
                           LMS2xx at 500 kbaud, 40 for a Hokuyo UTM-30LX
  --pose-source truth|odometry
                           map mode: integrate scans at the true pose (default) or at odometry
  --odometry-noise none|typical
                           simulated wheel-odometry error (default typical, see docs/simulator.md)
  --estop-at START:DURATION
                           press the simulated e-stop at START s for DURATION s (repeatable)
  --realtime               pace the loop to the wall clock instead of running as fast as possible
                           (always on with --hal linux)
Linux devices (--hal linux; docs/drivers.md):
  --can socketcan:IFNAME|unix:PATH
                           the CAN bus of the ODrive wheel nodes (CAN Simple)
  --laser scip:PATH[@BAUD]|sick:PATH[@BAUD]
                           Hokuyo SCIP 2.0 (default 115200 baud) or SICK LMS2xx (default 38400)
  --left-node N, --right-node N
                           ODrive CAN node ids of the drive wheels (default 0 and 1)
  --wheel-radius M         wheel radius in metres (default 0.1)
  --track M                distance between the wheels' contact points (default 0.4)
  --gear-ratio R           motor turns per wheel turn (default 1)
  --left-sign 1|-1, --right-sign 1|-1
                           +1 if positive motor turns drive that wheel forward (default 1)
  --gpio CHIP              gpiochip of the e-stop and status LED (e.g. gpiochip0); without it
                           (and without --estop-file) the e-stop reads released: the summary
                           warns, and a deployed robot must not run that way
  --estop-line N           e-stop input line offset on CHIP (active low; required with --gpio)
  --led-line N             status LED output line offset on CHIP (optional)
  --estop-debounce-ms MS   a released e-stop counts after MS ms released (default 50; a press
                           counts at once)
  --estop-file PATH        test seam (no GPIO chip): the e-stop is pressed while PATH starts with '1'
  --scan-times FILE        write the monotonic time (us) of every cycle that received a scan
                           (latency measurement against the emulators)
  --no-progress            no progress line even on a terminal
  --help                   this text

Outputs in DIR: map.pgm, map.yaml (ROS map_server), map.png (map with path), trajectory.txt
(timestamp x y theta per integrated scan), summary.json (counts, timing, memory, faults); the
simulator also writes truth.txt (the true pose at every scan's stamp, same format).
Exit status: 0 success, 1 run-time failure, 2 bad command line or input.
)";
}

}  // namespace firmware
