#include "firmware/run/run.hpp"

#include <unistd.h>

#include <csignal>
#include <chrono>
#include <thread>

#include "drivers/clock/linux_monotonic_clock.hpp"
#include "firmware/alloc/alloc_counter.hpp"
#include "firmware/run/arena_storage.hpp"
#include "firmware/run/linux_session.hpp"
#include "firmware/output/trajectory_file.hpp"
#include "firmware/run/outputs.hpp"
#include "firmware/run/replay_session.hpp"
#include "firmware/run/sim_session.hpp"

namespace firmware {
namespace {

// A progress line, written without allocating (snprintf into a stack buffer, one write()).
void show_progress(std::FILE* stream, const char* text) {
  char line[160];
  const int n = std::snprintf(line, sizeof line, "\r  %s   ", text);
  if (n > 0) {
    const ssize_t written = ::write(fileno(stream), line, static_cast<std::size_t>(n));
    (void)written;
  }
}

struct LoopResult {
  std::uint64_t allocations = 0;
  double wall_s = 0.0;
  const char* end_reason = "duration";
};

// The loop itself: cycles until the session says it is done or `end` of its time is reached.
// Session: cycle(), elapsed(), done() -> reason or nullptr, progress(char*, size).
template <typename Session>
LoopResult run_loop(Session& session, hal::TimeUs end, bool realtime, std::FILE* progress) {
  drivers::LinuxMonotonicClock wall;
  LoopResult r;
  const hal::TimeUs wall_start = wall.now();
  hal::TimeUs next_progress = 0;
  const alloc_counter::Scope allocations;
  while (session.elapsed() < end) {
    session.cycle();
    if (const char* reason = session.done()) {
      r.end_reason = reason;
      break;
    }
    if (realtime) {
      const hal::TimeUs ahead = session.elapsed() - (wall.now() - wall_start);
      if (ahead > 0) std::this_thread::sleep_for(std::chrono::microseconds(ahead));
    }
    if (progress != nullptr && session.elapsed() >= next_progress) {
      next_progress = session.elapsed() + hal::kUsPerSecond * 5;
      char text[128];
      session.progress(text, sizeof text);
      show_progress(progress, text);
    }
  }
  r.allocations = allocations.allocations();
  r.wall_s = hal::to_seconds(wall.now() - wall_start);
  if (progress != nullptr) std::fputc('\n', progress);
  return r;
}

// Adapters giving both sessions the loop's interface.
struct SimLoop {
  SimSession& s;
  double duration_s;
  void cycle() { s.cycle(); }
  hal::TimeUs elapsed() const { return s.now(); }
  const char* done() const {
    if (!s.tour_complete()) return nullptr;
    return s.controller().planner() == core::Planner::kExplore ? "exploration_done" : "tour_complete";
  }
  void progress(char* buf, std::size_t n) const {
    if (s.controller().planner() == core::Planner::kExplore) {
      const core::ExploreStats& e = s.controller().explorer().stats();
      std::snprintf(buf, n, "%6.1f / %.0f s simulated, %llu decisions, %zu frontier cells, %llu scans",
                    hal::to_seconds(s.now()), duration_s, static_cast<unsigned long long>(e.decisions),
                    e.last_frontier_cells, static_cast<unsigned long long>(s.controller().stats().scans_integrated));
      return;
    }
    const auto& f = s.controller().follower();
    std::snprintf(buf, n, "%6.1f / %.0f s simulated, waypoint %zu / %zu, %llu scans", hal::to_seconds(s.now()),
                  duration_s, f.next_index(), f.size(),
                  static_cast<unsigned long long>(s.controller().stats().scans_integrated));
  }
};

struct ReplayLoop {
  ReplaySession& s;
  void cycle() { s.cycle(); }
  hal::TimeUs elapsed() const { return s.elapsed(); }
  const char* done() const { return s.finished() ? "log_end" : nullptr; }
  void progress(char* buf, std::size_t n) const {
    std::snprintf(buf, n, "%8.1f s of log, %llu scans integrated", hal::to_seconds(s.elapsed()),
                  static_cast<unsigned long long>(s.controller().stats().scans_integrated));
  }
};

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

struct LinuxLoop {
  LinuxSession& s;
  void cycle() { s.cycle(); }
  hal::TimeUs elapsed() const { return s.elapsed(); }
  const char* done() const {
    if (g_stop_signal == SIGINT) return "sigint";
    if (g_stop_signal != 0) return "sigterm";
    return nullptr;
  }
  void progress(char* buf, std::size_t n) const {
    const auto& f = s.controller().follower();
    std::snprintf(buf, n, "%8.1f s, waypoint %zu / %zu, %llu scans, stop causes 0x%x", hal::to_seconds(s.elapsed()),
                  f.next_index(), f.size(), static_cast<unsigned long long>(s.controller().stats().scans_integrated),
                  s.controller().stop_causes());
  }
};

}  // namespace

RunOutcome run_sim(const Options& o, std::FILE* progress) {
  core::Arena& arena = static_arena();
  static SimSession session;  // static: large, and its devices outlive the loop
  if (std::string err = session.init(o, arena); !err.empty()) return {2, err};
  if (std::string err = make_dir(o.out); !err.empty()) return {1, err};

  const double duration_s = sim_duration_s(o);
  SimLoop loop{session, duration_s};
  const LoopResult r = run_loop(loop, hal::from_seconds(duration_s), o.realtime, progress);
  session.controller().finish_estimates();

  RunFacts facts{&o, session.scenario().name, hal::to_seconds(session.now()), r.wall_s, r.allocations, r.end_reason,
                 SimFacts{}, std::nullopt, std::nullopt};
  SimFacts& truth = *facts.sim;
  truth.distance_m = session.robot().base().distance_travelled();
  truth.collisions = session.robot().base().collisions();
  truth.score = session.score();
  truth.true_pose = session.robot().base().pose();
  truth.estimated_pose = session.controller().pose();
  if (session.controller().planner() == core::Planner::kExplore) {
    truth.explore = session.explore_score();
    truth.explore_coverage = session.coverage_explore_score();
  }
  truth.truth_poses_dropped = session.truth_dropped();
  if (std::string err = write_outputs(o.out, facts, session.tasks(), session.controller(), arena); !err.empty()) {
    return {1, err};
  }
  std::string err;
  if (!write_trajectory(session.truth(), o.out + "/truth.txt", err)) return {1, err};
  return {0, ""};
}

RunOutcome run_replay(const Options& o, std::FILE* progress) {
  core::Arena& arena = static_arena();
  static ReplaySession session;
  if (std::string err = session.init(o, arena); !err.empty()) return {2, err};
  if (std::string err = make_dir(o.out); !err.empty()) return {1, err};

  ReplayLoop loop{session};
  const hal::TimeUs end = o.duration_s ? hal::from_seconds(*o.duration_s) : INT64_MAX;
  const LoopResult r = run_loop(loop, end, o.realtime, progress);
  session.controller().finish_estimates();

  RunFacts facts{&o, o.log, hal::to_seconds(session.elapsed()), r.wall_s, r.allocations, r.end_reason,
                 std::nullopt, ReplayFacts{o.log, session.hal().parser_stats(), session.hal().out_of_order(),
                                         session.skipped_gaps(), hal::to_seconds(session.skipped_time())}, std::nullopt};
  if (facts.replay->parser.records() == 0) return {2, "log '" + o.log + "' holds no usable record"};
  if (std::string err = write_outputs(o.out, facts, session.tasks(), session.controller(), arena); !err.empty()) {
    return {1, err};
  }
  return {0, ""};
}

RunOutcome run_linux(const Options& o, std::FILE* progress) {
  core::Arena& arena = static_arena();
  static LinuxSession session;
  if (std::string err = session.init(o, arena); !err.empty()) {
    session.shutdown();
    return {2, err};
  }
  if (std::string err = make_dir(o.out); !err.empty()) {
    session.shutdown();
    return {1, err};
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  LinuxLoop loop{session};
  const hal::TimeUs end = o.duration_s ? hal::from_seconds(*o.duration_s) : INT64_MAX;
  const LoopResult r = run_loop(loop, end, /*realtime=*/true, progress);
  session.controller().finish_estimates();
  session.shutdown();

  RunFacts facts{&o, o.world_given ? session.scenario().name : std::string(), hal::to_seconds(session.elapsed()),
                 r.wall_s, r.allocations, r.end_reason, std::nullopt, std::nullopt, session.facts()};
  if (!o.scan_times.empty()) {
    if (std::string err = session.write_scan_times(o.scan_times); !err.empty()) return {1, err};
  }
  if (std::string err = write_outputs(o.out, facts, session.tasks(), session.controller(), arena); !err.empty()) {
    return {1, err};
  }
  return {0, ""};
}

}  // namespace firmware
