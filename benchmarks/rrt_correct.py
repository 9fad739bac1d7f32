"""RRT-Correct's loop speed: ExtendCorrect calls per second, per system.

Two measurements, in this process:

- each system plans for a fixed time towards a goal enclosed by a closed ring of circles
  (so no run ends early), once with the default options and once in the paper's
  configuration (full-pose samples, goal attempts from the nearest node only); prints
  calls and nodes per second, the time split and the ratio of the two;
- ``--boxes``: the car and the second-order unicycle (the segway with dynobench's limits
  and 0.5 x 0.25 m box) among 10 and 25 random boxes (``generate.planning_problem``), 3
  seeds each, a work budget of ``--iterations`` tree iterations a run: ExtendCorrect calls
  per CPU second (the machine's load changes wall-clock rates several times over).  With
  ``--compare REV`` the same is measured, right before, on the source tree of git
  revision REV (``git archive`` into a temporary folder, run in a subprocess), and the
  ratio printed.

Exact rates on scenes are ``ompl-spc benchmark SUITE --planners rrt-correct``.

    python benchmarks/rrt_correct.py [--time 10] [--seed 1]
    python benchmarks/rrt_correct.py --boxes [--iterations 60] [--compare HEAD~3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from ompl import util as ou

import ompl_spc
from ompl_spc.app import generate

ROOT = Path(__file__).resolve().parents[1]
UNICYCLE_LIMITS = {"v": [-0.5, 0.5], "omega": [-0.5, 0.5], "a": [-0.25, 0.25],
                   "rho": [-0.25, 0.25]}  # dynobench's second-order unicycle


def unreachable(name, rng):
    """A suite-like problem whose goal is free but enclosed by a closed ring of circles."""
    if name == "needle":
        problem = generate.needle_problem(rng)
        goal = np.array(problem["goal"]["position"])
        for direction in np.vstack([np.eye(3), -np.eye(3)]):  # a closed shell of spheres
            problem["scene"]["obstacles"].append({"type": "sphere", "radius": 0.35,
                                                  "center": (goal + 0.45 * direction).tolist()})
        return problem
    problem = generate.planning_problem(rng, system=name)
    goal = problem["goal"]
    for angle in np.linspace(0.0, 2 * np.pi, 12, endpoint=False):  # overlapping: closed
        problem["scene"]["obstacles"].append(
            {"type": "circle", "radius": 0.3,
             "center": [goal["x"] + 0.9 * np.cos(angle), goal["y"] + 0.9 * np.sin(angle)]})
    return problem


def among_boxes(system, boxes, seed):
    """A Fig. 10-like problem among ``boxes`` random boxes; the unicycle with dynobench's
    limits and robot."""
    problem = generate.planning_problem(np.random.default_rng(seed), boxes=boxes,
                                        system="segway" if system == "unicycle" else system)
    if system == "unicycle":
        problem["params"] = {"limits": UNICYCLE_LIMITS}
        problem["scene"]["robot"]["size"] = [0.5, 0.25]
    return problem


def run(problem_json, seed, seconds, **options):
    ou.RNG.setSeed(seed)
    problem = ompl_spc.load_problem(problem_json)
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), **options)
    ss.setPlanner(planner)
    ss.setup()
    start = time.perf_counter()
    ss.solve(seconds)
    elapsed = time.perf_counter() - start
    return planner, elapsed


def box_rates(iterations, seeds=3):
    """{"system boxes": (calls, CPU s)} over ``seeds`` seeded runs of ``iterations``."""
    out = {}
    for system in ("car", "unicycle"):
        for boxes in (10, 25):
            calls = cpu = 0.0
            for seed in range(seeds):
                problem = ompl_spc.load_problem(among_boxes(system, boxes, seed))
                ss = problem.simple_setup()
                planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), seed=seed,
                                              max_iterations=iterations)
                ss.setPlanner(planner)
                ss.setup()
                began = time.process_time()
                ss.solve(3600.0)  # the work budget ends it
                cpu += time.process_time() - began
                calls += planner.corrections
            out[f"{system} {boxes}"] = (calls, cpu)
    return out


def boxes_report(args):
    rates = {"here": box_rates(args.iterations)}
    if args.compare:
        with tempfile.TemporaryDirectory() as folder:
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.compare],
                                     check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
            env = {**os.environ, "PYTHONPATH": folder}
            code = (f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); "
                    f"import rrt_correct as r; print(json.dumps(r.box_rates({args.iterations})))")
            done = subprocess.run([sys.executable, "-c", code], cwd=folder, env=env,
                                  check=True, capture_output=True, text=True)
            rates[args.compare] = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"{'system':9s} {'boxes':>5s} " + " ".join(f"{k[:14]:>14s}" for k in rates)
          + ("  ratio" if args.compare else "") + "   (ExtendCorrect calls per CPU s)")
    for key, (calls, cpu) in rates["here"].items():
        line = f"{key.split()[0]:9s} {key.split()[1]:>5s} "
        line += " ".join(f"{c / t:8.1f} ({int(c):3d})" for c, t in
                         (rates[k][key] for k in rates))
        if args.compare:
            old_calls, old_cpu = rates[args.compare][key]
            line += f"  {(calls / cpu) / (old_calls / old_cpu):5.2f}x"
        print(line)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--time", type=float, default=10.0, help="seconds per run")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--boxes", action="store_true",
                        help="calls per CPU second among 10 and 25 boxes")
    parser.add_argument("--iterations", type=int, default=60, help="with --boxes: per run")
    parser.add_argument("--compare", default=None,
                        help="with --boxes: a git revision measured the same way first")
    args = parser.parse_args()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    if args.boxes:
        boxes_report(args)
        return
    configurations = {"default": {}, "paper": {"position_samples": False,
                                               "goal_candidates": 1}}
    print(f"{'system':8s} {'options':8s} {'calls/s':>8s} {'nodes/s':>8s} {'exact/calls':>12s} "
          f"{'extend s':>9s} {'correct s':>10s}")
    for name in ("car", "segway", "needle"):
        problem = unreachable(name, np.random.default_rng(args.seed))
        rates = {}
        for label, options in configurations.items():
            planner, elapsed = run(problem, args.seed, args.time, **options)
            rates[label] = planner.corrections / elapsed
            print(f"{name:8s} {label:8s} {rates[label]:8.1f} {len(planner.nodes) / elapsed:8.1f} "
                  f"{planner.exact_connections:5d}/{planner.corrections:<6d} "
                  f"{planner.stage_times['extend']:9.2f} {planner.stage_times['correct']:10.2f}")
        ratio = rates["default"] / rates["paper"]
        print(f"{name:8s} default / paper calls per second: {ratio:.2f}x")


if __name__ == "__main__":
    main()
