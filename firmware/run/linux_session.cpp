#include "firmware/run/linux_session.hpp"

#include <cmath>
#include <cstdio>

#include "firmware/run/known_pose_pool.hpp"
#include "firmware/run/map_extent.hpp"
#include "firmware/run/slam_setup.hpp"
#include "firmware/run/task_plan.hpp"

namespace firmware {
LinuxSession::~LinuxSession() { shutdown(); }

std::string LinuxSession::open_estop(const Options& o) {
  drivers::EStopConfig ec;
  ec.debounce.release_time = static_cast<hal::TimeUs>(std::llround(o.estop_debounce_ms * 1000.0));
  if (!o.gpio.empty()) {
    std::string error;
    chip_ = drivers::GpiodChip::open(o.gpio, error);
    if (!chip_) return error;
    drivers::DigitalInput* in = chip_->request_input(static_cast<unsigned>(o.estop_line), "onboard-estop", error);
    if (in == nullptr) return error;
    gpio_estop_ = std::make_unique<drivers::GpioEStop>(*in, ec, gpio_counters_);
    estop_ = gpio_estop_.get();
    if (o.led_line >= 0) {
      drivers::DigitalOutput* out = chip_->request_output(static_cast<unsigned>(o.led_line), 0, "onboard-led", error);
      if (out == nullptr) return error;
      gpio_led_ = std::make_unique<drivers::GpioLed>(*out, gpio_counters_);
    }
    estop_source_ = "gpio";
    return "";
  }
  if (!o.estop_file.empty()) {
    estop_file_ = std::make_unique<drivers::FileInputLine>(o.estop_file.c_str());
    ec.active_low = false;  // the file holds the logical state
    gpio_estop_ = std::make_unique<drivers::GpioEStop>(*estop_file_, ec, gpio_counters_);
    estop_ = gpio_estop_.get();
    estop_source_ = "file";
    warnings_.push_back("e-stop from --estop-file " + o.estop_file + " (a test seam, not an e-stop circuit)");
    return "";
  }
  estop_ = &software_estop_;
  estop_source_ = "software";
  warnings_.push_back("no e-stop input (no --gpio): a software e-stop that always reads released was used; "
                      "a deployed robot must have --gpio CHIP --estop-line N");
  return "";
}

std::string LinuxSession::init(const Options& o, core::Arena& arena) {
  if (o.mode != Mode::kMap && o.mode != Mode::kSlam) {
    return std::string("--mode ") + to_string(o.mode) + " is not available with --hal linux (map or slam)";
  }
  can_spec_ = o.can;
  laser_spec_ = o.laser;
  core::Pose2 start{};
  if (o.world_given) {
    if (std::string err = load_scenario(o, scenario_); !err.empty()) return err;
    start = scenario_.start;
  } else if (o.start) {
    start = *o.start;
  }

  // The e-stop first: nothing moves before it is known.
  if (std::string err = open_estop(o); !err.empty()) return err;

  drivers::CanBusOptions bo;
  std::string error;
  bus_ = drivers::open_can_bus(o.can, bo, error);
  if (!bus_) return error;
  drivers::OdriveBaseConfig oc;
  oc.left_node = static_cast<std::uint8_t>(o.left_node);
  oc.right_node = static_cast<std::uint8_t>(o.right_node);
  oc.wheel_radius = o.wheel_radius;
  oc.track = o.track;
  oc.gear_ratio = o.gear_ratio;
  oc.left_sign = o.left_sign;
  oc.right_sign = o.right_sign;
  if (const char* err = base_.init(*bus_, oc)) return std::string("CAN '") + o.can + "': " + err;

  drivers::SerialLaserOptions lo;
  laser_ = drivers::open_serial_laser(o.laser, lo, clock_.now(), error);
  if (!laser_) return error;

  scan_times_.reserve(o.scan_times.empty() ? 0 : kMaxScanTimes);

  core::ControllerConfig cc;
  cc.pose_source = core::PoseSource::kOdometry;
  cc.start_pose = start;
  cc.stop_on_odometry_error = true;
  cc.slam = slam_params(o, start, o.usable_range);
  cc.slam_particles_per_cycle = slam_particles_per_cycle(o, false);
  cc.map_geometry = cc.slam.map_geometry;
  if (o.world_given) {
    if (std::string err = map_geometry_for(scenario_.geometry, cc.map_geometry); !err.empty()) return err;
    cc.slam.map_geometry = cc.map_geometry;
  }
  cc.beams.usable_range = o.usable_range;
  cc.estimator = o.mode == Mode::kSlam ? core::Estimator::kRbpfSlam : core::Estimator::kKnownPoses;
  if (std::string err = known_pose_pool(o, cc); !err.empty()) return err;
  if (std::string err = start_outside_map(cc.map_geometry, start); !err.empty()) return err;
  const core::Devices devices{&base_.odometry(), &scan_tap_, &base_.drive(), estop_, &led_tap_, nullptr};
  const std::span<const core::Waypoint> route = o.world_given ? std::span<const core::Waypoint>(scenario_.tour)
                                                              : std::span<const core::Waypoint>();
  if (core::Status s = controller_.init(arena, cc, devices, route); s != core::Status::kOk) {
    return std::string("controller init failed: ") + core::to_string(s);
  }
  if (core::Status s = build_task_table(arena, controller_, tasks_); s != core::Status::kOk) {
    return std::string("task table init failed: ") + core::to_string(s);
  }
  arena.seal();
  start_ = now_ = clock_.now();
  return "";
}

void LinuxSession::cycle() {
  now_ += kBasePeriodUs;
  const hal::TimeUs real = clock_.now();
  if (real - now_ > kMaxLagCycles * kBasePeriodUs) {
    // Too far behind to catch up by running cycles back to back: rejoin the clock.
    const hal::TimeUs behind = (real - now_) / kBasePeriodUs;
    now_ += behind * kBasePeriodUs;
    ++lag_skips_;
    skipped_cycles_ += static_cast<std::uint64_t>(behind);
  }
  tasks_.run_cycle(now_, clock_);
  record_stop_events();
}

void LinuxSession::record_stop_events() {
  const std::uint32_t causes = controller_.stop_causes();
  const hal::DriveCommand& cmd = controller_.last_command();
  const bool zero = cmd.v == 0.0 && cmd.w == 0.0;
  if (causes != core::kStopNone && last_causes_ == core::kStopNone) {
    if (event_count_ < events_.size()) {
      StopEvent& e = events_[event_count_++];
      e.raised_us = elapsed();
      e.causes = causes;
      e.v_before = last_v_;
      e.w_before = last_w_;
      e.zero_after_cycles = zero ? 0 : -1;
      pending_zero_ = !zero;
    } else {
      ++events_dropped_;
    }
  } else if (causes != core::kStopNone && event_count_ > 0) {
    StopEvent& e = events_[event_count_ - 1];
    e.causes |= causes;
    if (pending_zero_ && zero) {
      e.zero_after_cycles = static_cast<std::int32_t>((elapsed() - e.raised_us) / kBasePeriodUs);
      pending_zero_ = false;
    }
  } else if (causes == core::kStopNone && last_causes_ != core::kStopNone && event_count_ > 0) {
    events_[event_count_ - 1].cleared_us = elapsed();
  }
  last_causes_ = causes;
  last_v_ = cmd.v;
  last_w_ = cmd.w;
}

hal::ReadStatus LinuxSession::ScanTap::read(hal::TimeUs now, hal::LaserScan& out) {
  const hal::ReadStatus st = s_.laser_->read(now, out);
  if (st == hal::ReadStatus::kOk && s_.scan_times_.capacity() > 0) {
    if (s_.scan_times_.size() < s_.scan_times_.capacity()) {
      s_.scan_times_.push_back(s_.clock_.now());  // within the reserved capacity: no allocation
    } else {
      ++s_.scan_times_dropped_;
    }
  }
  return st;
}

hal::WriteStatus LinuxSession::LedTap::write(hal::TimeUs now, hal::LedPattern pattern) {
  ++s_.led_cycles_[static_cast<std::size_t>(pattern) & 3u];
  return s_.gpio_led_ ? s_.gpio_led_->write(now, pattern) : hal::WriteStatus::kOk;
}

void LinuxSession::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  const hal::TimeUs t = clock_.now();
  if (bus_) base_.write_drive(t, {t, 0.0, 0.0});
  if (laser_) laser_->shutdown();
  if (gpio_led_) gpio_led_->write(t, hal::LedPattern::kOff);
}

