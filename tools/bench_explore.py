#!/usr/bin/env python3
"""Exploration benchmark (issue 5): every strategy on the built-in worlds, several seeds.

For each world, strategy and seed, runs
  onboard --hal sim --world W --mode explore --strategy S --seed N [--explore-pose truth]
and reads summary.json's `explore`, `ground_truth` and `map_score` objects. Prints Markdown
tables: one row per (world, strategy) with the median over seeds and the worst seed where it
matters (explored percentage, termination), plus the ratios the issue asks for (IG_CL against CL
in path length, IG_CL against IG in integrated scans), computed per seed and given as medians.

  tools/bench_explore.py --build build [--worlds office,corridor,hall] [--strategies cl,ig,ig_win,ig_cl,count]
                         [--seeds 1,2,3] [--pose truth|slam] [--particles 30] [--jobs 2] [--extra '--alpha 0.2']
  tools/bench_explore.py --build build --decision-world       # decision time on a 40 m x 40 m world
  tools/bench_explore.py --build build --runs-json runs.json  # also every run's figures, as JSON

"explored %" is measured on the run's map (with SLAM the best particle's), "coverage map explored %"
on the explorer's coverage map (see docs/benchmarks/explore.md).
"""
import argparse
import concurrent.futures
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def run_one(build, world, strategy, seed, pose, particles, extra):
    out = tempfile.mkdtemp(prefix=f"bench-explore-{os.path.basename(world)}-{strategy}-{seed}-")
    cmd = [os.path.join(build, "firmware/onboard"), "--hal", "sim", "--world", world, "--mode", "explore",
           "--strategy", strategy, "--seed", str(seed), "--explore-pose", pose, "--particles", str(particles),
           "--no-progress", "--out", out] + extra
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    shutil.rmtree(out, ignore_errors=True)
    e = s["explore"]
    return {
        "world": world, "strategy": strategy, "seed": seed,
        "end": s["end_reason"], "termination": e["termination"],
        "path": e["path_length_m"], "scans": s["scans"]["received"],
        # --measure viewpoints: the measurements the strategy paid for (absent before it existed).
        "measurements": e.get("measurements", 0), "coverage_scans": e.get("coverage_scans", 0),
        "explored": e["mapped_percent"], "explored_cov": e["mapped_percent_coverage_map"],
        "high_entropy": e["cells_above_entropy_threshold"], "settled": e["settled_frontier_cells"],
        "sim_s": s["simulated_seconds"], "dec_med": e["decision_median_ms"], "dec_max": e["decision_max_ms"],
        "decisions": e["decisions"], "collisions": s["faults"]["collisions"],
        "wall_recall": s["map_score"]["wall_recall"], "false_occ": s["map_score"]["false_occupied_ratio"],
        "pose_err": s["ground_truth"]["final_position_error_m"], "allocs": s["allocations_after_init"],
        "wall_s": s["wall_seconds"],
        "control_overruns": next(t["overruns"] for t in s["tasks"] if t["name"] == "control"),
        "blocked_replans": e["blocked_replans"], "blacklisted": e["blacklisted"],
        "collision_check_stops": s["faults"]["collision_check_stops"],
        # Absent from summaries before the escape recovery (core/control/escape.hpp).
        "escapes": e.get("escapes", 0), "escapes_succeeded": e.get("escapes_succeeded", 0),
        "escapes_failed": e.get("escapes_failed", 0), "escapes_refused": e.get("escapes_refused", 0),
    }


