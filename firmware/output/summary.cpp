#include "firmware/output/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "firmware/alloc/alloc_counter.hpp"
#include "firmware/output/json_writer.hpp"

namespace firmware {
namespace {

void write_pool(JsonWriter& j, const char* name, std::size_t capacity, std::size_t high_water,
                std::uint64_t exhausted, std::size_t bytes_per_item) {
  j.begin_object(name)
      .value("capacity", static_cast<std::uint64_t>(capacity))
      .value("high_water", static_cast<std::uint64_t>(high_water))
      .value("exhausted", exhausted)
      .value("bytes_per_item", static_cast<std::uint64_t>(bytes_per_item))
      .end_object();
}

void write_causes(JsonWriter& j, std::uint32_t causes) {
  j.begin_array("stop_causes_seen");
  if (causes & core::kStopEStop) j.value("", "estop");
  if (causes & core::kStopOdometryTimeout) j.value("", "odometry_timeout");
  if (causes & core::kStopLaserTimeout) j.value("", "laser_timeout");
  if (causes & core::kStopDeviceFault) j.value("", "device_fault");
  if (causes & core::kStopMapFull) j.value("", "map_full");
  if (causes & core::kStopOdometryFault) j.value("", "odometry_fault");
  j.end_array();
}

void write_slam(JsonWriter& j, const core::Rbpf& slam) {
  const core::RbpfStats& s = slam.stats();
  j.begin_object("slam")
      .value("particles", static_cast<std::uint64_t>(slam.params().particles))
      .value("updates", s.updates)
      .value("skipped_by_gating", s.skipped)
      .value("refused_updates", s.refused_updates)
      .value("unlogged_scans", s.unlogged_scans)
      .value("rejected_inputs", s.rejected_inputs)
      .value("resamplings", s.resamplings)
      .value("match_failures", s.match_failures)
      .value("gated_matches", s.gated_matches)
      .value("implausible_matches", s.implausible_matches)
      .value("guided_proposals", s.guided_proposals)
      .value("follower_retries", s.follower_retries)
      .value("likelihood_evaluations", s.evaluations)
      .value("second_heading_starts", slam.matcher().second_starts())
      .value("second_heading_wins", slam.matcher().second_wins())
      .value("last_neff", s.last_neff)
      .end_object();
}

// The decision times' median and maximum (us); sorts a copy (after the loop).
void write_explore(JsonWriter& j, const core::Explorer& e, const core::EscapeStats& escape,
                   const std::optional<SimFacts>& sim, double distance_m, std::uint64_t scans) {
  const core::ExploreStats& s = e.stats();
  std::vector<hal::TimeUs> times(e.decision_times().begin(), e.decision_times().end());
  std::sort(times.begin(), times.end());
  const double res = e.coverage().geometry().resolution;
  j.begin_object("explore")
      .value("strategy", core::to_string(e.params().selection.strategy))
      .value("alpha", e.params().selection.alpha)
      .value("count_n", e.params().count_n)
      .value("measure", core::to_string(e.params().measurement))
      .value("entropy_threshold", e.params().entropy_threshold)
      .value("termination", core::to_string(s.termination))
      .value("done", e.done())
      .value("path_length_m", distance_m)
      .value("integrated_scans", scans)
      .value("coverage_scans", s.coverage_scans)
      .value("measurements", s.measurements)
      .value("explored_area_m2", static_cast<double>(s.explored_cells) * res * res)
      .value("uncertain_observed_cells", static_cast<std::uint64_t>(s.uncertain_cells))
      .value("total_entropy_nats", s.total_entropy)
      .value("decisions", s.decisions)
      .value("decision_median_ms", times.empty() ? 0.0 : static_cast<double>(times[times.size() / 2]) / 1000.0)
      .value("decision_max_ms", times.empty() ? 0.0 : static_cast<double>(times.back()) / 1000.0)
      .value("settled_frontier_cells", static_cast<std::uint64_t>(s.settled_frontier_cells))
      .value("frontier_looks", s.looks)
      .value("arrivals", s.arrivals)
      .value("blocked_replans", s.blocked_replans)
      .value("escapes", escape.attempts)
      .value("escapes_succeeded", escape.succeeded)
      .value("escapes_failed", escape.failed)
      .value("escapes_refused", escape.refused)
      .value("escape_replans", s.escape_replans)
      .value("no_progress_replans", s.no_progress_replans)
      .value("explored_replans", s.explored_replans)
      .value("no_path_replans", s.no_path_replans)
      .value("blacklisted", s.blacklisted)
      .value("blacklist_overwritten", s.blacklist_overwritten)
      .value("candidates_dropped", s.candidates_dropped)
      .value("frontier_cells_dropped", s.frontier_cells_dropped)
      .value("path_truncated", s.path_truncated)
      .value("decision_times_dropped", s.decision_times_dropped);
  if (sim && sim->explore) {
    const sim::ExploreScore& t = *sim->explore;
    j.value("reachable_free_cells", static_cast<std::uint64_t>(t.reachable_free_cells))
        .value("mapped_free_cells", static_cast<std::uint64_t>(t.mapped_free_cells))
        .value("mapped_percent", 100.0 * t.mapped_fraction())
        .value("mapped_percent_coverage_map", sim->explore_coverage ? 100.0 * sim->explore_coverage->mapped_fraction() : 0.0)
        .value("cells_above_entropy_threshold", static_cast<std::uint64_t>(t.high_entropy_cells));
  }
  j.end_object();
}

void write_sim(JsonWriter& j, const SimFacts& s) {
  j.begin_object("ground_truth")
      .value("distance_m", s.distance_m)
      .value("collisions", s.collisions)
      .value("final_position_error_m", std::hypot(s.true_pose.x - s.estimated_pose.x, s.true_pose.y - s.estimated_pose.y))
      .value("final_heading_error_rad", std::abs(core::normalize_angle(s.true_pose.theta - s.estimated_pose.theta)))
      .value("truth_poses_dropped", s.truth_poses_dropped)
      .end_object();
  j.begin_object("map_score")
      .value("wall_cells_seen", static_cast<std::uint64_t>(s.score.wall_cells_seen))
      .value("wall_cells_occupied", static_cast<std::uint64_t>(s.score.wall_cells_occupied))
      .value("wall_recall", s.score.wall_recall())
      .value("free_cells_observed", static_cast<std::uint64_t>(s.score.free_cells_observed))
      .value("free_cells_occupied", static_cast<std::uint64_t>(s.score.free_cells_occupied))
      .value("false_occupied_ratio", s.score.false_occupied_ratio())
      .end_object();
}

void write_replay(JsonWriter& j, const ReplayFacts& r) {
  const replay::ParserStats& p = r.parser;
  j.begin_object("log")
      .value("path", r.log)
      .value("lines", p.lines)
      .value("records", p.records())
      .value("comments", p.comments)
      .value("skipped_message_types", p.skipped)
      .value("malformed_lines", p.malformed)
      .value("too_long_lines", p.too_long)
      .value("too_many_beams", p.too_many_beams)
      .value("out_of_order_stamps", r.out_of_order)
      .value("skipped_time_gaps", r.skipped_gaps)
      .value("skipped_time_s", r.skipped_s);
  j.begin_array("first_malformed");
  for (std::size_t i = 0; i < p.faults_kept && i < p.first_faults.size(); ++i) {
    j.begin_object()
        .value("line", p.first_faults[i].line)
        .value("fault", replay::to_string(p.first_faults[i].fault))
        .end_object();
  }
  j.end_array().end_object();
}

void write_causes_value(JsonWriter& j, std::uint32_t causes) {
  j.begin_array("causes");
  if (causes & core::kStopEStop) j.value("", "estop");
  if (causes & core::kStopOdometryTimeout) j.value("", "odometry_timeout");
  if (causes & core::kStopLaserTimeout) j.value("", "laser_timeout");
  if (causes & core::kStopDeviceFault) j.value("", "device_fault");
  if (causes & core::kStopMapFull) j.value("", "map_full");
  if (causes & core::kStopOdometryFault) j.value("", "odometry_fault");
  j.end_array();
}

void write_linux(JsonWriter& j, const LinuxFacts& d) {
  j.begin_object("devices");
  j.value("estop_source", d.estop_source);
  j.begin_array("warnings");
  for (const std::string& w : d.warnings) j.value("", w);
  j.end_array();
  const drivers::CanBusCounters& b = d.bus;
  j.begin_object("can")
      .value("bus", d.can)
      .value("rx_frames", b.rx_frames)
      .value("tx_frames", b.tx_frames)
      .value("rx_errors", b.rx_errors)
      .value("tx_errors", b.tx_errors)
      .value("error_frames", b.error_frames)
      .value("bus_off", b.bus_off)
      .value("restarts", b.restarts)
      .value("disconnects", b.disconnects)
      .value("reconnects", b.reconnects)
      .value("unknown_ids", d.odrive_bus.unknown_ids)
      .value("odrive_error_frames", d.odrive_bus.error_frames)
      .value("odrive_bus_off", d.odrive_bus.bus_off)
      .value("odrive_rx_errors", d.odrive_bus.rx_errors)
      .value("odrive_tx_errors", d.odrive_bus.tx_errors);
  j.begin_array("nodes");
  for (int i = 0; i < 2; ++i) {
    const drivers::OdriveNodeCounters& n = d.nodes[i];
    j.begin_object()
        .value("wheel", i == 0 ? "left" : "right")
        .value("node_id", static_cast<std::uint64_t>(d.node_ids[i]))
        .value("faulted_at_end", d.node_faulted[i])
        .value("encoder_frames", n.encoder_frames)
        .value("heartbeats", n.heartbeats)
        .value("stale", n.stale)
        .value("heartbeat_stale", n.heartbeat_stale)
        .value("axis_faults", n.axis_faults)
        .value("jumps", n.jumps)
        .value("wrong_dlc", n.wrong_dlc)
        .value("bad_value", n.bad_value)
        .value("unexpected", n.unexpected)
        .value("ignored", n.ignored)
        .value("commands", n.commands)
        .end_object();
  }
  j.end_array().end_object();
  const drivers::SerialLaserCounters& l = d.laser_counters;
  j.begin_object("laser")
      .value("device", d.laser)
      .value("state_at_end", d.laser_state)
      .value("last_error", d.laser_last_error)
      .value("scans", l.scans)
      .value("checksum_errors", l.checksum_errors)
      .value("malformed", l.malformed)
      .value("garbage", l.garbage)
      .value("superseded", l.superseded)
      .value("stalls", l.stalls)
      .value("init_failures", l.init_failures)
      .value("io_errors", l.io_errors)
      .value("device_errors", l.device_errors)
      .value("naks", l.naks)
      .value("restarts", l.restarts)
      .end_object();
  const drivers::GpioCounters& g = d.gpio_counters;
  j.begin_object("gpio")
      .value("chip", d.gpio)
      .value("estop_reads", g.reads)
      .value("read_errors", g.read_errors)
      .value("presses", g.presses)
      .value("releases", g.releases)
      .value("led_writes", g.led_writes)
      .value("led_errors", g.led_errors)
      .end_object();
  j.begin_object("led_pattern_cycles")
      .value("off", d.led_cycles[0])
      .value("solid", d.led_cycles[1])
      .value("slow_blink", d.led_cycles[2])
      .value("fast_blink", d.led_cycles[3])
      .end_object();
  j.begin_object("schedule")
      .value("lag_skips", d.lag_skips)
      .value("skipped_cycles", d.skipped_cycles)
      .end_object();
  j.begin_array("stop_events");
  for (const StopEvent& e : d.stop_events) {
    j.begin_object().value("raised_s", hal::to_seconds(e.raised_us));
    write_causes_value(j, e.causes);
    j.value("v_before", e.v_before)
        .value("w_before", e.w_before)
        .value("zero_after_cycles", static_cast<std::int64_t>(e.zero_after_cycles))
        .value("cleared_s", e.cleared_us < 0 ? -1.0 : hal::to_seconds(e.cleared_us))
        .end_object();
  }
  j.end_array();
  j.value("stop_events_dropped", d.stop_events_dropped);
  j.end_object();
}

}  // namespace

bool write_summary(const std::string& path, const RunFacts& f, core::TaskTable& tasks,
                   const core::MappingController& c, const core::Arena& arena, std::string& error) {
  const Options& o = *f.options;
  const core::ControllerStats& s = c.stats();
  JsonWriter j;
  j.begin_object()
      .value("schema", "onboard-summary/1")
      .value("hal", to_string(o.hal))
      .value("mode", to_string(o.mode))
      .value(f.replay ? "log" : "world", f.source)
      .value("seed", o.seed)
      .value("laser", o.laser)
      .value("pose_source", o.pose_source)
      .value("end_reason", f.end_reason)
      .value("simulated_seconds", f.simulated_s)
      .value("wall_seconds", f.wall_s)
      .value("realtime_factor", f.wall_s > 0 ? f.simulated_s / f.wall_s : 0.0)
      .value("cycles", tasks.cycles())
      .value("late_cycles", tasks.late_cycles())
      .value("max_cycle_us", tasks.max_cycle_us())
      .value("allocations_after_init", f.allocations_after_init)
      .value("allocation_counting", alloc_counter::counts_malloc() ? "operator_new_and_malloc" : "operator_new");

  j.begin_object("scans")
      .value("received", s.scans_received)
      .value("integrated", s.scans_integrated)
      .value("without_pose", s.scans_without_pose)
      .value("rejected", s.scans_rejected)
      .value("overwritten", s.scans_overwritten)
      .value("beams_skipped", s.beams_skipped)
      .end_object();

  j.begin_object("route")
      .value("waypoints", static_cast<std::uint64_t>(c.follower().size()))
      .value("reached", static_cast<std::uint64_t>(c.follower().next_index() - c.follower().skipped()))
      .value("skipped", static_cast<std::uint64_t>(c.follower().skipped()))
      .value("complete", c.route_done())
      .end_object();

  j.begin_object("memory")
      .value("arena_capacity_bytes", static_cast<std::uint64_t>(arena.capacity()))
      .value("reserved_bytes", static_cast<std::uint64_t>(arena.used()))
      .value("arena_refusals", static_cast<std::uint64_t>(arena.refusals()));
  j.begin_object("reserved_by_module");
  for (const core::ArenaModuleUsage& m : arena.modules()) j.value(m.name, static_cast<std::uint64_t>(m.bytes));
  j.end_object().end_object();

  j.begin_object("pools");
  if (c.estimator() == core::Estimator::kRbpfSlam) {
    const auto& sp = c.slam().patch_pool();
    write_pool(j, "slam_patches", sp.capacity(), sp.high_water(), sp.exhausted(), sp.bytes_per_patch());
    const auto& tp = c.slam().trajectories();
    write_pool(j, "trajectory_nodes", tp.capacity(), tp.high_water(), tp.exhausted(), sizeof(core::TrajectoryNode));
  } else {
    const auto& op = c.occupancy_pool();
    write_pool(j, "occupancy_patches", op.capacity(), op.high_water(), op.exhausted(), op.bytes_per_patch());
    const auto& rp = c.reflection_pool();
    write_pool(j, "reflection_patches", rp.capacity(), rp.high_water(), rp.exhausted(), rp.bytes_per_patch());
  }
  write_pool(j, "trajectory_log", c.trajectory_capacity(), c.trajectory().size(),
             s.poses_dropped, sizeof(core::StampedPose));
  j.end_object();

  j.begin_array("tasks");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const core::TaskSpec& spec = tasks.spec(i);
    const core::TaskStats& st = tasks.stats(i);
    const core::TaskSummary sum = tasks.summarize(i);
    j.begin_object()
        .value("name", spec.name)
        .value("period_us", spec.period)
        .value("budget_us", spec.budget)
        .value("runs", st.runs)
        .value("busy_runs", st.busy_runs)
        .value("overruns", st.overruns)
        .value("median_us", sum.median_us)
        .value("p99_us", sum.p99_us)
        .value("max_us", sum.max_us)
        .value("mean_us", sum.mean_us)
        .end_object();
  }
  j.end_array();

