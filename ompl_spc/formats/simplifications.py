"""What ``ompl-spc simplify`` reads and writes.

In: a correction problem whose trajectory reaches its goal (``corrections``), or a plan
result (``problems.plan_result_json``) with the planning problem it solved (for its goal,
tolerance and scene).  Out: a simplification result, the keys of a correction result that
apply to it and what the simplification gained.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core import checks
from ..core.errors import InputError
from ..core.geometry import Scene
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from ..correction.result import Status
from .corrections import parse_correction_problem
from .problems import parse_planning_problem
from .states import parse_goal, state_json
from .systems import system_json
from .trajectories import check_limits, parse_trajectory, trajectory_json

PLAN_RESULT_KEYS = ("solved", "approximate", "exact", "planner")  # what marks a plan result


@dataclass
class SimplifyProblem:
    trajectory: Trajectory
    goal: Goal
    tolerance: float
    scene: Scene | None = None


def is_plan_result(obj) -> bool:
    return isinstance(obj, dict) and all(key in obj for key in PLAN_RESULT_KEYS)


def parse_simplify_problem(obj, planning_problem=None) -> SimplifyProblem:
    """A correction problem (its goal's base kept: the simplified path must end there too),
    or a plan result with ``planning_problem`` (its parsed JSON) for goal, tolerance and
    scene; ``InputError`` names the field."""
    checks.require_object(obj, "")
    if not is_plan_result(obj):
        problem = parse_correction_problem(obj)
        fixed = parse_goal(problem.trajectory.system, obj["goal"])
        goal = Goal(problem.goal.fibre, fixed.base, problem.goal.fixes_orientation)
        return SimplifyProblem(problem.trajectory, goal, problem.tolerance, problem.scene)
    if planning_problem is None:
        raise InputError("--problem", "needed for a plan result: the planning problem it "
                         "solved (goal, tolerance, scene)")
    parts = parse_planning_problem(planning_problem)
    if obj.get("trajectory") is None:
        raise InputError("trajectory", "null: the plan result has no path to simplify")
    parsed = parse_trajectory(obj["trajectory"], "trajectory")
    if system_json(parsed.system) != system_json(parts.system):  # a result names every param
        raise InputError("trajectory.system", "must be the planning problem's system and "
                         "params")
    trajectory = Trajectory.create(parts.system, parsed.start_fibre, parsed.start_base,
                                   parsed.controls, parsed.durations)
    check_limits(trajectory)
    fibre, base = parts.start
    start_gap = trajectory.start_fibre.distance(fibre)
    if max(float(start_gap[0]), float(start_gap[1])) > parts.tolerance or \
            float(abs(trajectory.start_base - base).max(initial=0.0)) > parts.tolerance:
        raise InputError("trajectory", "does not start at the planning problem's start "
                         "(is --problem the problem this plan solved?)")
    return SimplifyProblem(trajectory, parts.goal, parts.tolerance, parts.scene)


def simplify_result_json(result) -> dict:
    """A ``SimplifyResult``: a correction result's keys that apply (``status`` 0 when the
    simplified path is verified, 6 when the input or output failed its check), and
    ``objective``, ``cost_before``, ``cost_after``, ``gain``, ``gains``, ``shortcuts``,
    ``attempts``, ``stretch_steps``."""
    out = result.trajectory
    system = out.system
    errors = result.errors
    status = Status.REACHED if result.success else Status.NOT_VERIFIED
    return {"success": result.success, "status": int(status), "message": result.message,
            "trajectory": trajectory_json(out),
            "final_state": state_json(system, out.final_fibre, out.final_base),
            "position_error": None if errors is None else errors.position,
            "orientation_error": None if errors is None else errors.orientation,
            "time_s": result.time_s, "iterations": result.iterations,
            "objective": result.objective, "cost_before": result.cost_before,
            "cost_after": result.cost_after, "gain": result.gain,
            "gains": dict(result.gains), "shortcuts": result.shortcuts,
            "attempts": result.attempts, "stretch_steps": result.stretch_steps}
