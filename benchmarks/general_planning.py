"""RRT-Correct on systems of the general form (SPEC section 6): the unicycle and the car with
a trailer in a bug trap, a kink corridor, a parallel-parking bay and behind a wall (scenes
after dynobench's unicycle problems: a 0.5 x 0.25 m box robot, boxes as obstacles, goal
tolerance 0.02), each path re-verified by integrating its controls afresh (goal, control
and base limits, collisions).

    python benchmarks/general_planning.py [--planners rrt-correct-bi,rrt-correct]
        [--seeds 1] [--problems bugtrap,kink,...] [--systems unicycle,trailer]
        [--clock cpu|wall] [--scale 1]
    python benchmarks/general_planning.py --extensions 20 [--systems ...] [--distance 0.6]

Time limits: 60 s a run for the unicycle, 120 s for the trailer (``--scale`` multiplies
them), of this process's CPU time (``--clock cpu``, the default: the planner's own work,
which other processes on a busy machine do not eat) or of wall-clock time.  The trailer's
robot is two parts, the car's box and the trailer's (``TRAILER_ROBOT``), both checked
along the whole path; where the unicycle's goal would put the trailer into a wall (the bug
trap's, the bay's) its goal is moved forward (``TRAILER_GOALS``).

``--extensions N`` measures RRT-Correct's ExtendCorrect alone, in free space, N seeded
trials a system: a node at the end of two library paths from the origin, a position sample
``--distance`` m away within 90 degrees of its heading, the library path that ends nearest
it, and the whole path corrected towards it with RRT-Correct's options, without the
solver's fallback (all segments at once, ``SolverOptions.fallback``: what RRT-Correct
gives a position sample) and with it, in the same run: reached samples and CPU seconds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ompl_spc.bridge.general_extend import GeneralLibrary
from ompl_spc.bridge.planners import plan
from ompl_spc.bridge.problem import Problem
from ompl_spc.bridge.rrt_correct import GENERAL_PATHS, pose_distance
from ompl_spc.core.base_control import base_path_within
from ompl_spc.core.geometry import Scene, Shape
from ompl_spc.core.goal import Goal
from ompl_spc.core.lie import SE2
from ompl_spc.core.registry import system_from
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.correction import (
    CorrectionOptions,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    correct,
)

EXAMPLE_SYSTEMS = Path(__file__).resolve().parents[1] / "examples" / "custom_system"
sys.path.insert(0, str(EXAMPLE_SYSTEMS))
from vehicles import car_trailer  # noqa: E402 (the user-code example, SPEC section 6)

TOLERANCE = 0.02
ROBOT = Shape("box", size=np.array([0.5, 0.25]))
TRAILER_ROBOT = [ROBOT, Shape("box", size=np.array([0.4, 0.25]),  # the trailer's box,
                              offset=np.array([0.1, 0.0, 0.0]))]  # its axle 0.1 m behind its centre
TIME = {"unicycle": 60.0, "trailer": 120.0}


def _boxes(*specs):
    return [Shape("box", center=np.array(c, float), size=np.array(s, float)) for c, s in specs]


# name -> (bounds low, high, boxes, start pose, goal pose)
SCENES = {
    "bugtrap": ([0.0, 0.0], [6.0, 6.0],  # a U open to the left; start inside, goal outside
                _boxes(([4.5, 3.0], [0.2, 3.2]), ([3.0, 1.5], [3.2, 0.2]),
                       ([3.0, 4.5], [3.2, 0.2]), ([1.5, 4.05], [0.2, 1.1]),
                       ([1.5, 1.95], [0.2, 1.1])),
                [3.8, 3.0, 0.0], [5.2, 3.0, 0.0]),
    "kink": ([0.0, 0.0], [6.0, 6.0],  # a corridor that bends down and up again
             _boxes(([3.0, 5.2], [3.0, 1.6]), ([3.9, 4.0], [1.2, 0.8]),
                    ([2.1, 3.4], [1.2, 0.8]), ([3.0, 2.0], [3.0, 2.0])),
             [0.5, 4.0, 1.55], [5.5, 4.0, 1.55]),
    "parallelpark": ([0.0, -0.5], [3.0, 1.5],  # into the bay between two parked boxes
                     _boxes(([0.3, 0.2], [0.5, 0.25]), ([1.1, 0.2], [0.5, 0.25]),
                            ([2.7, 0.2], [0.5, 0.25])),
                     [0.7, 0.7, 0.0], [1.9, 0.2, 0.0]),
    "wall": ([0.0, 0.0], [6.0, 6.0],  # behind a wall, facing back
             _boxes(([3.0, 2.0], [0.3, 4.0])),
             [1.0, 1.0, 0.0], [5.0, 1.0, np.pi]),
}
TRAILER_GOALS = {"bugtrap": [5.45, 3.0, 0.0], "parallelpark": [2.0, 0.2, 0.0]}


def make_problem(system_name, scene_name):
    trailer = system_name == "trailer"
    system = car_trailer({}) if trailer else system_from("unicycle")
    low, high, obstacles, start, goal = SCENES[scene_name]
    if trailer:
        goal = TRAILER_GOALS.get(scene_name, goal)
    scene = Scene(low, high, TRAILER_ROBOT if trailer else ROBOT, obstacles,
                  frames=system.frames, rest_base=system.limits.rest())
    base = np.zeros(system.m)
    return Problem(system, scene, (SE2(np.array(start, float)), base),
                   Goal(SE2(np.array(goal, float)), base.copy()), TOLERANCE)


def verify(problem, trajectory):
    """(exact, position error, orientation error) of the controls integrated afresh."""
    fresh = Trajectory.create(problem.system, trajectory.start_fibre, trajectory.start_base,
                              trajectory.controls, trajectory.durations)
    errors = problem.goal.errors(fresh.final_fibre, fresh.final_base)
    low, high = problem.system.limits.control_bounds()
    within = bool(np.all(fresh.controls >= low - 1e-9) and np.all(fresh.controls <= high + 1e-9)
                  and base_path_within(fresh))
    exact = bool(errors.within(TOLERANCE) and within and problem.scene.trajectory_valid(fresh))
    return exact, errors.position, errors.orientation


def budget(clock, limit):
    """(wall-clock limit for OMPL, stop callable or None) of a ``limit`` s budget."""
    if clock == "wall":
        return limit, None
    began = time.process_time()
    return 20.0 * limit, lambda: time.process_time() - began > limit


def _extension_trial(system, library, rng):
    """(path extended by the library path nearest the sample, the sample) of one trial."""
    path = None
    for _ in range(2):
        fibre = SE2(np.zeros(3)) if path is None else path.final_fibre
        base = np.zeros(system.m) if path is None else path.final_base
        _, _, within = library.from_base(system, base)
        choice = rng.choice(np.flatnonzero(within))
        new = Trajectory.create(system, fibre, base, library.controls[choice],
                                library.durations[choice])
        path = new if path is None else path.then(new)
    return path


def extensions(args):
    """ExtendCorrect in free space, without and with the solver's fallback (the module)."""
    print(f"{'system':9} {'fallback':>8} {'reached':>8} {'cpu s':>7}")
    for system_name in args.systems.split(","):
        system = car_trailer({}) if system_name == "trailer" else system_from(system_name)
        library = GeneralLibrary.build(system, np.random.default_rng(5), GENERAL_PATHS * 24)
        trials = []
        rng = np.random.default_rng(0)
        for _ in range(args.extensions):
            path = _extension_trial(system, library, rng)
            angle = rng.uniform(-np.pi / 2, np.pi / 2)
            heading = np.real(path.final_fibre.matrix())[:2, :2] @ [np.cos(angle), np.sin(angle)]
            towards = np.ravel(path.final_fibre.features()[0]) + args.distance * heading
            sample = Goal(SE2(np.array([*towards, 0.0])), None, orientation=False)
            ends, _, within = library.from_base(system, path.final_base)
            distance = pose_distance(*path.final_fibre.compose(ends).features(), sample)
            choice = int(np.argmin(np.where(within, distance, np.inf)))
            trials.append((path.then(Trajectory.create(
                system, path.final_fibre, path.final_base, library.controls[choice],
                library.durations[choice])), sample))
        for fallback in (False, True):
            reached, began = 0, time.process_time()
            for seed, (extended, sample) in enumerate(trials):
                options = CorrectionOptions(
                    SolverOptions(progress=0.3, last_resort=False, fallback=fallback),
                    ObstacleOptions(alpha=0.5, restarts=0), SearchOptions(share=0.0), seed=seed)
                reached += correct(extended, sample, TOLERANCE, original=extended,
                                   options=options, max_iterations=150).success
            print(f"{system_name:9} {str(fallback):>8} {reached:4d}/{len(trials):<3d} "
                  f"{time.process_time() - began:7.2f}", flush=True)
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planners", default="rrt-correct-bi,rrt-correct")
    parser.add_argument("--systems", default="unicycle,trailer")
    parser.add_argument("--problems", default=",".join(SCENES))
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    parser.add_argument("--scale", type=float, default=1.0, help="factor on the time limits")
    parser.add_argument("--extensions", type=int, default=0,
                        help="trials of ExtendCorrect alone a system (free space)")
    parser.add_argument("--distance", type=float, default=0.6, help="m to the samples")
    args = parser.parse_args(argv)
    if args.extensions:
        return extensions(args)
    rows = []
    print(f"{'system':9} {'scene':13} {'planner':15} {'seed':>4} {'exact':>6} {'cpu s':>7} "
          f"{'wall s':>7} {'pos err':>9} {'ori err':>9} {'pieces':>6} {'dur s':>6}", flush=True)
    for planner in args.planners.split(","):
        for system_name in args.systems.split(","):
            for scene_name in args.problems.split(","):
                for seed in range(1, args.seeds + 1):
                    problem = make_problem(system_name, scene_name)
                    limit = TIME[system_name] * args.scale
                    wall_limit, stop = budget(args.clock, limit)
                    cpu, wall = time.process_time(), time.perf_counter()
                    result = plan(problem, planner, wall_limit, stop=stop, seed=seed)
                    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
                    elapsed = cpu if args.clock == "cpu" else wall
                    exact, ep, eo = (verify(problem, result.trajectory) if result.has_path
                                     else (False, np.inf, np.inf))
                    exact = exact and elapsed <= limit + 1.0
                    n = result.trajectory.n_pieces if result.has_path else 0
                    d = result.trajectory.duration if result.has_path else 0.0
                    rows.append((system_name, scene_name, planner, exact, elapsed))
                    print(f"{system_name:9} {scene_name:13} {planner:15} {seed:4d} "
                          f"{str(exact):>6} {cpu:7.1f} {wall:7.1f} {ep:9.2e} {eo:9.2e} {n:6d} "
                          f"{d:6.1f}", flush=True)
    print()
    for planner in args.planners.split(","):
        for system_name in args.systems.split(","):
            mine = [r for r in rows if r[0] == system_name and r[2] == planner]
            solved = sum(r[3] for r in mine)
            times = sorted(r[4] for r in mine if r[3])
            median = f"{times[len(times) // 2]:.1f} s" if times else "-"
            print(f"{planner:15} {system_name:9} exact {solved}/{len(mine)}, median time of "
                  f"the exact {median} ({args.clock})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
