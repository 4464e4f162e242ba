#!/usr/bin/env python3
"""Time per SLAM update of several variants, in alternating rounds on one core.

The shared machine's speed drifts by tens of percent over an hour (docs/benchmarks/slam.md), so a
time measured alone says little. This runs every variant once per round, the rounds one after
another, and compares each run with the baseline's run of the same round. A variant is a build
directory plus onboard flags; the first variant is the baseline.

  tools/bench_speed.py --variant "default=build" --variant "split=build --proposal-samples split" \\
                       [--rounds 5] [--cpu 0] [--log ../shared/data/intel/intel-raw-odometry.clf] \\
                       [--particles 30] [--seed 1] [--identical]

Each run is `onboard --hal replay --log LOG --mode slam --particles N --seed S --no-progress`
pinned with taskset. Its time per update is summary.json's `estimate` task (its runs with work:
the SLAM updates), mean and p99. The round's order rotates (round r starts with variant r), so no
variant always runs right after the same one. --identical also compares each variant's
trajectory.txt and map.pgm with the baseline's, byte for byte (e.g. for a compiler flag that
must not change results).

Prints a Markdown table: per variant the median over the rounds of the mean and of the p99, the
range of the means, and the median and range of the per-round ratio to the baseline.
"""
import argparse
import filecmp
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
INTEL = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "data", "intel", "intel-raw-odometry.clf"))


def parse_variant(spec):
    """'label=build flags...' -> (label, build, [flags])."""
    label, sep, rest = spec.partition("=")
    words = rest.split()
    if not sep or not label or not words:
        raise ValueError(f"--variant {spec!r}: expected LABEL=BUILD [FLAGS...]")
    return label, words[0], words[1:]


def rotation(count, round_index):
    """The order of the variants in a round: round r starts with variant r (mod count)."""
    return [(round_index + i) % count for i in range(count)]


def summarize(means, p99s):
    """means[v][r], p99s[v][r] (variant v, round r; variant 0 the baseline) -> one row per variant."""
    rows = []
    for v in range(len(means)):
        ratios = [m / b for m, b in zip(means[v], means[0])]
        rows.append({
            "mean_median": statistics.median(means[v]),
            "mean_min": min(means[v]),
            "mean_max": max(means[v]),
            "p99_median": statistics.median(p99s[v]),
            "ratio_median": statistics.median(ratios),
            "ratio_min": min(ratios),
            "ratio_max": max(ratios),
        })
    return rows


def self_test():
    assert parse_variant("a=build --x 1") == ("a", "build", ["--x", "1"])
    assert parse_variant("b=/tmp/b") == ("b", "/tmp/b", [])
    for bad in ("nobuild", "=build", "a="):
        try:
            parse_variant(bad)
        except ValueError:
            continue
        raise AssertionError(f"accepted {bad!r}")
    assert rotation(3, 0) == [0, 1, 2] and rotation(3, 1) == [1, 2, 0] and rotation(3, 5) == [2, 0, 1]
    # The ratio is taken per round, then the median: a round where the machine ran slow for both
    # variants does not move it.
    rows = summarize([[5.0, 10.0, 5.2], [4.5, 9.0, 4.68]], [[8.0, 16.0, 8.4], [7.0, 14.0, 7.2]])
    assert rows[0]["ratio_median"] == 1.0
    assert abs(rows[1]["ratio_median"] - 0.9) < 1e-12 and abs(rows[1]["ratio_max"] - 0.9) < 1e-12
    assert rows[1]["mean_median"] == 4.68 and rows[1]["mean_max"] == 9.0 and rows[1]["p99_median"] == 7.2
    print("self-test passed")
    return 0


def run_once(onboard, flags, args, out):
    cmd = [onboard, "--hal", "replay", "--log", args.log, "--mode", "slam", "--particles", str(args.particles),
           "--seed", str(args.seed), "--no-progress", "--out", out] + flags
    if shutil.which("taskset"):
        cmd = ["taskset", "-c", str(args.cpu)] + cmd
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    task = next(t for t in summary["tasks"] if t["name"] == "estimate")
    return task["mean_us"] / 1000.0, task["p99_us"] / 1000.0


def same_outputs(a, b):
    return all(filecmp.cmp(os.path.join(a, n), os.path.join(b, n), shallow=False) for n in ("trajectory.txt", "map.pgm"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", action="append", default=[], help="LABEL=BUILD [FLAGS...]; the first is the baseline")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--cpu", type=int, default=0)
    ap.add_argument("--log", default=INTEL)
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--identical", action="store_true", help="compare trajectory.txt and map.pgm with the baseline's")
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    try:
        variants = [parse_variant(v) for v in args.variant]
    except ValueError as e:
        print(e, file=sys.stderr)
        return 2
    if len(variants) < 2 or args.rounds < 1:
        print("need at least two --variant and one round", file=sys.stderr)
        return 2
    for label, build, _ in variants:
        if not os.access(os.path.join(build, "firmware", "onboard"), os.X_OK):
            print(f"{label}: no {build}/firmware/onboard", file=sys.stderr)
            return 2
    tmp = tempfile.mkdtemp(prefix="bench_speed_")
    means = [[0.0] * args.rounds for _ in variants]
    p99s = [[0.0] * args.rounds for _ in variants]
    identical = [True] * len(variants)
    for r in range(args.rounds):
        for v in rotation(len(variants), r):
            label, build, flags = variants[v]
            out = os.path.join(tmp, f"v{v}")
            means[v][r], p99s[v][r] = run_once(os.path.join(build, "firmware", "onboard"), flags, args, out)
            print(f"round {r + 1} {label}: {means[v][r]:.3f} ms (p99 {p99s[v][r]:.1f})", file=sys.stderr, flush=True)
        if args.identical and r == 0:
            identical = [same_outputs(os.path.join(tmp, "v0"), os.path.join(tmp, f"v{v}")) for v in range(len(variants))]
    rows = summarize(means, p99s)
    print(f"{args.rounds} alternating rounds, {os.path.basename(args.log)}, {args.particles} particles, seed {args.seed}, "
          f"core {args.cpu}; the baseline is {variants[0][0]}\n")
    head = "| variant | build | flags | mean ms: median (range) | p99 ms: median | ratio to the baseline: median (range) |"
    print(head + (" byte-identical |" if args.identical else ""))
    print("|---" * (7 if args.identical else 6) + "|")
    for (label, build, flags), row, same in zip(variants, rows, identical):
        print(f"| {label} | {build} | {' '.join(flags) or '-'} | {row['mean_median']:.3f} ({row['mean_min']:.3f}-{row['mean_max']:.3f}) | "
              f"{row['p99_median']:.1f} | {row['ratio_median']:.3f} ({row['ratio_min']:.3f}-{row['ratio_max']:.3f}) |"
              + (f" {'yes' if same else 'no'} |" if args.identical else ""))
    shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
