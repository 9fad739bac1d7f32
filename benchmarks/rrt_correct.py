"""RRT-Correct's loop speed: ExtendCorrect calls per second, per system.

Each system plans for a fixed time towards a goal inside an obstacle (so no run ends
early), once with the default options and once in the paper's configuration (full-pose
samples, goal attempts from the nearest node only), in this process; prints calls and
nodes per second, the time split and the ratio of the two.  Exact rates on scenes are
``ompl-spc benchmark SUITE --planners rrt-correct``.

    python benchmarks/rrt_correct.py [--time 10] [--seed 1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from ompl import util as ou

import ompl_spc
from ompl_spc.app import generate


def unreachable(name, rng):
    """A suite-like problem whose goal lies inside an obstacle."""
    if name == "needle":
        problem = generate.needle_problem(rng)
        problem["scene"]["obstacles"].append({"type": "sphere", "radius": 0.3,
                                              "center": problem["goal"]["position"]})
    else:
        problem = generate.planning_problem(rng, system=name)
        goal = problem["goal"]
        problem["scene"]["obstacles"].append({"type": "circle", "radius": 0.5,
                                              "center": [goal["x"], goal["y"]]})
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


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--time", type=float, default=10.0, help="seconds per run")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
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
