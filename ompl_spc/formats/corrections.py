"""Correction problems ``{"trajectory", "goal", "tolerance", "scene", "original"}`` and
correction results."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import checks
from ..core.errors import InputError
from ..core.geometry import Scene
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from .records import one_record
from .scenes import parse_scene
from .states import parse_goal, state_json
from .trajectories import check_limits, parse_trajectory, trajectory_json

MIN_TOLERANCE = 1e-9  # below this an answer would only agree with our own integrator
DEFAULT_TOLERANCE = 1e-3
ANNOTATIONS = ("id", "name", "comment")  # free fields of a problem record; "id" is echoed
FIELDS = ("trajectory", "goal", "tolerance", "scene", "original", *ANNOTATIONS)


@dataclass
class CorrectionProblem:
    """A parsed correction problem (formats: correction problem)."""

    trajectory: Trajectory
    goal: Goal
    tolerance: float
    scene: Scene | None = None
    original: Trajectory | None = None


def load_correction_problem(source) -> CorrectionProblem:
    """A correction problem from a JSON file path or a dict (``InputError`` names the
    field)."""
    return parse_correction_problem(one_record(source))


def parse_correction_problem(obj) -> CorrectionProblem:
    checks.require_object(obj, "")
    checks.reject_unknown(obj, FIELDS, "")
    if "trajectory" not in obj:
        raise InputError("trajectory", "missing")
    trajectory = parse_trajectory(obj["trajectory"], "trajectory")
    check_limits(trajectory)
    system = trajectory.system
    if "goal" not in obj:
        raise InputError("goal", "missing")
    goal = parse_goal(system, obj["goal"])
    tolerance = checks.number(obj, "tolerance", "", default=DEFAULT_TOLERANCE)
    if not tolerance >= MIN_TOLERANCE:
        raise InputError("tolerance", f"must be at least {MIN_TOLERANCE} (the integration's "
                         f"accuracy), got {tolerance!r}")
    if goal.fixes_base:
        final = trajectory.final_base
        slack = max(tolerance, 1e-6)
        for k, name in enumerate(system.base):
            if not np.isnan(goal.base[k]) and abs(goal.base[k] - final[k]) > slack:
                raise InputError(f"goal.{name}", f"{goal.base[k]} differs from the trajectory's "
                                 f"final {name} {final[k]:.9g}: symmetry correction keeps the "
                                 "base state (plan the base first)")
        goal = Goal(goal.fibre, None, goal.fixes_orientation)  # kept exactly by SPC
    original = None
    if obj.get("original") is not None:
        original = parse_trajectory(obj["original"], "original")
        if original.system is not system:
            raise InputError("original.system", "must match trajectory's system and params")
    scene = parse_scene(obj["scene"], system) if obj.get("scene") is not None else None
    return CorrectionProblem(trajectory, goal, tolerance, scene, original)


def correction_result_json(result) -> dict:
    """A ``CorrectionResult``; orientation_error is null for a point goal."""
    out = result.trajectory
    system = out.system
    return {"success": result.success, "status": int(result.status),
            "message": result.message, "trajectory": trajectory_json(out),
            "final_state": state_json(system, out.final_fibre, out.final_base),
            "position_error": result.errors.position,
            "orientation_error": result.errors.orientation, "time_s": result.time_s,
            "passes": result.passes, "iterations": result.iterations, "stage": result.stage,
            "stretched": [{"piece": s.piece, "source": s.source, "factor": s.factor}
                          for s in result.stretched]}
