"""Planning among meshes (issue 23's floors), every path re-verified by integrating its
controls afresh (goal at the problem's tolerance, control and base limits, collisions):

- ``maze``: OMPL.app-style, a kinematic car through a COLLADA maze with a robot mesh
  (``examples/meshes/maze_kinematic_car.cfg``), seeds 1-3, 60 s each, floor 2 of 3;
- ``bugtrap``: a dynamic car out of a COLLADA bug trap (``bugtrap_dynamic_car.cfg``),
  seeds 1-3, 120 s, floor 2 of 3;
- ``car``: the built-in car among mesh obstacles, a wall with a gap and random blocks
  (``examples/suites/meshes/{wall,blocks}-*-car.json``), 60 s, floor 3 of 4;
- ``needle``: the needle between mesh slabs with a hole (``tissue-*-needle.json``), 90 s,
  floor 2 of 3.

    python benchmarks/mesh_planning.py [--groups maze,bugtrap,car,needle] [--seeds 3 | 2,3]
        [--planner rrt-correct-bi] [--clock cpu|wall] [--scale 1]

A run's budget is its time limit (times ``--scale``) of this process's CPU time
(``--clock cpu``, the default: the planner's own work, which other processes on a busy
machine do not eat) or of wall-clock time.  Exit status 1 when a floor is not met.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ompl_spc.bridge.planners import DEFAULT_PLANNER, plan
from ompl_spc.bridge.problem import load_problem
from ompl_spc.core.base_control import base_path_within

sys.path.insert(0, str(Path(__file__).resolve().parent))
from general_planning import budget  # noqa: E402 (a run's CPU or wall-clock budget)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
MESHES, SUITE = EXAMPLES / "meshes", EXAMPLES / "suites" / "meshes"

# group -> (problem files, seeds per file (None: --seeds), time limit s, floor: exact runs
# of so many)
GROUPS = {
    "maze": ([MESHES / "maze_kinematic_car.cfg"], None, 60.0, (2, 3)),
    "bugtrap": ([MESHES / "bugtrap_dynamic_car.cfg"], None, 120.0, (2, 3)),
    "car": (sorted(SUITE.glob("wall-*-car.json")) + sorted(SUITE.glob("blocks-*-car.json")),
            1, 60.0, (3, 4)),
    "needle": (sorted(SUITE.glob("tissue-*-needle.json")), 1, 90.0, (2, 3)),
}


def verified(problem, trajectory) -> bool:
    """The controls integrated afresh reach the goal collision free, within every limit."""
    fresh = trajectory.reintegrated()
    low, high = problem.system.limits.control_bounds()
    within = bool(np.all(fresh.controls >= low - 1e-9) and np.all(fresh.controls <= high + 1e-9)
                  and np.all(fresh.durations >= 0) and base_path_within(fresh))
    return within and problem.check(fresh).exact


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--groups", default=",".join(GROUPS))
    parser.add_argument("--seeds", default="3", help="seeds of the .cfg problems: N (1 to N) "
                        "or a list (2,3)")
    parser.add_argument("--planner", default=DEFAULT_PLANNER)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    parser.add_argument("--scale", type=float, default=1.0, help="factor on the time limits")
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",") if s] if "," in args.seeds \
        else list(range(1, int(args.seeds) + 1))
    failed = []
    print(f"{'group':8} {'problem':22} {'seed':>4} {'exact':>6} {'cpu s':>7} {'wall s':>7} "
          f"{'pieces':>6}", flush=True)
    for group in args.groups.split(","):
        files, per_file, limit, (floor, of) = GROUPS[group]
        limit *= args.scale
        exact_runs = runs = 0
        for file in files:
            for seed in (range(1, per_file + 1) if per_file else seeds):
                problem = load_problem(file)
                wall_limit, stop = budget(args.clock, limit)
                cpu, wall = time.process_time(), time.perf_counter()
                result = plan(problem, args.planner, wall_limit, stop=stop, seed=seed)
                cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
                spent = cpu if args.clock == "cpu" else wall
                exact = bool(result.has_path and spent <= limit + 1.0
                             and verified(problem, result.trajectory))
                runs, exact_runs = runs + 1, exact_runs + exact
                pieces = result.trajectory.n_pieces if result.has_path else 0
                print(f"{group:8} {file.stem:22} {seed:4d} {str(exact):>6} {cpu:7.1f} "
                      f"{wall:7.1f} {pieces:6d}", flush=True)
        met = exact_runs * of >= floor * runs
        print(f"{group}: exact {exact_runs}/{runs} within {limit:g} s ({args.clock}), floor "
              f"{floor} of {of}: {'met' if met else 'NOT met'}", flush=True)
        if not met:
            failed.append(group)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
