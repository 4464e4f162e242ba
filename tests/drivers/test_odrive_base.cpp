// OdriveBase over an in-memory bus: odometry from encoder position deltas (straight line, turn in
// place, a known arc, wheel signs and gear ratio, arbitrary start positions), drive commands, and
// every counted fault: stale node, implausible jump, error frames and bus-off, unknown ids, wrong
// DLC, non-finite values, axis errors and states in heartbeats, another master on the bus.
#include <catch2/catch.hpp>

#include <linux/can/error.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "drivers/can/frame_queue_bus.hpp"
#include "drivers/can/odrive_base.hpp"

using drivers::OdriveBase;
using drivers::OdriveBaseConfig;
using hal::ReadStatus;
namespace od = drivers::odrive;

namespace {

constexpr double kPi = std::numbers::pi;

struct Rig {
  drivers::FrameQueueBus bus;
  OdriveBase base;
  OdriveBaseConfig config;
  hal::TimeUs t = 0;
  double left = 0.0;   // motor turns
  double right = 0.0;
  int steps = 0;
  std::uint32_t axis_error[2] = {0, 0};
  std::uint8_t axis_state[2] = {od::kAxisStateClosedLoop, od::kAxisStateClosedLoop};
  hal::OdometrySample last{};

  explicit Rig(const OdriveBaseConfig& c = {}) : config(c) { REQUIRE(base.init(bus, config) == nullptr); }

  void push_heartbeats() {
    bus.push_rx(t, od::encode_heartbeat(config.left_node, {axis_error[0], axis_state[0], 0, 0, 0}));
    bus.push_rx(t, od::encode_heartbeat(config.right_node, {axis_error[1], axis_state[1], 0, 0, 0}));
  }
  void push_encoders(double vl = 0.0, double vr = 0.0) {
    bus.push_rx(t, od::encode_encoder_estimates(config.left_node,
                                                {static_cast<float>(left), static_cast<float>(vl)}));
    bus.push_rx(t, od::encode_encoder_estimates(config.right_node,
                                                {static_cast<float>(right), static_cast<float>(vr)}));
  }
  // One 10 ms cycle: the motors move by (dl, dr) turns, both nodes report, odometry is read.
  ReadStatus step(double dl, double dr, hal::TimeUs dt = 10'000) {
    t += dt;
    left += dl;
    right += dr;
    if (steps % 10 == 0) push_heartbeats();
    ++steps;
    push_encoders(dl / hal::to_seconds(dt), dr / hal::to_seconds(dt));
    hal::OdometrySample s{};
    const ReadStatus st = base.odometry().read(t, s);
    if (st == ReadStatus::kOk) last = s;
    return st;
  }
  // Runs n steps; returns how many were not kOk.
  int run(int n, double dl, double dr) {
    int bad = 0;
    for (int i = 0; i < n; ++i) bad += step(dl, dr) == ReadStatus::kOk ? 0 : 1;
    return bad;
  }
};

double wheel_turns(double meters, double radius = 0.1) { return meters / (2.0 * kPi * radius); }

}  // namespace

TEST_CASE("odometry needs a baseline from both nodes, then reports each new pair", "[odrive]") {
  Rig rig;
  hal::OdometrySample s{};
  CHECK(rig.base.odometry().read(0, s) == ReadStatus::kError);  // nothing heard yet: faulted
  CHECK(rig.base.faulted());
  CHECK(rig.step(0.0, 0.0) == ReadStatus::kNoData);  // baselines only
  CHECK_FALSE(rig.base.faulted());
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);
  // Only one node reported: no pair yet.
  rig.t += 10'000;
  rig.left += 0.01;
  rig.bus.push_rx(rig.t, od::encode_encoder_estimates(0, {static_cast<float>(rig.left), 1.0f}));
  CHECK(rig.base.odometry().read(rig.t, s) == ReadStatus::kNoData);
  CHECK(rig.base.odometry_counters().samples == 1);
}

