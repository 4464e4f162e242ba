#!/usr/bin/env python3
"""Systematic error of a trajectory's steps against a reference (docs/benchmarks/slam.md,
"Matching against a partly mapped map pulls the pose back").

The Kuemmerle metric (tools/eval/kummerle_eval) says how large the errors are; this says whether
they lean one way. For every pair of consecutive poses that both files hold (matched by
timestamp), the estimated step's motion (in the frame of its first pose) is compared with the
reference's; the difference is split into the part along the reference step's direction of
travel, the part across it, and the heading. Noise sums to about zero over a long log, a bias
does not.

  tools/motion_bias.py --trajectory OUT/trajectory.txt --reference REF.txt [--min-step M] [--events DEG]

It also prints the absolute trajectory error after the rigid motion that fits the estimate best
onto the reference (ATE: root mean square and largest position error). The Kuemmerle mean over
mostly short relations can stay near a metre while the map is globally broken (MIT Killian:
1.35 m mean, ATE 14 m). --events DEG lists the steps whose heading differs from the
reference's by more than DEG degrees, with the running sum: a lost heading shows as one such
step, not as a drift.

Both files hold `timestamp x y theta` lines (onboard's trajectory.txt; perturb_log --reference).
With perturb_log --alpha 0,0,0,0 the odometry is the reference's own motion, so every
difference is the matcher's. The steps must be well above the reference's own jitter: on
FR079's 11 cm steps, the directions differ by 10 degrees on average, and the projection
shortens every step (docs/benchmarks/slam.md). Malformed lines are counted and skipped; exit 2
when a file cannot be read or no step pairs up.
"""
import argparse
import math
import statistics
import sys


def load(path):
    """{rounded timestamp: (x, y, theta)} and the number of malformed lines."""
    poses, bad = {}, 0
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts or parts[0].startswith("#"):
                continue
            try:
                t, x, y, th = (float(v) for v in parts[:4])
            except ValueError:
                bad += 1
                continue
            if not all(math.isfinite(v) for v in (t, x, y, th)):
                bad += 1
                continue
            poses[round(t, 3)] = (x, y, th)
    return poses, bad


def common_stamps(est, ref):
    """The timestamps both trajectories hold, in order."""
    return sorted(t for t in est if t in ref)


def relative(a, b):
    """b in the frame of a."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    return c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))


def step_errors(est, ref, min_step):
    """(along, across, heading) differences per step both trajectories hold."""
    stamps = common_stamps(est, ref)
    along, across, heading = [], [], []
    for t0, t1 in zip(stamps, stamps[1:]):
        e = relative(est[t0], est[t1])
        r = relative(ref[t0], ref[t1])
        length = math.hypot(r[0], r[1])
        if length < min_step:
            continue  # turning in place: no direction of travel to project on
        ux, uy = r[0] / length, r[1] / length
        dx, dy = e[0] - r[0], e[1] - r[1]
        along.append(dx * ux + dy * uy)
        across.append(-dx * uy + dy * ux)
        heading.append(math.atan2(math.sin(e[2] - r[2]), math.cos(e[2] - r[2])))
    return along, across, heading


def heading_events(est, ref, limit_rad):
    """(t, heading error, running sum of every step's heading error, reference pose, reference
    turn) for the steps whose heading error exceeds limit_rad (turns in place included)."""
    stamps = common_stamps(est, ref)
    events, running = [], 0.0
    for t0, t1 in zip(stamps, stamps[1:]):
        turn_est = relative(est[t0], est[t1])[2]
        turn_ref = relative(ref[t0], ref[t1])[2]
        e = math.atan2(math.sin(turn_est - turn_ref), math.cos(turn_est - turn_ref))
        running += e
        if abs(e) > limit_rad:
            events.append((t0, e, running, ref[t0], turn_ref))
    return events


def absolute_error(est, ref):
    """(rms, max) position error after the rigid motion (rotation and translation) that fits
    the estimated positions best onto the reference's, in closed form; None without poses."""
    stamps = common_stamps(est, ref)
    if not stamps:
        return None
    a = [est[t][:2] for t in stamps]
    b = [ref[t][:2] for t in stamps]
    n = len(a)
    ax, ay = sum(p[0] for p in a) / n, sum(p[1] for p in a) / n
    bx, by = sum(p[0] for p in b) / n, sum(p[1] for p in b) / n
    dot = sum((p[0] - ax) * (q[0] - bx) + (p[1] - ay) * (q[1] - by) for p, q in zip(a, b))
    cross = sum((p[0] - ax) * (q[1] - by) - (p[1] - ay) * (q[0] - bx) for p, q in zip(a, b))
    th = math.atan2(cross, dot)
    c, s = math.cos(th), math.sin(th)
    errors = [math.hypot(bx + c * (p[0] - ax) - s * (p[1] - ay) - q[0], by + s * (p[0] - ax) + c * (p[1] - ay) - q[1])
              for p, q in zip(a, b)]
    return math.sqrt(sum(e * e for e in errors) / n), max(errors)


