// The control loop's claims, proven in-process on the composition the binary runs: zero heap
// allocations after init, the e-stop zeroing the command in the same cycle, recovery after.
// EIGEN_RUNTIME_NO_MALLOC comes from onboard_core's public compile definitions.
#include <Eigen/Core>
#include <catch2/catch.hpp>

#include <memory>
#include <vector>

#include "firmware/alloc/alloc_counter.hpp"
#include "firmware/run/sim_session.hpp"

namespace {
struct Harness {
  std::vector<std::byte> buffer = std::vector<std::byte>(std::size_t{48} << 20);
  core::Arena arena{buffer};
  std::unique_ptr<firmware::SimSession> session = std::make_unique<firmware::SimSession>();
  explicit Harness(firmware::Options o) { REQUIRE(session->init(o, arena) == ""); }
};
firmware::Options options_for(const char* world) {
  firmware::Options o;
  o.world = world;
  return o;
}
}  // namespace

TEST_CASE("the full control loop allocates nothing after init", "[loop][alloc]") {
  for (const char* world : {"office", "corridor", "hall"}) {
    INFO(world);
    Harness h(options_for(world));
    // Eigen's own run-time check is on too (it fires in builds with assertions, e.g. the sanitizer build).
    Eigen::internal::set_is_malloc_allowed(false);
    const alloc_counter::Scope scope;
    for (int i = 0; i < 3000; ++i) h.session->cycle();  // 30 s: 300 scans, every task many times
    const std::uint64_t allocations = scope.allocations();
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(allocations == 0);
    CHECK(h.session->controller().stats().scans_integrated >= 290);
    CHECK(h.session->tasks().stats(0).runs == 3000);
    CHECK(h.session->tasks().stats(2).runs == 3000);  // the planner steps every cycle
  }
}

TEST_CASE("the allocation counter does see allocations", "[alloc]") {
  const alloc_counter::Scope scope;
  auto p = std::make_unique<int>(3);
  std::vector<int> v(100);
  CHECK(scope.allocations() >= 2);
  CHECK(*p + v[0] == 3);
}

TEST_CASE("e-stop forces zero velocity in the same cycle and the robot recovers after", "[loop][safety]") {
  firmware::Options o = options_for("office");
  o.estop_presses.push_back({5.0, 2.0});
  Harness h(o);
  const hal::TimeUs press = hal::from_seconds(5.0);
  const hal::TimeUs release = hal::from_seconds(7.0);
  bool moving_before = false, moved_after = false;
  while (h.session->now() < hal::from_seconds(12.0)) {
    h.session->cycle();
    const hal::TimeUs now = h.session->now();
    const hal::DriveCommand& cmd = h.session->robot().drive().last();
    if (now < press && std::abs(cmd.v) > 0.1) moving_before = true;
    if (now >= press && now < release) {
      INFO("t = " << hal::to_seconds(now));
      REQUIRE(cmd.v == 0.0);  // the command written in this very cycle
      REQUIRE(cmd.w == 0.0);
      CHECK(h.session->robot().led().pattern() == hal::LedPattern::kFastBlink);
    }
    if (now > release + hal::from_seconds(2.0) && std::abs(cmd.v) > 0.1) moved_after = true;
  }
  CHECK(moving_before);
  CHECK(moved_after);
  CHECK(h.session->controller().stats().estop_cycles == 200);  // 2 s at 100 Hz
}

TEST_CASE("a stalled laser stops the robot within the timeout and it recovers", "[loop][safety]") {
  Harness h(options_for("office"));
  while (h.session->now() < hal::from_seconds(5.0)) h.session->cycle();
  h.session->robot().laser().set_stalled(true);
  const hal::TimeUs stalled_at = h.session->now();
  hal::TimeUs stopped_at = -1;
  while (h.session->now() < hal::from_seconds(8.0)) {
    h.session->cycle();
    if (stopped_at < 0 && h.session->robot().drive().last().v == 0.0 && h.session->robot().drive().last().w == 0.0) {
      stopped_at = h.session->now();
    }
  }
  REQUIRE(stopped_at > 0);
  // Laser timeout 0.5 s after the last scan (at most one laser period before the stall).
  CHECK(stopped_at - stalled_at <= hal::from_seconds(0.5) + 10'000);
  CHECK(h.session->controller().stop_causes() & core::kStopLaserTimeout);
  h.session->robot().laser().set_stalled(false);
  for (int i = 0; i < 300; ++i) h.session->cycle();
  CHECK(h.session->controller().stop_causes() == core::kStopNone);
  const hal::DriveCommand& resumed = h.session->robot().drive().last();
  CHECK(std::abs(resumed.v) + std::abs(resumed.w) > 0.0);
}
