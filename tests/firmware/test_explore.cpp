// Exploration end to end (issue 5): through the real binary on crafted worlds, and in-process for
// the allocation claim.
#include <Eigen/Core>
#include <catch2/catch.hpp>

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "firmware/alloc/alloc_counter.hpp"
#include "firmware/run/explore_setup.hpp"
#include "firmware/run/sim_session.hpp"
#include "tests/support/run_binary.hpp"

using test_support::json_number;
using test_support::read_file;
using test_support::run_onboard;

namespace {

// Writes a PGM + YAML world (5 cm cells) drawn by `draw(x, y) -> wall?` and returns the YAML path.
template <typename Draw>
std::string write_world(const std::string& dir, int width, int height, double start_x, double start_y, Draw draw) {
  std::ofstream pgm(dir + "/world.pgm", std::ios::binary);
  pgm << "P5\n" << width << " " << height << "\n255\n";
  for (int row = 0; row < height; ++row) {
    const int y = height - 1 - row;  // PGM's first row is the top of the map
    for (int x = 0; x < width; ++x) pgm.put(static_cast<char>(draw(x, y) ? 0 : 254));
  }
  std::ofstream yaml(dir + "/world.yaml");
  yaml << "image: world.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
       << "free_thresh: 0.196\nstart: [" << start_x << ", " << start_y << ", 0.0]\n";
  return dir + "/world.yaml";
}

// Two rooms: 6 m x 4 m where the robot starts, and 2.5 m x 4 m behind a wall whose only opening
// is a 0.3 m slit: the laser sees into the back room, the 0.5 m robot cannot drive there.
std::string slit_world(const std::string& dir) {
  return write_world(dir, 180, 80, 1.5, 2.0, [](int x, int y) {
    if (x < 2 || y < 2 || x >= 178 || y >= 78) return true;
    if (x >= 120 && x < 124) return !(y >= 37 && y < 43);  // the dividing wall with its slit
    return false;
  });
}

}  // namespace

TEST_CASE("exploration ends on its own when the only frontier left is unreachable", "[e2e][explore]") {
  const std::string dir = test_support::temp_dir("explore-slit");
  const std::string world = slit_world(dir);
  for (const char* strategy : {"cl", "ig_cl"}) {
    INFO(strategy);
    const std::string out = dir + "/" + strategy;
    const auto r = run_onboard("--world " + world + " --mode explore --explore-pose truth --strategy " + strategy +
                               " --duration 900 --no-progress --out " + out);
    REQUIRE(r.status == 0);
    const std::string s = read_file(out + "/summary.json");
    INFO(s);
    CHECK(s.find("\"end_reason\": \"exploration_done\"") != std::string::npos);
    CHECK(json_number(s, "simulated_seconds") < 600);
    CHECK(json_number(s, "collisions") == 0);
    CHECK(json_number(s, "allocations_after_init") == 0);
    // The front room is mapped; the back room behind the slit does not count as reachable.
    CHECK(json_number(s, "mapped_percent") >= 98.0);
  }
}

TEST_CASE("office, scan counting, seed 9: the robot gets out of a door jamb's clearance and maps the office", "[e2e][explore][escape]") {
  // Without the escape (c26d951) this run ended no_reachable_target at 83.95 %: from t = 256 s
  // every collision stop was at one pose, 0.26 m from the right jamb of the bottom right room's
  // door, and the paths of all 24 targets left from there (docs/benchmarks/explore.md).
  const std::string out = test_support::temp_dir("explore-escape");
  const auto r = run_onboard("--world office --mode explore --explore-pose truth --strategy count --seed 9 --no-progress --out " + out);
  REQUIRE(r.status == 0);
  const std::string s = read_file(out + "/summary.json");
  INFO(s);
  CHECK(s.find("\"end_reason\": \"exploration_done\"") != std::string::npos);
  CHECK(s.find("\"termination\": \"explored\"") != std::string::npos);
  CHECK(json_number(s, "mapped_percent") >= 98.0);
  CHECK(json_number(s, "escapes_succeeded") >= 1);
  CHECK(json_number(s, "collisions") == 0);
  CHECK(json_number(s, "allocations_after_init") == 0);
}