def report(along, across, heading):
    return {
        "steps": len(along),
        "along_sum_m": sum(along),
        "along_median_mm": 1000.0 * statistics.median(along),
        "across_sum_m": sum(across),
        "heading_sum_rad": sum(heading),
        "heading_median_mrad": 1000.0 * statistics.median(heading),
    }


def self_test():
    # A reference driving 1 m steps along a bent path; the estimate falls 5 mm short of every
    # step and turns 1 mrad too far every other one, plus alternating sideways noise.
    ref, est = {}, {}
    rx = ry = rth = 0.0
    ex = ey = eth = 0.0
    for i in range(200):
        ref[float(i)] = (rx, ry, rth)
        est[float(i)] = (ex, ey, eth)
        turn = 0.01 if i % 50 < 25 else -0.01
        side = 0.002 if i % 2 else -0.002
        rx += math.cos(rth)
        ry += math.sin(rth)
        rth += turn
        ex += 0.995 * math.cos(eth) - side * math.sin(eth)
        ey += 0.995 * math.sin(eth) + side * math.cos(eth)
        eth += turn + (0.001 if i % 2 else 0.0)
    r = report(*step_errors(est, ref, 0.05))
    assert r["steps"] == 199, r
    assert abs(r["along_median_mm"] + 5.0) < 0.01, r
    assert abs(r["along_sum_m"] + 199 * 0.005) < 1e-6, r
    assert abs(r["across_sum_m"]) < 0.003, r
    assert abs(r["heading_sum_rad"] - 0.099) < 1e-9, r
    # The reference moved rigidly (turned 0.5 rad, shifted) fits back onto itself. A single
    # 0.3 rad heading loss at step 100 is the only event above 0.1 rad, and bends the estimate
    # metres away from the reference.
    c5, s5 = math.cos(0.5), math.sin(0.5)
    moved = {t: (3.0 + c5 * x - s5 * y, -2.0 + s5 * x + c5 * y, th + 0.5) for t, (x, y, th) in ref.items()}
    rms, worst = absolute_error(moved, ref)
    assert rms < 1e-9 and worst < 1e-9, (rms, worst)
    lost = dict(est)
    for t in lost:
        if t > 100.0:  # every pose after step 100 turned 0.3 rad about that step's pose
            x0, y0, th0 = est[100.0]
            x, y, th = est[t]
            c, s = math.cos(0.3), math.sin(0.3)
            lost[t] = (x0 + c * (x - x0) - s * (y - y0), y0 + s * (x - x0) + c * (y - y0), th + 0.3)
    events = heading_events(lost, ref, 0.1)
    assert [e[0] for e in events] == [100.0], events
    assert abs(events[0][1] - 0.3) < 1e-9, events
    assert absolute_error(lost, ref)[0] > 5.0
    assert heading_events(est, ref, 0.1) == []
    assert absolute_error({}, ref) is None
    print("motion_bias self-test: ok")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trajectory")
    ap.add_argument("--reference")
    ap.add_argument("--min-step", type=float, default=0.05, help="m; shorter reference steps are skipped")
    ap.add_argument("--events", type=float, metavar="DEG", help="list the steps whose heading error exceeds DEG")
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    if not args.trajectory or not args.reference:
        ap.error("--trajectory and --reference are required")
    try:
        est, bad_est = load(args.trajectory)
        ref, bad_ref = load(args.reference)
    except OSError as e:
        print(f"motion_bias: {e}", file=sys.stderr)
        return 2
    along, across, heading = step_errors(est, ref, args.min_step)
    if not along:
        print(f"motion_bias: no step pairs up (timestamps differ?; malformed lines skipped: {bad_est} trajectory, "
              f"{bad_ref} reference)", file=sys.stderr)
        return 2
    r = report(along, across, heading)
    print(f"steps {r['steps']} (malformed lines skipped: {bad_est} trajectory, {bad_ref} reference)")
    print(f"along travel: sum {r['along_sum_m']:.3f} m, median {r['along_median_mm']:.2f} mm per step")
    print(f"across: sum {r['across_sum_m']:.3f} m")
    print(f"heading: sum {r['heading_sum_rad']:.4f} rad, median {r['heading_median_mrad']:.3f} mrad per step")
    rms, worst = absolute_error(est, ref)
    print(f"absolute error after the best rigid fit: rms {rms:.3f} m, max {worst:.3f} m")
    if args.events is not None:
        for t, e, running, pose, turn in heading_events(est, ref, math.radians(args.events)):
            print(f"t {t:.3f}: heading error {math.degrees(e):+.2f} deg (sum {math.degrees(running):+.2f}), "
                  f"reference turned {math.degrees(turn):+.2f} deg at ({pose[0]:.1f}, {pose[1]:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
