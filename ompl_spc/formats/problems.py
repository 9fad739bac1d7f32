"""Planning (and tracking) problems ``{"system", "params", "scene", "start", "goal",
"tolerance", "plan", "disturbance"}``, and plan results."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import checks
from ..core.errors import InputError
from ..core.geometry import Scene
from ..core.goal import Goal
from ..core.simulation import Disturbance
from ..core.system import SymmetricSystem
from ..core.trajectory import Trajectory
from ..correction.cost import Objective
from .corrections import ANNOTATIONS
from .scenes import parse_scene
from .states import check_free, check_state, errors_json, parse_goal, parse_state, state_json
from .systems import parse_system
from .tracking import parse_disturbance
from .trajectories import check_limits, parse_trajectory, trajectory_json

DEFAULT_TOLERANCE = 0.01
FIELDS = ("system", "params", "scene", "start", "goal", "tolerance", "plan", "disturbance",
          *ANNOTATIONS)


@dataclass
class PlanningProblem:
    """The parts of a planning problem, checked (``bridge.problem.Problem`` is made of
    them)."""

    system: SymmetricSystem
    scene: Scene | None
    start: tuple  # (fibre element, base array)
    goal: Goal
    tolerance: float
    plan: Trajectory | None
    disturbance: Disturbance


def parse_planning_problem(obj) -> PlanningProblem:
    """A planning (or tracking) problem from its parsed JSON (an object).

    ``start`` needs every base variable; a goal may leave out its orientation and its base
    (free: a point goal); ``tolerance`` defaults to 0.01; ``scene`` is optional.  Bad input
    raises ``InputError`` naming the field, a start or goal in collision too
    (``states.check_free``).
    """
    checks.require_object(obj, "")
    checks.reject_unknown(obj, FIELDS, "")
    system = parse_system(obj)
    scene = parse_scene(obj["scene"], system) if obj.get("scene") is not None else None
    for key in ("start", "goal"):
        if key not in obj:
            raise InputError(key, "missing")
    start = parse_state(system, obj["start"], "start")
    goal = parse_goal(system, obj["goal"])
    check_state(system, scene, start[0], start[1], "start")
    check_state(system, scene, goal.fibre, goal.base, "goal")
    check_free(scene, start[0], "start", base=start[1])
    check_free(scene, goal.fibre, "goal", goal.fixes_orientation, goal.base)
    tolerance = checks.number(obj, "tolerance", "", default=DEFAULT_TOLERANCE, positive=True)
    plan = None
    if obj.get("plan") is not None:
        plan = parse_trajectory(obj["plan"], "plan")
        if plan.system is not system:
            raise InputError("plan.system", "must match the problem's system and params")
        check_limits(plan, "plan")
        gap = float(np.linalg.norm(np.real(plan.start_fibre.translation)
                                   - np.real(start[0].translation)))
        if gap > tolerance or np.any(np.abs(plan.start_base - start[1]) > tolerance):
            raise InputError("plan.start", f"must be the problem's start (within the "
                             f"tolerance {tolerance}); it is {gap:.3g} m away")
    disturbance = parse_disturbance(obj.get("disturbance", {}), system)
    return PlanningProblem(system, scene, start, goal, tolerance, plan, disturbance)


def plan_result_json(result) -> dict:
    """A ``PlanResult``: ``solved`` and ``approximate`` are OMPL's; ``exact`` and
    ``collision_free`` are ours, from re-integrating the path."""
    out = {"solved": result.solved, "approximate": result.approximate, "exact": result.exact,
           "planner": result.planner, "time_s": result.time_s, "objective": result.objective}
    if result.objective is not None:  # the anytime search: cost against time
        out["improvements"] = [{"time_s": t, "cost": cost} for t, cost in result.improvements]
    if result.trajectory is None:
        return {**out, "collision_free": None, "trajectory": None, "final_state": None,
                "goal_error": None, "goal_errors": None, "path_duration": None,
                "path_length": None}
    trajectory, check = result.trajectory, result.check
    system = trajectory.system
    return {**out, "collision_free": check.collision_free,
            "trajectory": trajectory_json(trajectory),
            "final_state": state_json(system, trajectory.final_fibre, trajectory.final_base),
            "goal_error": check.errors.worst, "goal_errors": errors_json(system, check.errors),
            **path_costs(trajectory)}


def path_costs(trajectory) -> dict:
    """``path_duration`` (s) and ``path_length`` (m the body origin travels; null without
    a position) of a path."""
    length = Objective("length").cost(trajectory) if trajectory.system.position_dim else None
    return {"path_duration": trajectory.duration, "path_length": length}
