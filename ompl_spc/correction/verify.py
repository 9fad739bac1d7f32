"""Independent checks of a correction's output before it is called a success.

The output is integrated afresh (new sub-step counts, no cached pieces) and checked: same
start, controls within the limits, the input's base-space path kept as a curve (eq. 7),
collision free when there is a scene, and the goal reached at the tolerance.  A
simplified path (``verify_path``) may leave the base curve: it is checked the same way
but for that, with its base within the limits instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.goal import Goal, GoalErrors
from ..core.trajectory import Trajectory

CONTROL_SLACK = 1e-9  # controls may sit this far outside their limits (rounding)
START_SLACK = 1e-9


@dataclass(frozen=True)
class Verification:
    errors: GoalErrors
    reached: bool  # the goal, at the tolerance
    problem: str  # why the output is not admissible ("" when it is)

    @property
    def ok(self) -> bool:
        return self.reached and not self.problem

    @property
    def reason(self) -> str:
        if self.problem:
            return self.problem
        return "" if self.reached else f"misses the goal ({describe(self.errors)})"


def describe(errors: GoalErrors) -> str:
    parts = [f"position {errors.position:.3g}"]
    if errors.orientation is not None:
        parts.append(f"orientation {errors.orientation:.3g}")
    base = [f"{e:.3g}" for e in errors.base if e is not None]
    if base:
        parts.append(f"base {', '.join(base)}")
    return ", ".join(parts)


def verify(source: Trajectory, output: Trajectory, goal: Goal, tolerance, scene=None
           ) -> Verification:
    fresh = output.reintegrated()
    errors = goal.errors(fresh.final_fibre, fresh.final_base if goal.fixes_base else None)
    return Verification(errors, errors.within(tolerance), _problem(source, fresh, scene))


def verify_path(source: Trajectory, output: Trajectory, goal: Goal, tolerance, scene=None
                ) -> Verification:
    """``verify`` for a path that need not keep ``source``'s base curve (a simplified one):
    its base must stay within the limits instead, and a goal that fixes the base is
    measured there too."""
    fresh = output.reintegrated()
    errors = goal.errors(fresh.final_fibre, fresh.final_base if goal.fixes_base else None)
    return Verification(errors, errors.within(tolerance),
                        _problem(source, fresh, scene, same_curve=False))


def _problem(source: Trajectory, fresh: Trajectory, scene, same_curve=True) -> str:
    low, high = fresh.system.limits.control_bounds()
    if np.any(fresh.controls < low - CONTROL_SLACK) or np.any(fresh.controls > high
                                                               + CONTROL_SLACK):
        return "controls leave the limits"
    if np.any(fresh.durations < 0):
        return "negative duration"
    if np.max(np.abs(fresh.start_fibre.matrix() - source.start_fibre.matrix())) > START_SLACK:
        return "start state changed"
    general = fresh.system.general  # windows change the base inside them (the goal checks
    if same_curve and not general and not same_base_curve(source, fresh):  # their ends)
        return "base-space path changed"
    if (not same_curve or general) and not _base_within_limits(source, fresh):
        return "start base changed or base leaves the limits"
    if scene is not None and not scene.trajectory_valid(fresh):
        return "the corrected path collides"
    return ""


def _base_within_limits(source: Trajectory, fresh: Trajectory) -> bool:
    """The same start base, and the base within its limits along the path (at every knot in
    the paper's form: between knots it is a straight line, so within them too)."""
    low, high = fresh.system.limits.base_bounds()
    knots = fresh.base_checkpoints()[0]
    return bool(np.all(np.abs(knots[0] - source.start_base) <= START_SLACK)
                and np.all(knots >= low - CONTROL_SLACK) and np.all(knots <= high + CONTROL_SLACK))


def same_base_curve(original: Trajectory, output: Trajectory, tol=1e-7) -> bool:
    """True if ``output`` traces the base-space polyline of ``original`` in order (eq. 7)."""
    zin, zout = original.base_knots, output.base_knots
    if zin.shape == zout.shape and np.max(np.abs(zin - zout), initial=0.0) <= tol / (
            2 * len(zin) + 1):  # knot by knot the same polyline (a stretch's usual output):
        return True  # so close that the arclength comparison below would accept it too

    def arclength(traj):
        knots = traj.base_knots
        return knots, np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0),
                                                                       axis=1))])

    zin, sin = arclength(original)
    zout, sout = arclength(output)
    if abs(sin[-1] - sout[-1]) > tol * max(1.0, sin[-1]) or np.any(np.abs(zin[0] - zout[0]) > tol):
        return False

    def at(knots, s, query):
        return np.stack([np.interp(query, s, knots[:, k]) for k in range(knots.shape[1])], -1)

    return bool(np.all(np.abs(at(zin, sin, sout) - zout) <= tol)
                and np.all(np.abs(at(zout, sout, sin) - zin) <= tol))
