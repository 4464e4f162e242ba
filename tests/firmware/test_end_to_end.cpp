// End to end through the real binary: the five outputs, bit-identical reruns, and the known-pose
// map scored against the world it was built in.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/run_binary.hpp"

using test_support::json_number;
using test_support::read_file;
using test_support::run_onboard;

TEST_CASE("same world and seed give bit-identical map and trajectory", "[e2e][determinism]") {
  const std::string a = test_support::temp_dir("det-a");
  const std::string b = test_support::temp_dir("det-b");
  const std::string c = test_support::temp_dir("det-c");
  const std::string common = "--hal sim --world office --mode map --duration 60 --no-progress";
  REQUIRE(run_onboard(common + " --seed 5 --out " + a).status == 0);
  REQUIRE(run_onboard(common + " --seed 5 --out " + b).status == 0);
  REQUIRE(run_onboard(common + " --seed 6 --out " + c).status == 0);
  for (const char* f : {"map.pgm", "map.yaml", "map.png", "trajectory.txt", "summary.json"}) {
    INFO(f);
    CHECK(!read_file(a + "/" + f).empty());
  }
  CHECK(read_file(a + "/map.pgm") == read_file(b + "/map.pgm"));
  CHECK(read_file(a + "/trajectory.txt") == read_file(b + "/trajectory.txt"));
  CHECK(read_file(a + "/map.pgm") != read_file(c + "/map.pgm"));  // the laser noise depends on the seed
}

TEST_CASE("the simulator writes truth.txt: the true pose at every scan's stamp", "[e2e][truth]") {
  // Mapping at the true pose, each trajectory line is the truth at its scan's stamp: the two
  // files agree line for line. With SLAM every estimate's stamp has its truth line.
  const std::string known = test_support::temp_dir("truth-map");
  REQUIRE(run_onboard("--hal sim --world office --mode map --duration 30 --no-progress --out " + known).status == 0);
  const std::string truth = read_file(known + "/truth.txt");
  CHECK(std::count(truth.begin(), truth.end(), '\n') == 301);  // 10 Hz over 30 s, the first at 0
  CHECK(truth == read_file(known + "/trajectory.txt"));
  CHECK(json_number(read_file(known + "/summary.json"), "truth_poses_dropped") == 0);

  const std::string slam = test_support::temp_dir("truth-slam");
  REQUIRE(run_onboard("--hal sim --world office --mode slam --duration 30 --no-progress --out " + slam).status == 0);
  std::istringstream estimate(read_file(slam + "/trajectory.txt"));
  const std::string slam_truth = read_file(slam + "/truth.txt");
  CHECK(json_number(read_file(slam + "/summary.json"), "allocations_after_init") == 0);
  std::string line;
  int lines = 0;
  while (std::getline(estimate, line)) {
    const std::string stamp = line.substr(0, line.find(' '));
    INFO(stamp);
    CHECK((slam_truth.rfind(stamp + " ", 0) == 0 || slam_truth.find("\n" + stamp + " ") != std::string::npos));
    ++lines;
  }
  CHECK(lines > 200);
}

TEST_CASE("a 75 Hz simulated laser: every scan arrives, the SLAM update in steps counts the few it overwrites", "[e2e][slam]") {
  // 75 scans a second against updates that take six 10 ms cycles (30 particles, 10 per
  // cycle): a scan that arrives while another waits for the update replaces it, counted.
  const std::string dir = test_support::temp_dir("laser-rate");
  REQUIRE(run_onboard("--hal sim --world office --mode slam --duration 10 --laser-rate 75 --no-progress --out " + dir)
              .status == 0);
  const std::string summary = read_file(dir + "/summary.json");
  const std::string truth = read_file(dir + "/truth.txt");
  const std::string trajectory = read_file(dir + "/trajectory.txt");
  const double received = json_number(summary, "received");
  const double overwritten = json_number(summary, "overwritten");
  CHECK(std::count(truth.begin(), truth.end(), '\n') == 751);  // 75 Hz over 10 s, the first at 0
  CHECK(received == 751);
  CHECK(overwritten > 0);
  CHECK(overwritten < 0.1 * received);
  // Every scan not overwritten has its line: none is lost uncounted.
  CHECK(static_cast<double>(std::count(trajectory.begin(), trajectory.end(), '\n')) == received - overwritten);
  CHECK(json_number(summary, "allocations_after_init") == 0);
}

