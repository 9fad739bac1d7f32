"""Planning a problem with RRT-Correct or an OMPL control planner (``ompl-spc plan``).

Results are verified independently of the planner: the returned controls are
re-integrated and checked against the goal (fibre and base) and the scene.  OMPL's own
``PathControl.check()`` re-propagates in whole steps and so rejects stretched paths.
"""

from __future__ import annotations

import time

import numpy as np
from ompl import control as oc

from .corrector import PlannerThenSPC
from .errors import InputError
from .io import trajectory_json
from .ompl_adapters import path_to_trajectory
from .planner import RRTCorrect
from .spc import GoalError
from .trajectory import Trajectory

PLANNERS = {
    "rrt-correct": RRTCorrect,
    "rrt": oc.RRT,
    "kpiece": oc.KPIECE1,
    "est": oc.EST,
    "rrt+spc": lambda si: PlannerThenSPC(si, oc.RRT),
    "kpiece+spc": lambda si: PlannerThenSPC(si, oc.KPIECE1),
    "est+spc": lambda si: PlannerThenSPC(si, oc.EST),
}
UNUSABLE = {"sst": "oc.SST has no constructor in the ompl 2.0.1 Python bindings",
            "pdst": "oc.PDST has no constructor in the ompl 2.0.1 Python bindings"}


def make_planner(name, si):
    if name in UNUSABLE:
        raise InputError("--planner", f"{name}: {UNUSABLE[name]}")
    if name not in PLANNERS:
        raise InputError("--planner", f"unknown planner {name!r}; expected one of "
                         f"{', '.join(PLANNERS)}")
    return PLANNERS[name](si)


def goal_errors(problem, trajectory: Trajectory):
    """(position, orientation, |dv|, |domega|) of a trajectory's end against the goal."""
    fresh = Trajectory.create(trajectory.system, trajectory.start_fibre, trajectory.start_base,
                              trajectory.controls, trajectory.durations)
    goal_fibre, goal_base = problem.goal
    error = GoalError(problem.system.group, goal_fibre)
    pos, ori = error.errors(error.residual(fresh.final_fibre.matrix()))
    dv, dw = np.abs(fresh.final_base - goal_base)
    return pos, ori, float(dv), float(dw)


def plan(problem, planner_name="rrt-correct", time_limit=10.0):
    """Solve ``problem`` (from ``load_problem``); returns (result dict, planner)."""
    ss = problem.simple_setup()
    planner = make_planner(planner_name, ss.getSpaceInformation())
    ss.setPlanner(planner)
    start = time.perf_counter()
    solved = bool(ss.solve(float(time_limit)))
    elapsed = time.perf_counter() - start
    result = {"solved": solved, "exact": False, "planner": planner_name, "time_s": elapsed}
    if not solved:
        result.update(trajectory=None, final_state=None, goal_error=None)
        return result, planner
    trajectory = path_to_trajectory(problem.system, ss.getSolutionPath())
    errors = goal_errors(problem, trajectory)
    valid = problem.scene is None or problem.scene.trajectory_valid(trajectory)
    result.update(
        exact=bool(max(errors) <= problem.tolerance and valid),
        collision_free=bool(valid),
        trajectory=trajectory_json(trajectory),
        final_state=problem.system.state_json(trajectory.final_fibre, trajectory.final_base),
        goal_error=float(max(errors)),
        goal_errors={"position": errors[0], "orientation": errors[1], "v": errors[2],
                     "omega": errors[3]})
    return result, planner
