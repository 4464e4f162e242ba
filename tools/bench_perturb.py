#!/usr/bin/env python3
"""Perturbation benchmark: SLAM on GMapping-corrected logs whose odometry was replaced by seeded noise.

For each dataset and seed, tools/eval/perturb_log turns the corrected log into SLAM input (the
corrected scan poses are the reference; the odometry is the reference motion perturbed with the
documented model, docs/replay.md section 5) and writes relations between reference scan pairs
(every pair up to 5 scans apart plus 1000 seeded random far pairs). Then
  onboard --hal replay --log NOISY --mode slam --particles N --seed S
runs (pinned to one core with taskset when available) and tools/eval/kummerle_eval scores its
trajectory.txt, and the noisy odometry alone, against those relations. The relations are mostly
short (scan pairs up to 5 apart), so their mean can stay near a metre while the map is globally
broken; the ATE column is the root mean square position error against the whole reference
trajectory after the best rigid fit (tools/motion_bias.py). Prints a Markdown table.

  tools/bench_perturb.py --build build [--datasets aces,fhw,fr079,killian] [--seeds 3]
                         [--particles 30] [--killian-particles 30,80] [--alpha A1,A2,A3,A4] [--cpu N]

Killian runs on a 272 m map (MAP_EXTENT below); the other logs on the default 102.4 m one.

--alpha is passed to perturb_log (its default 0.05,0.005,0.01,0.005 is about twice as harsh per
scan step as Intel's real odometry; 0.0125,0.002,0.005,0.002 matches it: docs/benchmarks/slam.md).
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import motion_bias  # noqa: E402  (the ATE, shared with the step-bias diagnostic)
DATA = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "data"))
LOGS = {
    "aces": "aces/aces_publicb.gfs.log",
    "fhw": "fhw/fhw-corrected.log.gz",
    "fr079": "fr079/freiburg-079-corrected.log.gz",
    "killian": "mit-killian/infinite-corridor-corrected.log.gz",
}
# Logs whose stamps are corrupt upstream get synthetic ones (perturb_log --retime, seconds per scan).
RETIME = {"killian": "0.2"}
# Logs larger than the default 102.4 m map get their own extent (onboard --map-size, --map-centre).
# Killian's reference trajectory, in the frame of its first pose (the SLAM map frame), spans
# x -213.7 .. 20.5 m and y -65.0 .. 141.1 m: a 272 m square (170 patches) on the centre of that
# box (-96, 38) leaves 18 m or more on every side (33 m along y). Not larger: at 80 particles every
# patch-handle table costs pool patches (firmware/run/slam_setup.cpp). The other logs fit the
# default map.
MAP_EXTENT = {"killian": ["--map-size", "272", "--map-centre", "-96,38"]}


def trajectory_error(trajectory, reference):
    """ATE rms (m) of the trajectory against the reference after the best rigid fit
    (tools/motion_bias.py); nan when nothing pairs up."""
    est, _ = motion_bias.load(trajectory)
    ref, _ = motion_bias.load(reference)
    r = motion_bias.absolute_error(est, ref)
    return r[0] if r else float("nan")


def run(cmd):
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def score(build, trajectory, relations):
    r = subprocess.run([os.path.join(build, "tools/eval/kummerle_eval"), "--trajectory", trajectory, "--relations",
                        relations, "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return json.loads(r.stdout) if r.returncode == 0 else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--datasets", default="aces,fhw,fr079,killian")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--particles", default="30")
    ap.add_argument("--killian-particles", default="30,80")
    ap.add_argument("--alpha", help="odometry noise of perturb_log (default: perturb_log's)")
    ap.add_argument("--cpu", default="0", help="core the SLAM runs are pinned to with taskset (default 0)")
    ap.add_argument("--first-seed", type=int, default=1, help="seeds run from here (default 1), --seeds of them")
    ap.add_argument("--extra", default="", help="more onboard flags for every run, e.g. '--observation-gain 1'")
    args = ap.parse_args()
    onboard = os.path.join(args.build, "firmware/onboard")
    perturb = os.path.join(args.build, "tools/eval/perturb_log")
    for exe in (onboard, perturb):
        if not os.access(exe, os.X_OK):
            print(f"bench_perturb: no executable at {exe}", file=sys.stderr)
            return 2
    tmp = tempfile.mkdtemp(prefix="bench-perturb-")
    pin = ["taskset", "-c", args.cpu] if shutil.which("taskset") else []
    print("| dataset | scans | particles | seed | odometry only: trans. err. m | SLAM trans. err. m (mean +/- std) | "
          "SLAM rot. err. deg | SLAM max trans. err. m | relations used | ATE rms m | updates | refused | mean ms/update | "
          "p99 ms | reserved MiB | allocations after init |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary = {}
    for name in args.datasets.split(","):
        counts = args.killian_particles if name == "killian" else args.particles
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            noisy = os.path.join(tmp, f"{name}-{seed}.log.gz")
            rel = os.path.join(tmp, f"{name}-{seed}.relations")
            odo = os.path.join(tmp, f"{name}-{seed}-odometry.txt")
            ref = os.path.join(tmp, f"{name}-{seed}-reference.txt")
            run([perturb, "--in", os.path.join(DATA, LOGS[name]), "--out", noisy, "--relations", rel, "--seed",
                 str(seed), "--noisy", odo, "--reference", ref] + (["--alpha", args.alpha] if args.alpha else [])
                + (["--retime", RETIME[name]] if name in RETIME else []))
            baseline = score(args.build, odo, rel)
            scans = sum(1 for _ in open(odo))
            for n in [int(x) for x in counts.split(",")]:
                out = os.path.join(tmp, f"{name}-{seed}-{n}")
                run(pin + [onboard, "--hal", "replay", "--log", noisy, "--mode", "slam", "--particles", str(n),
                           "--seed", str(seed), "--no-progress", "--out", out] + MAP_EXTENT.get(name, [])
                + args.extra.split())
                s = json.load(open(os.path.join(out, "summary.json")))
                est = next(t for t in s["tasks"] if t["name"] == "estimate")
                r = score(args.build, os.path.join(out, "trajectory.txt"), rel)
                t = r["translational_m"] if r else None
                ate = trajectory_error(os.path.join(out, "trajectory.txt"), ref)
                summary.setdefault((name, n), []).append((t["mean"] if t else float("nan"), ate))
                print(f"| {name} | {scans} | {n} | {seed} | "
                      f"{baseline['translational_m']['mean']:.3f} | "
                      + (f"{t['mean']:.3f} +/- {t['std']:.3f} | {r['rotational_deg']['mean']:.2f} | {t['max']:.3f} | "
                         f"{r['used']} | " if r else "n/a | n/a | n/a | 0 | ")
                      + f"{ate:.2f} | "
                      + f"{s['slam']['updates']} | {s['slam']['refused_updates']} | {est['mean_us'] / 1000:.1f} | "
                      f"{est['p99_us'] / 1000:.1f} | {s['memory']['reserved_bytes'] / 2**20:.1f} | "
                      f"{s['allocations_after_init']} |", flush=True)
    print("\n| dataset | particles | seeds | mean of the per-seed mean trans. err. m | worst seed | mean ATE rms m | worst ATE rms m |")
    print("|---|---|---|---|---|---|---|")
    for (name, n), v in summary.items():
        errors, ates = [e for e, _ in v], [a for _, a in v]
        print(f"| {name} | {n} | {len(v)} | {statistics.mean(errors):.3f} | {max(errors):.3f} | "
              f"{statistics.mean(ates):.2f} | {max(ates):.2f} |")
    shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
