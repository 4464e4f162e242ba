#include <catch2/catch.hpp>

#include "tests/support/run_binary.hpp"

using test_support::run_onboard;

TEST_CASE("--help documents every flag and exits 0", "[cli]") {
  const auto r = run_onboard("--help");
  CHECK(r.status == 0);
  for (const char* flag : {"--hal", "--world", "--log", "--mode", "--duration", "--seed", "--start", "--particles",
                           "--out", "--config", "--laser", "--pose-source", "--odometry-noise", "--estop-at",
                           "--realtime", "--no-progress", "--help", "--strategy", "--alpha", "--count-n",
                           "--entropy-threshold", "--explore-pose", "--can", "--gpio", "--estop-line",
                           "--led-line", "--estop-debounce-ms", "--estop-file", "--left-node", "--right-node",
                           "--wheel-radius", "--track", "--gear-ratio", "--left-sign", "--right-sign",
                           "--scan-times", "--usable-range", "--observation-gain", "--match-spacing", "--match-bound", "--heading-guide", "--follower-match", "--proposal-samples", "--start-heading", "--guided-heading", "--fallback-noise", "--laser-rate", "--slam-particles-per-cycle", "--map-size", "--map-centre"}) {
    INFO(flag);
    CHECK(r.output.find(flag) != std::string::npos);
  }
}

TEST_CASE("bad command lines exit 2 with a clear message", "[cli]") {
  struct Case {
    const char* args;
    const char* expect;
  };
  const Case cases[] = {
      {"--bogus 1", "unknown option --bogus"},
      {"--mode dance", "expected map, slam, explore or localize"},
      {"--duration -5", "--duration"},
      {"--duration nan", "--duration"},
      {"--seed abc", "--seed"},
      {"--particles 100000", "compile-time capacity"},
      {"--start 1,2", "x,y,theta"},
      {"--world", "needs a value"},
      {"--world /nonexistent/world.yaml", "world.yaml"},
      {"--world atlantis", "atlantis"},
      {"--config /nonexistent.conf", "cannot open"},
      {"--hal linux", "needs --can"},
      {"--hal linux --can unix:/nonexistent.sock", "needs --laser scip:"},
      {"--hal linux --can bogus:x --laser scip:/dev/null", "socketcan:IFNAME or unix:PATH"},
      {"--hal linux --can unix:/nonexistent.sock --laser scip:/dev/null --gpio gpiochip0", "--estop-line"},
      {"--hal linux --can unix:/nonexistent.sock --laser scip:/dev/null", "nonexistent.sock"},
      {"--hal linux --can unix:/tmp --laser scip:/dev/null --gpio gpiochip77 --estop-line 3", "gpiochip77"},
      {"--laser scip:/dev/ttyACM0", "need --hal linux"},
      {"--left-sign 2", "expected 1 or -1"},
      {"--mode localize", "not available in this build"},
      {"--mode explore --strategy nearest", "expected cl, ig, ig_win, ig_cl or count"},
      {"--mode explore --alpha 1.5", "--alpha"},
      {"--mode explore --count-n 0", "--count-n"},
      {"--mode explore --explore-pose odometry", "expected slam or truth"},
      {"--mode explore --entropy-threshold -1", "--entropy-threshold"},
      {"--hal replay", "needs --log"},
      {"--hal replay --log /nonexistent.clf", "nonexistent.clf"},
      {"--usable-range 0", "--usable-range"},
      {"--observation-gain 0", "--observation-gain: expected a gain"},
      {"--observation-gain nan", "--observation-gain: expected a gain"},
      {"--match-spacing -0.01", "--match-spacing: expected metres in [0, 1]"},
      {"--match-spacing 2", "--match-spacing: expected metres in [0, 1]"},
      {"--match-spacing nan", "--match-spacing: expected metres in [0, 1]"},
      {"--heading-guide lead", "--heading-guide: expected none, lineage or best"},
      {"--follower-match climb", "--follower-match: expected search or align"},
      {"--proposal-samples all", "--proposal-samples: expected grid or split"},
      {"--start-heading odometry", "--start-heading: expected peaks or climb"},
      {"--match-bound -1", "--match-bound: expected standard deviations"},
      {"--slam-particles-per-cycle -1", "--slam-particles-per-cycle: expected 0"},
      {"--slam-particles-per-cycle 1000", "--slam-particles-per-cycle: expected 0"},
      {"--match-bound nan", "--match-bound: expected standard deviations"},
      {"--laser-rate 0", "--laser-rate: expected scans per second in [1, 100]"},
      {"--laser-rate 150", "--laser-rate: expected scans per second in [1, 100]"},
      {"--laser-rate nan", "--laser-rate: expected scans per second in [1, 100]"},
      {"--hal replay --log x.clf --laser-rate 40", "--laser-rate sets the simulated laser's rate"},
      {"--fallback-noise 0.1,0.2,0.1", "--fallback-noise: expected srr,srt,str,stt"},
      {"--fallback-noise 0.1,0.2,-0.1,0.2", "--fallback-noise: expected srr,srt,str,stt"},
      {"--fallback-noise 0.1,nan,0.1,0.2", "--fallback-noise: expected srr,srt,str,stt"},
      {"--fallback-noise 0.1,0.2,0.1,1e9", "--fallback-noise: expected srr,srt,str,stt"},
      {"--hal replay --log x.clf --map-size -5", "--map-size: expected the map's side in metres, > 0"},
      {"--hal replay --log x.clf --map-size 0", "--map-size: expected"},
      {"--hal replay --log x.clf --map-size nan", "--map-size: expected"},
      {"--hal replay --log x.clf --map-size inf", "--map-size: expected"},
      {"--hal replay --log x.clf --map-size 12m", "--map-size: expected"},
      {"--hal replay --log x.clf --map-size 409.7", "exceeds the compile-time map extent of 409.6 m"},
      {"--hal replay --log x.clf --map-size 1e9", "kMaxMapPatchesPerAxis = 256"},
      {"--hal replay --log x.clf --map-centre 3", "--map-centre: expected x,y"},
      {"--hal replay --log x.clf --map-centre 1,nan", "--map-centre: expected x,y"},
      {"--map-size 200", "the map extent comes from the world's image with --hal sim"},
      {"--mode explore --map-centre 1,2", "the map extent comes from the world's image"},
      {"stray", "unexpected argument"},
  };
  for (const Case& c : cases) {
    INFO(c.args);
    const auto r = run_onboard("--out /tmp/onboard-test-cli-out " + std::string(c.args));
    CHECK(r.status == 2);
    CHECK(r.output.find(c.expect) != std::string::npos);
    CHECK(r.output.find("onboard: ") != std::string::npos);
  }
}