TEST_CASE("straight line from encoder deltas", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(100, 0.01, 0.01) == 0);
  CHECK(rig.last.x == Approx(0.2 * kPi).margin(1e-6));
  CHECK(rig.last.y == Approx(0.0).margin(1e-9));
  CHECK(rig.last.theta == Approx(0.0).margin(1e-9));
  CHECK(rig.last.v == Approx(0.2 * kPi).margin(1e-5));  // 1 turn/s from the vel estimates
  CHECK(rig.last.w == Approx(0.0).margin(1e-9));
  CHECK(rig.last.stamp == rig.t);
}

TEST_CASE("turn in place", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(100, -0.005, 0.005) == 0);  // half a wheel turn each way: 0.314 m
  CHECK(rig.last.x == Approx(0.0).margin(1e-9));
  CHECK(rig.last.y == Approx(0.0).margin(1e-9));
  CHECK(rig.last.theta == Approx(kPi / 2).margin(1e-6));
  CHECK(rig.last.w == Approx(kPi / 2).margin(1e-4));
}

TEST_CASE("a known arc is integrated exactly, whatever the step size", "[odrive]") {
  // Left wheel 0.3 m, right 0.5 m: s = 0.4 m, dtheta = 0.5 rad on a circle.
  const double expected_x = 0.4 * std::sin(0.5) / 0.5;
  const double expected_y = 0.4 * (1.0 - std::cos(0.5)) / 0.5;
  OdriveBaseConfig c;
  c.heartbeat_timeout = 0;  // steps of up to a second
  c.stale_timeout = 2'000'000;
  for (const int n : {1, 7, 100, 400}) {
    Rig rig(c);
    rig.step(0, 0);
    // Over one second in n steps (a single 10 ms step of 0.5 m would be an implausible jump).
    int bad = 0;
    for (int i = 0; i < n; ++i) {
      bad += rig.step(wheel_turns(0.3) / n, wheel_turns(0.5) / n, 1'000'000 / n) == ReadStatus::kOk ? 0 : 1;
    }
    CHECK(bad == 0);
    INFO("steps " << n);
    CHECK(rig.last.x == Approx(expected_x).margin(1e-6));
    CHECK(rig.last.y == Approx(expected_y).margin(1e-6));
    CHECK(rig.last.theta == Approx(0.5).margin(1e-6));
  }
}

TEST_CASE("wheel signs, gear ratio, radius, track and start positions are honoured", "[odrive]") {
  OdriveBaseConfig c;
  c.left_node = 4;
  c.right_node = 9;
  c.left_sign = -1;   // mirrored motor: negative turns drive the left wheel forward
  c.gear_ratio = 10;  // 10 motor turns per wheel turn
  c.wheel_radius = 0.15;
  c.track = 0.5;
  Rig rig(c);
  rig.left = 1234.5;  // encoders start anywhere
  rig.right = -87.25;
  rig.step(0, 0);
  // 1 wheel turn forward on both: left motor -10 turns, right +10 turns.
  CHECK(rig.run(200, -0.05, 0.05) == 0);
  CHECK(rig.last.x == Approx(2 * kPi * 0.15).margin(2e-4));  // f32 ulp at 1234 turns
  CHECK(rig.last.theta == Approx(0.0).margin(1e-3));
  // Then the right wheel alone, 0.5 m: dtheta = 0.5 / 0.5 = 1 rad.
  const hal::OdometrySample before = rig.last;
  CHECK(rig.run(100, 0.0, wheel_turns(0.5, 0.15) * 10 / 100) == 0);
  CHECK(rig.last.theta - before.theta == Approx(1.0).margin(1e-4));
}