TEST_CASE("known-pose maps match the world: walls recovered, free space clean", "[e2e][map]") {
  for (const char* world : {"office", "corridor", "hall"}) {
    INFO(world);
    const std::string out = test_support::temp_dir(world);
    const auto r = run_onboard(std::string("--world ") + world + " --mode map --duration 900 --no-progress --out " + out);
    REQUIRE(r.status == 0);
    const std::string s = read_file(out + "/summary.json");
    INFO(s);
    CHECK(s.find("\"end_reason\": \"tour_complete\"") != std::string::npos);
    CHECK(json_number(s, "allocations_after_init") == 0);
    CHECK(json_number(s, "collisions") == 0);
    CHECK(json_number(s, "wall_cells_seen") > 1000);
    CHECK(json_number(s, "wall_recall") >= 0.95);
    CHECK(json_number(s, "false_occupied_ratio") < 0.01);
  }
}

namespace {
// A 6 m x 3 m room split by a wall at x = 3 m with no door; the robot starts at (1, 1.5) facing
// the wall. Returns the world's YAML path.
std::string write_split_world(const std::string& dir, const std::string& tour) {
  const int w = 120, h = 60;  // 5 cm cells
  std::string pixels(static_cast<std::size_t>(w * h), static_cast<char>(254));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool border = x < 2 || y < 2 || x >= w - 2 || y >= h - 2;
      const bool wall = x >= 59 && x <= 61;
      if (border || wall) pixels[static_cast<std::size_t>(y * w + x)] = 0;
    }
  }
  std::ofstream pgm(dir + "/split.pgm", std::ios::binary);
  pgm << "P5\n" << w << " " << h << "\n255\n" << pixels;
  std::ofstream yaml(dir + "/split.yaml");
  yaml << "image: split.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
          "occupied_thresh: 0.65\nfree_thresh: 0.196\nstart: [1.0, 1.5, 0.0]\ntour: "
       << tour << "\n";
  return dir + "/split.yaml";
}
}  // namespace

TEST_CASE("a scripted tour through a wall stops before contact", "[e2e][safety]") {
  // The tour's one waypoint lies beyond the wall. The follower steers straight at it (the tour
  // drives by the pose, here the true one): the scan check must stop the robot in front of the
  // wall instead of driving into it.
  const std::string dir = test_support::temp_dir("tour-wall");
  const std::string world = write_split_world(dir, "[[5.0, 1.5]]");
  const std::string out = dir + "/out";
  const auto r = run_onboard("--hal sim --world " + world + " --mode map --duration 30 --no-progress --out " + out);
  REQUIRE(r.status == 0);
  const std::string summary = read_file(out + "/summary.json");
  INFO(summary);
  CHECK(json_number(summary, "collisions") == 0);
  CHECK(json_number(summary, "collision_check_stops") > 0);
  CHECK(json_number(summary, "reached") == 0);
}

TEST_CASE("a tour waypoint that stays blocked is given up and the tour goes on", "[e2e][safety]") {
  // The first waypoint lies beyond the wall, the second on the robot's side. The robot escapes
  // from the wall's clearance, heads for the waypoint again, and once no escape is left and it
  // has stood blocked for FollowerParams::give_up_after (30 s) it skips the waypoint and drives
  // to the next: the tour completes instead of standing there for the rest of the run.
  const std::string dir = test_support::temp_dir("tour-skip");
  const std::string world = write_split_world(dir, "[[5.0, 1.5], [1.0, 2.2]]");
  const std::string out = dir + "/out";
  const auto r = run_onboard("--hal sim --world " + world + " --mode map --duration 300 --no-progress --out " + out);
  REQUIRE(r.status == 0);
  const std::string summary = read_file(out + "/summary.json");
  INFO(summary);
  CHECK(summary.find("\"end_reason\": \"tour_complete\"") != std::string::npos);
  CHECK(json_number(summary, "collisions") == 0);
  CHECK(json_number(summary, "skipped") == 1);
  CHECK(json_number(summary, "reached") == 1);
  CHECK(json_number(summary, "simulated_seconds") > 30);
}

