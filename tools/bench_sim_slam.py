#!/usr/bin/env python3
"""SLAM in the simulator against its ground truth: the tour of each built-in world.

For each world and seed, runs
  onboard --hal sim --world W --mode slam --particles N --seed S --duration D [--odometry-noise M]
(pinned to one core with taskset when available) and scores trajectory.txt against truth.txt, the
simulator's true pose at every scan's stamp:
  absolute  the distance between estimate and truth at the same stamp, mean and max (SLAM starts
            at the true start pose, so the frames agree);
  relations the Kummerle et al. 2009 metric (tools/eval/kummerle_eval) on relations built from
            truth.txt as bench_slam.py builds them for CSAIL: every scan pair up to 5 apart plus
            1000 seeded random far pairs.
Plus the map against the world (wall recall, false occupied share) and the filter's counts.

  tools/bench_sim_slam.py --build build [--worlds office,corridor,hall] [--seeds 1,2,3]
                          [--particles 30] [--noise typical|none] [--duration 900] [--extra '--match-bound 0']
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_slam import relations_from_reference, score  # noqa: E402


def read_poses(path):
    poses = {}
    for line in open(path):
        f = line.split()
        if len(f) == 4:
            poses[f[0]] = tuple(map(float, f[1:]))
    return poses


def absolute_errors(trajectory, truth):
    est, ref = read_poses(trajectory), read_poses(truth)
    errors = [math.hypot(p[0] - ref[t][0], p[1] - ref[t][1]) for t, p in est.items() if t in ref]
    return errors, len(est) - len(errors)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--worlds", default="office,corridor,hall")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--noise", default="typical", choices=["typical", "none"])
    ap.add_argument("--duration", type=float, default=900.0)
    ap.add_argument("--extra", default="", help="more onboard flags for every run, e.g. '--match-bound 0'")
    ap.add_argument("--cpu", type=int, default=0)
    args = ap.parse_args()
    onboard = os.path.join(args.build, "firmware/onboard")
    if not os.access(onboard, os.X_OK):
        print(f"bench_sim_slam: no executable at {onboard}", file=sys.stderr)
        return 2
    pin = ["taskset", "-c", str(args.cpu)] if shutil.which("taskset") else []
    tmp = tempfile.mkdtemp(prefix="bench-sim-slam-")
    print(f"odometry noise {args.noise}, {args.particles} particles, up to {args.duration:.0f} s; extra flags: "
          f"'{args.extra}'\n")
    print("| world | seed | tour complete | absolute err. m mean / max | relations: trans. err. m | rot. err. deg | "
          "final pose err. m | wall recall | false occupied | updates | gated matches | implausible matches | "
          "allocations after init |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for world in args.worlds.split(","):
        for seed in args.seeds.split(","):
            out = os.path.join(tmp, f"{world}-{seed}")
            subprocess.run(pin + [onboard, "--hal", "sim", "--world", world, "--mode", "slam", "--particles",
                                  str(args.particles), "--seed", seed, "--duration", str(args.duration),
                                  "--odometry-noise", args.noise, "--no-progress", "--out", out] + args.extra.split(),
                           check=True, stdout=subprocess.DEVNULL)
            s = json.load(open(os.path.join(out, "summary.json")))
            errors, unmatched = absolute_errors(os.path.join(out, "trajectory.txt"), os.path.join(out, "truth.txt"))
            rel = os.path.join(out, "truth.relations")
            relations_from_reference(os.path.join(out, "truth.txt"), rel)
            r = score(args.build, os.path.join(out, "trajectory.txt"), rel)
            absolute = f"{sum(errors) / len(errors):.3f} / {max(errors):.3f}" if errors else "n/a"
            if unmatched:
                absolute += f" ({unmatched} poses without truth)"
            trans = f"{r['translational_m']['mean']:.3f}" if r else "n/a"
            rot = f"{r['rotational_deg']['mean']:.2f}" if r else "n/a"
            slam, m, g = s["slam"], s["map_score"], s["ground_truth"]
            print(f"| {world} | {seed} | {s['route']['complete']} | {absolute} | {trans} | {rot} | "
                  f"{g['final_position_error_m']:.3f} | {m['wall_recall']:.3f} | {m['false_occupied_ratio']:.4f} | "
                  f"{slam['updates']} | {slam['gated_matches']} | {slam['implausible_matches']} | "
                  f"{s['allocations_after_init']} |", flush=True)
    shutil.rmtree(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