TEST_CASE("drive commands go out as Set_Input_Vel with signs and gear ratio", "[odrive]") {
  OdriveBaseConfig c;
  c.right_sign = -1;
  c.gear_ratio = 2;
  Rig rig(c);
  REQUIRE(rig.base.drive().write(5, {5, 1.0, 1.0}) == hal::WriteStatus::kOk);
  REQUIRE(rig.bus.tx_count() == 2);
  const double k = 2.0 / (2 * kPi * 0.1);
  const can_frame& l = rig.bus.tx(0).frame;
  const can_frame& r = rig.bus.tx(1).frame;
  CHECK(l.can_id == 0x00D);
  CHECK(r.can_id == 0x02D);
  CHECK(od::decode_input_vel(l)->vel == Approx((1.0 - 0.2) * k));
  CHECK(od::decode_input_vel(r)->vel == Approx(-(1.0 + 0.2) * k));
  CHECK(od::decode_input_vel(r)->torque_ff == 0.0f);
  CHECK(rig.base.drive().counters().samples == 1);

  // Non-finite: zero goes out, and the write reports the error.
  CHECK(rig.base.drive().write(6, {6, std::numeric_limits<double>::quiet_NaN(), 0.0}) ==
        hal::WriteStatus::kError);
  CHECK(od::decode_input_vel(rig.bus.tx(2).frame)->vel == 0.0f);
  CHECK(od::decode_input_vel(rig.bus.tx(3).frame)->vel == 0.0f);
  // Beyond max_wheel_speed (4 m/s) both wheels scale down together: the curvature is kept.
  REQUIRE(rig.base.drive().write(7, {7, 40.0, 20.0}) == hal::WriteStatus::kOk);  // 36 and 44 m/s
  CHECK(od::decode_input_vel(rig.bus.tx(4).frame)->vel == Approx(4.0 * 36.0 / 44.0 * k));
  CHECK(od::decode_input_vel(rig.bus.tx(5).frame)->vel == Approx(-4.0 * k));
  rig.bus.set_fail_writes(true);
  CHECK(rig.base.drive().write(7, {7, 0.0, 0.0}) == hal::WriteStatus::kError);
  CHECK(rig.base.bus_counters().tx_errors == 2);
  CHECK(rig.base.drive().counters().errors == 2);
}

TEST_CASE("a stale node faults odometry until it reports again, no distance is lost", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(10, 0.01, 0.01) == 0);
  // The right node falls silent for 300 ms while both wheels keep turning.
  int errors = 0;
  for (int i = 0; i < 30; ++i) {
    rig.t += 10'000;
    rig.left += 0.01;
    rig.right += 0.01;
    rig.bus.push_rx(rig.t, od::encode_encoder_estimates(0, {static_cast<float>(rig.left), 1.0f}));
    hal::OdometrySample s{};
    errors += rig.base.odometry().read(rig.t, s) == ReadStatus::kError ? 1 : 0;
  }
  CHECK(rig.base.node(OdriveBase::kRight).stale);
  CHECK(rig.base.faulted());
  CHECK(rig.base.node_counters(OdriveBase::kRight).stale == 1);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).stale == 0);
  CHECK(errors >= 20);  // from the 100 ms timeout on
  rig.push_heartbeats();
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);  // back: one long pair covers the gap
  CHECK_FALSE(rig.base.faulted());
  CHECK(rig.last.x == Approx(41 * 0.01 * 0.2 * kPi).margin(1e-6));
  CHECK(rig.base.node_counters(OdriveBase::kRight).stale == 1);
}

TEST_CASE("an implausible jump is counted and excluded from odometry", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(10, 0.01, 0.01) == 0);
  // The left encoder jumps by 5 turns in 10 ms (3.1 m: 314 m/s), then moves on normally.
  rig.left += 5.0;
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).jumps == 1);
  CHECK(rig.base.odometry().counters().dropped == 1);
  CHECK_FALSE(rig.base.faulted());  // a transient: the next pair is fine
  CHECK(rig.run(9, 0.01, 0.01) == 0);
  // 20 good steps of 0.01 turns; the step with the jump moved the right wheel but the left's
  // delta was dropped, so that one step adds half its distance and a small rotation.
  const double step = 0.01 * 0.2 * kPi;
  CHECK(rig.base.pose().x == Approx(19.5 * step).margin(1e-4));
  CHECK(rig.base.pose().theta == Approx(step / 0.4).margin(1e-6));
  // A speed just under the limit is not a jump: 4 m/s * (10 ms + 50 ms slack) = 0.24 m.
  CHECK(rig.step(wheel_turns(0.23), wheel_turns(0.23)) == ReadStatus::kOk);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).jumps == 1);
}