def med(rows, key):
    return statistics.median(r[key] for r in rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--worlds", default="office,corridor,hall")
    ap.add_argument("--strategies", default="cl,ig,ig_win,ig_cl,count")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--pose", default="truth", choices=["truth", "slam"])
    ap.add_argument("--particles", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--extra", default="", help="more onboard flags for every run, e.g. '--alpha 0.2'")
    ap.add_argument("--runs-json", default="",
                    help="also write every run's figures (one object per world, strategy and seed) to this file")
    ap.add_argument("--decision-world", action="store_true",
                    help="write a 40 m x 40 m world of rooms and time IG_CL's decisions on it")
    a = ap.parse_args()

    if a.decision_world:
        return decision_world(a)

    worlds = a.worlds.split(",")
    strategies = a.strategies.split(",")
    seeds = [int(s) for s in a.seeds.split(",")]
    jobs = [(w, st, sd) for w in worlds for st in strategies for sd in seeds]
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = [pool.submit(run_one, a.build, w, st, sd, a.pose, a.particles, a.extra.split())
                   for (w, st, sd) in jobs]
        for f in futures:
            rows.append(f.result())
            if a.runs_json:  # rewritten after every run, so a long benchmark shows its progress
                with open(a.runs_json, "w") as out:
                    json.dump(rows, out, indent=1)

    print(f"pose: {a.pose}" + (f", {a.particles} particles" if a.pose == "slam" else "") +
          (f"; extra flags: {a.extra}" if a.extra else "") +
          f"; seeds {a.seeds}; medians over seeds, worst seed in brackets\n")
    viewpoints = any(r["measurements"] > 0 for r in rows)
    counted = "measurements" if viewpoints else "scans"
    print("| world | strategy | ended on its own | termination | path m | "
          + ("measurements" if viewpoints else "integrated scans") + " | explored % (worst) |"
          " coverage map explored % (worst) | cells above entropy threshold | settled frontier cells |"
          " simulated s | decision median ms | decision max ms | collisions |"
          " wall recall | false occupied | final pose error m | allocations |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for w in worlds:
        for st in strategies:
            rs = [r for r in rows if r["world"] == w and r["strategy"] == st]
            ended = sum(1 for r in rs if r["end"] == "exploration_done")
            terms = ",".join(sorted({r["termination"] for r in rs}))
            print(f"| {w} | {st} | {ended}/{len(rs)} | {terms} | {med(rs, 'path'):.1f} | {med(rs, counted):.0f} |"
                  f" {med(rs, 'explored'):.2f} ({min(r['explored'] for r in rs):.2f}) |"
                  f" {med(rs, 'explored_cov'):.2f} ({min(r['explored_cov'] for r in rs):.2f}) | {med(rs, 'high_entropy'):.0f} |"
                  f" {med(rs, 'settled'):.0f} |"
                  f" {med(rs, 'sim_s'):.0f} | {med(rs, 'dec_med'):.1f} | {max(r['dec_max'] for r in rs):.1f} |"
                  f" {sum(r['collisions'] for r in rs)} | {med(rs, 'wall_recall'):.3f} | {med(rs, 'false_occ'):.4f} |"
                  f" {med(rs, 'pose_err'):.3f} | {max(r['allocs'] for r in rs)} |")

    def ratio(w, num, den, key):
        out = []
        for sd in seeds:
            n = [r for r in rows if r["world"] == w and r["strategy"] == num and r["seed"] == sd]
            d = [r for r in rows if r["world"] == w and r["strategy"] == den and r["seed"] == sd]
            if n and d and d[0][key] > 0:
                out.append(n[0][key] / d[0][key])
        return statistics.median(out) if out else float("nan")

    if {"cl", "ig", "ig_cl"} <= set(strategies):
        print(f"\n| world | IG_CL path / CL path (goal <= 1.1) | IG_CL {counted} / IG {counted} (goal <= 1.1) |")
        print("|---|---|---|")
        for w in worlds:
            print(f"| {w} | {ratio(w, 'ig_cl', 'cl', 'path'):.2f} | {ratio(w, 'ig_cl', 'ig', counted):.2f} |")
    if {"count", "ig_cl"} <= set(strategies):
        print("\n| world | cells above the entropy threshold: count (n = 1) | IG_CL |")
        print("|---|---|---|")
        for w in worlds:
            c = [r for r in rows if r["world"] == w and r["strategy"] == "count"]
            i = [r for r in rows if r["world"] == w and r["strategy"] == "ig_cl"]
            print(f"| {w} | {med(c, 'high_entropy'):.0f} | {med(i, 'high_entropy'):.0f} |")
    return 0


def decision_world(a):
    """A 40 m x 40 m building (800 x 800 cells at 5 cm): a 5 x 5 grid of 8 m rooms with doors."""
    d = tempfile.mkdtemp(prefix="bench-explore-40m-")
    n = 800
    wall = [[False] * n for _ in range(n)]
    for y in range(n):
        for x in range(n):
            border = x < 4 or y < 4 or x >= n - 4 or y >= n - 4
            grid = (x % 160) < 4 or (y % 160) < 4
            door_x = 60 <= (y % 160) < 100  # doors in the vertical walls
            door_y = 60 <= (x % 160) < 100  # and in the horizontal ones
            if border or (grid and not ((x % 160) < 4 and door_x) and not ((y % 160) < 4 and door_y)):
                wall[y][x] = True
    with open(os.path.join(d, "world.pgm"), "wb") as f:
        f.write(f"P5\n{n} {n}\n255\n".encode())
        for row in reversed(wall):
            f.write(bytes(0 if v else 254 for v in row))
    with open(os.path.join(d, "world.yaml"), "w") as f:
        f.write("image: world.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nstart: [4.0, 4.0, 0.0]\n")
    world = os.path.join(d, "world.yaml")
    if a.extra:
        print(f"extra flags: {a.extra}\n")
    print("| world | strategy | seed | decisions | decision median ms | decision max ms | explored % | termination |"
          " control task overruns | simulated s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for st in ("ig_cl", "cl"):
        r = run_one(a.build, world, st, 1, "truth", a.particles, ["--duration", "3600"] + a.extra.split())
        print(f"| 40 m x 40 m, 5 x 5 rooms | {st} | 1 | {r['decisions']} | {r['dec_med']:.1f} | {r['dec_max']:.1f} |"
              f" {r['explored']:.2f} | {r['termination']} | {r['control_overruns']} | {r['sim_s']:.0f} |")
    shutil.rmtree(d, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