  j.begin_object("faults")
      .value("collisions", f.sim ? f.sim->collisions : 0u)
      .value("estop_cycles", s.estop_cycles)
      .value("stop_cycles", s.stop_cycles)
      .value("laser_errors", s.laser_errors)
      .value("odometry_errors", s.odometry_errors)
      .value("drive_errors", s.drive_errors)
      .value("map_cells_refused", s.cells_refused)
      .value("slam_updates_refused", s.slam_updates_refused)
      .value("collision_check_stops", s.collision_stops)
      .value("trajectory_poses_dropped", s.poses_dropped);
  write_causes(j, s.faults_seen);
  j.end_object();

  if (c.estimator() == core::Estimator::kRbpfSlam) write_slam(j, c.slam());
  if (c.planner() == core::Planner::kExplore) {
    write_explore(j, c.explorer(), c.escape().stats(), f.sim, f.sim ? f.sim->distance_m : 0.0, s.scans_integrated);
  }
  if (f.sim) write_sim(j, *f.sim);
  if (f.replay) write_replay(j, *f.replay);
  if (f.linux_devices) write_linux(j, *f.linux_devices);
  j.end_object();

  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr) {
    error = "cannot write " + path;
    return false;
  }
  const std::string& text = j.str();
  bool ok = std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fputc('\n', out) != EOF;
  ok = std::fclose(out) == 0 && ok;
  if (!ok) error = "write failed: " + path;
  return ok;
}

}  // namespace firmware