TEST_CASE("error frames are counted, bus-off faults until the controller restarts", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(3, 0.01, 0.01) == 0);
  can_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_PROT;
  err.len = CAN_ERR_DLC;
  rig.bus.push_rx(rig.t + 1, err);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.bus_counters().error_frames == 1);
  CHECK_FALSE(rig.base.faulted());
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);

  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  rig.bus.push_rx(rig.t + 1, err);
  rig.t += 10'000;
  hal::OdometrySample s{};
  CHECK(rig.base.odometry().read(rig.t, s) == ReadStatus::kError);
  CHECK(rig.base.faulted());
  CHECK(rig.base.bus_counters().bus_off == 1);
  err.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  rig.bus.push_rx(rig.t + 1, err);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);  // the restart frame is itself an event
  CHECK_FALSE(rig.base.faulted());
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);
  CHECK(rig.base.bus_counters().error_frames == 3);
}

TEST_CASE("unknown ids, wrong DLC, bad values and another master are counted", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(2, 0.01, 0.01) == 0);

  can_frame foreign = od::encode_heartbeat(7, {});  // node 7 is not ours
  rig.bus.push_rx(rig.t + 1, foreign);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  can_frame ext = od::encode_heartbeat(0, {});
  ext.can_id |= CAN_EFF_FLAG;
  rig.bus.push_rx(rig.t + 1, ext);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.bus_counters().unknown_ids == 2);

  // A 7-byte encoder frame from the right node: dropped and counted (its good frame follows).
  can_frame short_frame = od::encode_encoder_estimates(1, {0.0f, 0.0f});
  short_frame.len = 7;
  rig.bus.push_rx(rig.t + 1, short_frame);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node_counters(OdriveBase::kRight).wrong_dlc == 1);
  can_frame short_hb = od::encode_heartbeat(0, {});
  short_hb.len = 5;
  rig.bus.push_rx(rig.t + 1, short_hb);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).wrong_dlc == 1);

  rig.bus.push_rx(rig.t + 1, od::encode_encoder_estimates(0, {std::numeric_limits<float>::quiet_NaN(), 0.0f}));
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).bad_value == 1);

  rig.bus.push_rx(rig.t + 1, od::encode_input_vel(1, {1.0f, 0.0f}));  // another master
  rig.bus.push_rx(rig.t + 1, od::encode_encoder_estimates_request(0));
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node_counters(OdriveBase::kRight).unexpected == 1);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).unexpected == 1);

  can_frame iq{};
  iq.can_id = od::make_id(0, static_cast<od::Cmd>(0x014));
  iq.len = 8;
  rig.bus.push_rx(rig.t + 1, iq);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);  // other node->host traffic is fine
  CHECK(rig.base.node_counters(OdriveBase::kLeft).ignored == 1);

  // No distance lost across all that: 9 good steps' worth of both wheels.
  CHECK(rig.base.pose().x == Approx(9 * 0.01 * 0.2 * kPi).margin(1e-6));
  CHECK(rig.base.pose().theta == Approx(0.0).margin(1e-9));

  // On a shared bus, unknown ids are counted but not faults.
  OdriveBaseConfig c;
  c.strict_bus = false;
  Rig shared(c);
  shared.step(0, 0);
  shared.bus.push_rx(shared.t + 1, foreign);
  CHECK(shared.step(0.01, 0.01) == ReadStatus::kOk);
  CHECK(shared.base.bus_counters().unknown_ids == 1);
}