TEST_CASE("measuring at viewpoints: every decision follows a look around, and one look per cell leaves cells uncertain", "[e2e][explore][look]") {
  // Thesis ch. 3's model (--measure viewpoints): the coverage map takes only the two scans of the
  // look before each decision. Scan counting with n = 1 then stops with many cells seen once,
  // above the entropy threshold, where CL goes on until they are below it (thesis table 3.1).
  const std::string dir = test_support::temp_dir("explore-viewpoints");
  double above[2] = {0, 0};
  int k = 0;
  for (const char* strategy : {"cl", "count"}) {
    INFO(strategy);
    const std::string out = dir + "/" + strategy;
    const auto r = run_onboard(std::string("--world office --mode explore --explore-pose truth --measure viewpoints --strategy ") +
                               strategy + " --seed 1 --no-progress --out " + out);
    REQUIRE(r.status == 0);
    const std::string s = read_file(out + "/summary.json");
    INFO(s);
    CHECK(s.find("\"end_reason\": \"exploration_done\"") != std::string::npos);
    CHECK(s.find("\"measure\": \"viewpoints\"") != std::string::npos);
    const double measurements = json_number(s, "measurements");
    CHECK(measurements > 20);
    CHECK(measurements == json_number(s, "decisions"));
    CHECK(json_number(s, "coverage_scans") == 2 * measurements);
    CHECK(json_number(s, "mapped_percent") >= 98.0);
    CHECK(json_number(s, "collisions") == 0);
    CHECK(json_number(s, "allocations_after_init") == 0);
    above[k++] = json_number(s, "cells_above_entropy_threshold");
  }
  CHECK(above[1] > 5 * above[0]);
}

TEST_CASE("exploration is deterministic: same world and seed, same trajectory", "[e2e][explore][determinism]") {
  const std::string dir = test_support::temp_dir("explore-det");
  const std::string world = slit_world(dir);
  const std::string common = "--world " + world + " --mode explore --explore-pose truth --duration 120 --no-progress";
  REQUIRE(run_onboard(common + " --seed 3 --out " + dir + "/a").status == 0);
  REQUIRE(run_onboard(common + " --seed 3 --out " + dir + "/b").status == 0);
  const std::string a = read_file(dir + "/a/trajectory.txt");
  CHECK(a.size() > 1000);
  CHECK(a == read_file(dir + "/b/trajectory.txt"));
  CHECK(read_file(dir + "/a/map.pgm") == read_file(dir + "/b/map.pgm"));
}

TEST_CASE("the exploring control loop allocates nothing after init", "[loop][alloc][explore]") {
  for (const char* strategy : {"ig_cl", "count"}) {
    INFO(strategy);
    std::vector<std::byte> buffer(std::size_t{64} << 20);
    core::Arena arena{buffer};
    auto session = std::make_unique<firmware::SimSession>();
    firmware::Options o;
    o.world = "office";
    o.mode = firmware::Mode::kExplore;
    o.explore_pose = "truth";
    o.strategy = strategy;
    REQUIRE(session->init(o, arena) == "");
    Eigen::internal::set_is_malloc_allowed(false);
    const alloc_counter::Scope scope;
    for (int i = 0; i < 3000; ++i) session->cycle();  // 30 s: several decisions and paths
    const std::uint64_t allocations = scope.allocations();
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(allocations == 0);
    CHECK(session->controller().explorer().stats().decisions >= 2);
    CHECK(session->robot().base().distance_travelled() > 3.0);
  }
}

TEST_CASE("with the SLAM estimate: beams up to the gain's range, blocks valued by their occupancy", "[explore]") {
  firmware::Options o;
  o.explore_pose = "slam";
  const core::ExploreParams slam = firmware::explore_params(o, 0.25);
  CHECK(slam.coverage_range == slam.gain.max_range);
  CHECK(slam.frontier_block_occupancy);
  o.explore_pose = "truth";
  const core::ExploreParams truth = firmware::explore_params(o, 0.25);
  CHECK(truth.coverage_range > 1e6);  // the true pose: every beam
  CHECK_FALSE(truth.frontier_block_occupancy);
}