TEST_CASE("replayed SLAM: same log, seed and configuration give a bit-identical trajectory", "[e2e][slam][determinism]") {
  // The first 150 scans of the Intel log keep this quick.
  const std::string dir = test_support::temp_dir("slam-det");
  const std::string log = dir + "/intel150.clf";
  {
    std::ifstream in(std::string(ONBOARD_SHARED_DATA) + "/intel/intel-raw-odometry.clf");
    REQUIRE(in.good());
    std::ofstream out(log);
    std::string line;
    for (int i = 0; i < 151 && std::getline(in, line); ++i) out << line << '\n';
  }
  const std::string common = "--hal replay --log " + log + " --mode slam --particles 8 --no-progress";
  REQUIRE(run_onboard(common + " --seed 3 --out " + dir + "/a").status == 0);
  REQUIRE(run_onboard(common + " --seed 3 --out " + dir + "/b").status == 0);
  REQUIRE(run_onboard(common + " --seed 4 --out " + dir + "/c").status == 0);
  const std::string a = read_file(dir + "/a/trajectory.txt");
  CHECK(std::count(a.begin(), a.end(), '\n') > 100);
  CHECK(a == read_file(dir + "/b/trajectory.txt"));
  CHECK(a != read_file(dir + "/c/trajectory.txt"));
  CHECK(read_file(dir + "/a/map.pgm") == read_file(dir + "/b/map.pgm"));
  const std::string s = read_file(dir + "/a/summary.json");
  CHECK(json_number(s, "allocations_after_init") == 0);
  CHECK(json_number(s, "malformed_lines") == 0);
  CHECK(json_number(s, "refused_updates") == 0);
  // Each update spread over several 10 ms cycles (the robot's and the simulator's default):
  // the same trajectory and map, every scan in, none overwritten while an update ran.
  REQUIRE(run_onboard(common + " --seed 3 --slam-particles-per-cycle 3 --out " + dir + "/d").status == 0);
  CHECK(a == read_file(dir + "/d/trajectory.txt"));
  CHECK(read_file(dir + "/a/map.pgm") == read_file(dir + "/d/map.pgm"));
  const std::string d = read_file(dir + "/d/summary.json");
  CHECK(json_number(d, "overwritten") == 0);
  CHECK(json_number(d, "allocations_after_init") == 0);
  CHECK(json_number(d, "integrated") == json_number(s, "integrated"));
}

TEST_CASE("replay jumps over a stamp far in the future instead of cycling through it", "[e2e][replay]") {
  // MIT Killian's corrected log jumps from -0.4 s to 4.29e9 s; cycling 10 ms at a time through
  // that would never end. 60 Intel scans, the last 30 shifted 4.29e9 s ahead.
  const std::string dir = test_support::temp_dir("replay-gap");
  const std::string log = dir + "/gap.clf";
  {
    std::ifstream in(std::string(ONBOARD_SHARED_DATA) + "/intel/intel-raw-odometry.clf");
    REQUIRE(in.good());
    std::ofstream out(log);
    std::string line;
    int scans = 0;
    while (scans < 60 && std::getline(in, line)) {
      if (line.rfind("FLASER", 0) != 0) continue;
      if (++scans > 30) {
        // FLASER ... ipc_timestamp ipc_hostname logger_timestamp: shift both stamps.
        std::istringstream fields(line);
        std::vector<std::string> f;
        for (std::string w; fields >> w;) f.push_back(w);
        REQUIRE(f.size() > 3);
        for (std::size_t k : {f.size() - 3, f.size() - 1}) f[k] = std::to_string(std::stod(f[k]) + 4.29e9);
        line.clear();
        for (const std::string& w : f) line += w + " ";
      }
      out << line << '\n';
    }
  }
  const auto r = run_onboard("--hal replay --log " + log + " --mode slam --particles 4 --no-progress --out " + dir + "/o");
  REQUIRE(r.status == 0);
  const std::string s = read_file(dir + "/o/summary.json");
  INFO(s);
  CHECK(json_number(s, "skipped_time_gaps") == 1);
  CHECK(json_number(s, "skipped_time_s") > 4.28e9);
  CHECK(json_number(s, "malformed_lines") == 0);
  CHECK(s.find("\"end_reason\": \"log_end\"") != std::string::npos);
  // The scans after the jump were processed too: the trajectory reaches past it.
  const std::string t = read_file(dir + "/o/trajectory.txt");
  const std::size_t last = t.rfind('\n', t.size() - 2);
  REQUIRE(last != std::string::npos);
  CHECK(std::stod(t.substr(last + 1)) > 4.29e9);
}