TEST_CASE("heartbeats: axis errors, states other than closed loop, and silence fault the node", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  CHECK(rig.run(5, 0.01, 0.01) == 0);
  rig.axis_error[1] = 0x800;  // watchdog expired
  rig.steps = 0;              // heartbeat on the next step
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);
  CHECK(rig.base.node(OdriveBase::kRight).axis_fault);
  CHECK(rig.base.node(OdriveBase::kRight).heartbeat.axis_error == 0x800u);
  CHECK(rig.base.faulted());
  CHECK(rig.run(5, 0.01, 0.01) == 5);  // persistent: every read is an error
  rig.axis_error[1] = 0;
  rig.steps = 0;
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);
  CHECK_FALSE(rig.base.faulted());
  // Odometry kept integrating through the fault.
  CHECK(rig.base.pose().x == Approx(12 * 0.01 * 0.2 * kPi).margin(1e-6));

  rig.axis_state[0] = od::kAxisStateIdle;
  rig.steps = 0;
  CHECK(rig.step(0.0, 0.0) == ReadStatus::kError);
  CHECK(rig.base.node(OdriveBase::kLeft).axis_fault);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).axis_faults == 1);
  CHECK(rig.base.node_counters(OdriveBase::kRight).axis_faults == 1);
  rig.axis_state[0] = od::kAxisStateClosedLoop;
  rig.steps = 0;
  CHECK(rig.step(0.0, 0.0) == ReadStatus::kOk);

  // Heartbeats stop (encoders continue): faulted after heartbeat_timeout.
  int errors = 0;
  for (int i = 0; i < 60; ++i) {
    rig.t += 10'000;
    rig.push_encoders();
    hal::OdometrySample s{};
    errors += rig.base.odometry().read(rig.t, s) == ReadStatus::kError ? 1 : 0;
  }
  CHECK(rig.base.node(OdriveBase::kLeft).heartbeat_stale);
  CHECK(rig.base.node_counters(OdriveBase::kLeft).heartbeat_stale == 1);
  CHECK(errors >= 9);

  // Not required: no heartbeat needed at all.
  OdriveBaseConfig c;
  c.heartbeat_timeout = 0;
  c.require_closed_loop = false;
  Rig quiet(c);
  quiet.t = 0;
  quiet.push_encoders();
  quiet.t += 10'000;
  quiet.right += 0.01;
  quiet.left += 0.01;
  quiet.push_encoders();
  hal::OdometrySample s{};
  quiet.base.odometry().read(0, s);
  CHECK(quiet.base.odometry().read(quiet.t, s) == ReadStatus::kOk);
}

TEST_CASE("configuration is validated", "[odrive]") {
  drivers::FrameQueueBus bus;
  OdriveBase base;
  OdriveBaseConfig c;
  c.right_node = 0;
  CHECK(std::string(base.init(bus, c)) == "left and right node ids must differ");
  c = {};
  c.left_node = 64;
  CHECK(base.init(bus, c) != nullptr);
  c = {};
  c.wheel_radius = 0;
  CHECK(base.init(bus, c) != nullptr);
  c = {};
  c.left_sign = 2;
  CHECK(base.init(bus, c) != nullptr);
  c = {};
  c.gear_ratio = std::numeric_limits<double>::infinity();
  CHECK(base.init(bus, c) != nullptr);
  CHECK(base.init(bus, {}) == nullptr);
}

TEST_CASE("read drains a bounded number of frames per call", "[odrive]") {
  OdriveBaseConfig c;
  c.max_frames_per_read = 4;
  Rig rig(c);
  for (int i = 0; i < 10; ++i) rig.bus.push_rx(0, od::encode_heartbeat(0, {0, 8, 0, 0, 0}));
  CHECK(rig.base.poll(0) == 4);
  CHECK(rig.bus.rx_pending() == 6);
}

TEST_CASE("receive errors are counted and do not stop draining, a lost bus is not counted per read", "[odrive]") {
  Rig rig;
  rig.step(0, 0);
  for (int i = 0; i < 3; ++i) rig.bus.push_rx_failure();
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kError);  // the pair behind the errors arrived too
  CHECK(rig.base.bus_counters().rx_errors == 3);
  CHECK(rig.base.pose().x == Approx(0.01 * 0.2 * kPi).margin(1e-9));
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);

  rig.bus.set_connected(false);
  int errors = 0;
  for (int i = 0; i < 20; ++i) errors += rig.step(0.01, 0.01) == ReadStatus::kError ? 1 : 0;
  CHECK(errors == 20);  // a disconnected bus is a persistent fault from the first read
  CHECK(rig.base.bus_counters().rx_errors == 3);
  CHECK(rig.base.faulted());
  rig.bus.set_connected(true);
  CHECK(rig.step(0.01, 0.01) == ReadStatus::kOk);  // the backlog of 20 cycles, one pair
  CHECK_FALSE(rig.base.faulted());
  CHECK(rig.base.pose().x == Approx(23 * 0.01 * 0.2 * kPi).margin(1e-6));
}