LinuxFacts LinuxSession::facts() const {
  LinuxFacts f;
  f.can = can_spec_;
  f.laser = laser_spec_;
  f.estop_source = estop_source_;
  f.gpio = chip_ ? chip_->name() : "";
  f.warnings = warnings_;
  if (bus_) f.bus = bus_->counters();
  f.odrive_bus = base_.bus_counters();
  for (int i = 0; i < 2; ++i) {
    const auto side = static_cast<drivers::OdriveBase::Side>(i);
    f.nodes[i] = base_.node_counters(side);
    f.node_faulted[i] = base_.node(side).faulted;
  }
  f.node_ids[0] = base_.config().left_node;
  f.node_ids[1] = base_.config().right_node;
  if (laser_) {
    f.laser_counters = laser_->serial_counters();
    f.laser_state = drivers::to_string(laser_->state());
    f.laser_last_error = laser_->last_error();
  }
  f.gpio_counters = gpio_counters_;
  for (std::size_t i = 0; i < 4; ++i) f.led_cycles[i] = led_cycles_[i];
  f.lag_skips = lag_skips_;
  f.skipped_cycles = skipped_cycles_;
  f.stop_events.assign(events_.begin(), events_.begin() + static_cast<std::ptrdiff_t>(event_count_));
  f.stop_events_dropped = events_dropped_;
  return f;
}

std::string LinuxSession::write_scan_times(const std::string& path) const {
  std::FILE* out = std::fopen(path.c_str(), "w");
  if (out == nullptr) return "cannot write " + path;
  std::fprintf(out, "# CLOCK_MONOTONIC us of each loop cycle whose laser read returned a new scan\n");
  for (const hal::TimeUs t : scan_times_) std::fprintf(out, "%lld\n", static_cast<long long>(t));
  if (scan_times_dropped_ > 0) {
    std::fprintf(out, "# %llu more not recorded (capacity)\n", static_cast<unsigned long long>(scan_times_dropped_));
  }
  return std::fclose(out) == 0 ? "" : "write failed: " + path;
}

}  // namespace firmware
