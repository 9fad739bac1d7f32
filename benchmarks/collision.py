"""Whole-path collision checks (``Scene.first_collision`` and ``trajectory_valid``): the
compiled narrow phase (numba) against the NumPy closed forms, in one process.

Random paths of the built-in segway (dynobench's second-order unicycle limits and 0.5 x
0.25 m box) from free states of the dynobench scenes and of car scenes among 10 and 25
random boxes (``generate.planning_problem``): each path is checked by both narrow phases,
their answers compared (they must agree to 1e-9 s), and per scene the checks per CPU
second and the ratio printed.

    python benchmarks/collision.py [--paths 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import ompl_spc
from ompl_spc.app import generate
from ompl_spc.core.geometry import closed_form
from ompl_spc.core.trajectory import Trajectory

SUITE = Path(__file__).resolve().parents[1] / "examples" / "suites" / "dynobench"


def scenes(seed):
    """(name, problem) pairs: the dynobench scenes, then car scenes among boxes."""
    out = [(p.stem, ompl_spc.load_problem(p)) for p in sorted(SUITE.glob("*.json"))]
    for boxes in (10, 25):
        problem = generate.planning_problem(np.random.default_rng(seed), boxes=boxes)
        out.append((f"car-{boxes}-boxes", ompl_spc.load_problem(problem)))
    return out


def random_paths(problem, count, rng):
    """``count`` paths of 2-12 random pieces from free random states of the scene."""
    system, scene = problem.system, problem.scene
    low_u, high_u = system.limits.control_bounds()
    low_z, high_z = system.limits.base_bounds()
    paths = []
    while len(paths) < count:
        fibre = system.group.random(rng, scene.bounds_low, scene.bounds_high)
        if not scene.valid(fibre):
            continue
        pieces = int(rng.integers(2, 13))
        paths.append(Trajectory.create(system, fibre, rng.uniform(low_z, high_z) * 0.5,
                                       rng.uniform(low_u, high_u, (pieces, system.k)),
                                       rng.uniform(0.3, 1.5, pieces)))
    return paths


def timed(scene, paths, earliest):
    began = time.process_time()
    answers = [scene.first_collision(p) if earliest else scene.trajectory_valid(p)
               for p in paths]
    return answers, time.process_time() - began


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--paths", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if not closed_form.compiled_available():
        raise SystemExit("numba is missing: nothing to compare")
    print(f"{'scene':16s} {'query':16s} {'numpy /s':>9s} {'numba /s':>9s} {'ratio':>6s} "
          f"{'collide':>8s}")
    for name, problem in scenes(args.seed):
        paths = random_paths(problem, args.paths, np.random.default_rng(args.seed))
        for earliest, label in ((True, "first_collision"), (False, "trajectory_valid")):
            results = {}
            for compiled in (False, True):
                closed_form.use_compiled(compiled)
                timed(problem.scene, paths[:5], earliest)  # compiled once, caches warm
                results[compiled] = timed(problem.scene, paths, earliest)
            (slow, t_slow), (fast, t_fast) = results[False], results[True]
            agree = all((a is None and b is None) or (a is not None and b is not None
                                                      and abs(a - b) <= 1e-9)
                        if earliest else a == b for a, b in zip(slow, fast))
            if not agree:
                raise SystemExit(f"{name} {label}: the narrow phases disagree")
            hits = sum((a is not None) if earliest else (not a) for a in slow)
            print(f"{name:16s} {label:16s} {len(paths) / t_slow:9.1f} "
                  f"{len(paths) / t_fast:9.1f} {t_slow / t_fast:5.2f}x {hits:4d}/{len(paths)}",
                  flush=True)
    closed_form.use_compiled(True)


if __name__ == "__main__":
    main()
