#!/usr/bin/env python3
"""SLAM benchmark on the real logs: accuracy, time per update, memory, allocations.

For each dataset and particle count, runs
  onboard --hal replay --log LOG --mode slam --particles N --seed S
(pinned to one core with taskset when available), reads summary.json (per-update times are the
`estimate` task's runs with work, i.e. the SLAM updates), measures peak resident memory with
/usr/bin/time, and scores trajectory.txt with tools/eval/kummerle_eval. Prints Markdown tables.

  tools/bench_slam.py --build build [--particles 1,8,15,30,50,100] [--seeds 1] [--datasets intel,csail]

Datasets (../shared/data):
  intel  intel-raw-odometry.clf scored against intel.relations (Kummerle et al. 2009); "direct"
         uses only relation endpoints with an estimated pose within 0.1 s, "carried" moves the
         others to their time through the raw odometry.
  csail  csail-raw-odometry.clf (361 beams) scored against GMapping's corrected trajectory
         (csail.corrected.log, times restored by scan content): relations between every scan pair
         up to 5 scans apart plus 1000 seeded random far pairs. This measures agreement with
         GMapping, not ground truth.
"""
import argparse
import json
import os
import random
import math
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "data"))


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def relations_from_reference(reference, out, near=5, far=1000, seed=1):
    traj = [tuple(map(float, l.split())) for l in open(reference) if l.strip()]
    def rel(a, b):
        dx, dy = b[1] - a[1], b[2] - a[2]
        c, s = math.cos(a[3]), math.sin(a[3])
        th = math.atan2(math.sin(b[3] - a[3]), math.cos(b[3] - a[3]))
        return c * dx + s * dy, -s * dx + c * dy, th
    pairs = [(i, j) for i in range(len(traj)) for j in range(i + 1, min(len(traj), i + near + 1))]
    rng = random.Random(seed)
    for _ in range(far):
        i, j = sorted(rng.sample(range(len(traj)), 2))
        pairs.append((i, j))
    with open(out, "w") as f:
        for i, j in pairs:
            x, y, th = rel(traj[i], traj[j])
            f.write(f"{traj[i][0]:.6f} {traj[j][0]:.6f} {x:.6f} {y:.6f} 0 0 0 {th:.6f}\n")


def score(build, trajectory, relations, odometry=None):
    """The evaluator's JSON, or None when no relation could be scored (exit status 3)."""
    cmd = [os.path.join(build, "tools/eval/kummerle_eval"), "--trajectory", trajectory, "--relations", relations, "--json"]
    if odometry:
        cmd += ["--odometry", odometry]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return json.loads(r.stdout) if r.returncode == 0 else None


def cell(result, key, fmt, with_count=False):
    if result is None:
        return "n/a"
    text = fmt.format(result[key]["mean"])
    if with_count:
        text += f" +/- {result[key]['std']:.3f} ({result['used']})"
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--particles", default="1,8,15,30,50,100")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--datasets", default="intel,csail")
    ap.add_argument("--extra", default="", help="more onboard flags for every run, e.g. '--match-spacing 0.05'")
    ap.add_argument("--no-header", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    onboard = os.path.join(args.build, "firmware/onboard")
    if not os.access(onboard, os.X_OK):
        print(f"bench_slam: no executable at {onboard}", file=sys.stderr)
        return 2
    tmp = tempfile.mkdtemp(prefix="bench-slam-")
    datasets = {}
    if "intel" in args.datasets:
        datasets["intel"] = dict(log=os.path.join(DATA, "intel/intel-raw-odometry.clf"),
                                 relations=os.path.join(DATA, "intel/intel.relations"))
    if "csail" in args.datasets:
        log = os.path.join(DATA, "mit-csail/csail-raw-odometry.clf")
        ref = os.path.join(tmp, "csail-reference.txt")
        run([os.path.join(args.build, "tools/eval/carmen_to_trajectory"), "--log",
             os.path.join(DATA, "mit-csail/csail.corrected.log"), "--time-from", log, "--out", ref])
        rel = os.path.join(tmp, "csail.relations")
        relations_from_reference(ref, rel)
        datasets["csail"] = dict(log=log, relations=rel)

    for name, d in datasets.items():
        print(f"\n### {name}: `{os.path.relpath(d['log'], DATA)}`\n")
        print("| particles | seed | trans. err. m (direct) | rot. err. deg (direct) | trans. err. m (carried) | "
              "updates | refused | mean ms/update | median | p99 | max | total s | peak RSS MiB | reserved MiB | "
              "patch pool high water | allocations after init |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for n in [int(x) for x in args.particles.split(",")]:
            for seed in range(1, args.seeds + 1):
                out = os.path.join(tmp, f"{name}-{n}-{seed}")
                cmd = ["/usr/bin/time", "-f", "%M %e", onboard, "--hal", "replay", "--log", d["log"], "--mode", "slam",
                       "--particles", str(n), "--seed", str(seed), "--no-progress", "--out", out] + args.extra.split()
                if shutil.which("taskset"):
                    cmd = ["taskset", "-c", "0"] + cmd
                r = run(cmd)
                rss_kb, wall = r.stderr.strip().splitlines()[-1].split()
                s = json.load(open(os.path.join(out, "summary.json")))
                est = next(t for t in s["tasks"] if t["name"] == "estimate")
                direct = score(args.build, os.path.join(out, "trajectory.txt"), d["relations"])
                carried = score(args.build, os.path.join(out, "trajectory.txt"), d["relations"], d["log"])
                pool = s["pools"]["slam_patches"]
                print(f"| {n} | {seed} | {cell(direct, 'translational_m', '{:.3f}', True)} | "
                      f"{cell(direct, 'rotational_deg', '{:.2f}')} | {cell(carried, 'translational_m', '{:.3f}')} | "
                      f"{s['slam']['updates']} | {s['slam']['refused_updates']} | "
                      f"{est['mean_us'] / 1000:.1f} | {est['median_us'] / 1000:.1f} | {est['p99_us'] / 1000:.1f} | "
                      f"{est['max_us'] / 1000:.1f} | {float(wall):.1f} | {int(rss_kb) / 1024:.0f} | "
                      f"{s['memory']['reserved_bytes'] / 2**20:.1f} | {pool['high_water']} / {pool['capacity']} | "
                      f"{s['allocations_after_init']} |", flush=True)
    shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