TEST_CASE("a start pose inside a wall is refused", "[cli]") {
  const auto r = run_onboard("--world office --start -1000,-1000,0 --out /tmp/onboard-test-cli-out");
  CHECK(r.status == 2);
}

TEST_CASE("a config file sets options and the command line overrides it", "[cli]") {
  const std::string dir = test_support::temp_dir("config");
  {
    std::ofstream cfg(dir + "/run.conf");
    cfg << "# a comment\nworld = corridor\nduration = 2\nseed = 9\nmode = bogus\n";
  }
  auto r = run_onboard("--config " + dir + "/run.conf --out " + dir);
  CHECK(r.status == 2);
  CHECK(r.output.find("run.conf:5") != std::string::npos);
  {
    std::ofstream cfg(dir + "/run.conf");
    cfg << "world = corridor\nduration = 2\nseed = 9\n";
  }
  r = run_onboard("--config " + dir + "/run.conf --seed 4 --out " + dir);
  REQUIRE(r.status == 0);
  const std::string summary = test_support::read_file(dir + "/summary.json");
  CHECK(summary.find("\"seed\": 4") != std::string::npos);
  CHECK(summary.find("corridor") != std::string::npos);
}

TEST_CASE("map extent start-up errors: a known-pose map over its pool and a start off the map", "[cli]") {
  // Known-pose pools hold every patch of the extent: 300 m is 188 x 188 patches > kMaxPatches.
  const std::string log = std::string(ONBOARD_SHARED_DATA) + "/intel/intel-raw-odometry.clf";
  const auto r = run_onboard("--hal replay --log " + log + " --mode map --map-size 300 --no-progress --out " +
                             test_support::temp_dir("mapsize-known"));
  CHECK(r.status == 2);
  CHECK(r.output.find("exceeds the pool capacity of 16384") != std::string::npos);
  // A centre that leaves the start (the log's first pose, the map frame's origin) off the map.
  const auto off = run_onboard("--hal replay --log " + log + " --mode slam --map-size 20 --map-centre 15,0 --out " +
                               test_support::temp_dir("mapsize-off"));
  CHECK(off.status == 2);
  CHECK(off.output.find("lies outside the map") != std::string::npos);
}
