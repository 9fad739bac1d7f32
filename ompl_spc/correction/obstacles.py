"""Symmetry Path Correction with obstacles (paper section 5, Algorithm 2).

The current plan v (from the robot's state) is corrected towards the goal in parts: at
the first collision it is split into v1 and v2; v1 is corrected (Algorithm 1) towards an
intermediate goal pulled from the colliding state back towards the corresponding state
of the original, collision-free plan u (on the line exp(s log d) in G, note 2, at
s = alpha^n, the first such point that is free); then the algorithm goes on with v2.
A correction that collides again is corrected again; one whose end collides is extended
backwards by the part pushed last on the stack.

Times differ once pieces are stretched, so a state is matched to the original through its
place on the input (``Plan.source_time``) and the input's place on the original
(``Reference``); the base-space path is the same curve throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.trajectory import Trajectory
from .options import ObstacleOptions
from .passes import correct_free
from .plan import Plan
from .residual import distance
from .result import StageOutcome, Status
from .work import Work

MAX_PULLS = 12  # alpha^12 = 2.4e-4: closer than that to the original counts as on it
MAX_STEPS = 60  # bound on the iterations of Algorithm 2's loop


@dataclass(frozen=True)
class Run:
    """One run of Algorithm 2: its collision-free plan (unverified), or None and why."""

    plan: Plan | None
    failure: str


class Reference:
    """Where the input's times fall on the original plan: as given (``original_times``, the
    original's time at each knot of the input), else piece by piece when the input's
    controls are stretched copies of the original's, else by arc length along the base
    path; linear inside pieces."""

    def __init__(self, trajectory: Trajectory, original: Trajectory, original_times=None):
        self.original = original
        self.knot_times = trajectory.knot_times
        if original_times is not None:
            self.original_times = np.asarray(original_times, dtype=float)
            return
        original_times = original.knot_times
        if trajectory.system.general and trajectory.n_pieces == original.n_pieces:
            self.original_times = original_times  # deformed pieces: piece by piece
            return
        if trajectory.n_pieces == original.n_pieces:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(trajectory.durations > 0,
                                 original.durations / trajectory.durations, 1.0)
            if np.allclose(trajectory.controls, original.controls * ratio[:, None], atol=1e-9):
                self.original_times = original_times
                return
        self.original_times = np.interp(_arclength(trajectory), _arclength(original),
                                        original_times)

    def time(self, source_time: float) -> float:
        return float(np.interp(source_time, self.knot_times, self.original_times))


def _arclength(trajectory: Trajectory):
    """Along the base path (the position's path in the general form, where the base may be
    empty or follow the motion)."""
    knots = np.real(trajectory.knots.translation) if trajectory.system.general \
        else trajectory.base_knots
    steps = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def intermediate_goals(scene, original: Trajectory, colliding, reference_time, alpha):
    """Free points on the line in G from the original plan's state at ``reference_time`` to
    the colliding state (paper note 2): first the paper's s(alpha^n) with the smallest free
    n >= 1, then a weaker and a stronger pull to retry with when that one fails."""
    group = original.group
    anchor, _ = original.state_at(reference_time)
    gap = anchor.inverse().compose(colliding).log()

    def point(s):
        return anchor.compose(group.exp(gap * s))

    first = next((alpha**n for n in range(1, MAX_PULLS + 1)
                  if bool(np.all(scene.valid(point(alpha**n))))), 0.0)
    goals = []
    for s in (first, min(1.0, first / np.sqrt(alpha)), first * alpha):
        candidate = point(s)
        if (s < 1.0 and bool(np.all(scene.valid(candidate)))
                and all(s != t for t, _ in goals)):
            goals.append((s, candidate))
    return [g for _, g in goals]


def correct_with_obstacles(trajectory: Trajectory, work: Work, options: ObstacleOptions,
                           scene, reference: Reference, known_free=0.0) -> StageOutcome:
    """Algorithm 2, repeated while a round cuts the distance to the goal by ``progress``;
    a run that fails starts again from the plan (``restarts``).  The best collision-free
    plan, unverified; the caller checks that the start is free.  The first ``known_free``
    s of ``trajectory`` are known collision free (not checked again)."""
    residual, solver, budget = work.residual, work.solver, work.budget
    start = Plan.of(trajectory)
    best, best_dist, rounds, message = None, np.inf, 0, ""
    plan, restarts = start, 0
    while rounds < solver.max_passes and not budget.exhausted():
        run = _algorithm2(plan, work, options, scene, reference, trajectory,
                          known_free if plan is start else 0.0)
        result, message = run.plan, run.failure
        if result is None:
            if best is not None or restarts >= options.restarts:
                break
            plan, restarts = start, restarts + 1  # the next run draws other selections
            continue
        rounds += 1
        r = residual.residual(result.trajectory.final_fibre.matrix())
        dist = distance(r)
        improved = dist < best_dist * (1.0 - solver.progress)
        if dist < best_dist:
            best, best_dist = result, dist
        if residual.within(r, work.tolerance):
            return StageOutcome(best, rounds, Status.REACHED, "reached the goal")
        if not improved:
            break
        plan = result
    if best is None:
        status = Status.BUDGET_EXHAUSTED if budget.exhausted() else Status.BLOCKED
        return StageOutcome(start, rounds, status, message or "no collision-free correction")
    return StageOutcome(best, rounds, Status.NO_PROGRESS,
                        message or f"rounds stopped cutting the distance (at {best_dist:.3g})")


def _algorithm2(plan: Plan, work: Work, options: ObstacleOptions, scene, reference: Reference,
                source: Trajectory, free=0.0):
    """One run of Algorithm 2 from ``plan``'s start: a collision-free plan, or why not.

    What is known free is not searched again: ``free`` s of the plan from its start, and
    the unchanged start of a correction of a free head."""
    stack = []
    for _ in range(MAX_STEPS):
        if work.budget.exhausted():
            return Run(None, "work or time budget exhausted")
        hit = scene.first_collision(plan.trajectory, free_until=free)
        if hit is None:
            head, tail = plan, None
        else:
            head, tail = plan.split(hit)
            if head is None:
                return Run(None, "the robot is in collision at its current state")
            colliding = head.trajectory.final_fibre
            at = reference.time(head.source_time(head.trajectory.duration))
            targets = intermediate_goals(scene, reference.original, colliding, at, options.alpha)
            if not targets:
                return Run(None, "no free intermediate goal between the path and the original")
        if tail is None:
            targets = [work.residual.target]
        fixed, unchanged = None, 0.0
        for target in targets:  # the paper's goal first; others only when its end collides
            final = tail is None
            # towards an intermediate goal the position counts, and cheap solvers suffice:
            # the point is to pull the path off the obstacle
            towards = work if final else \
                work.towards(work.residual.towards(target, orientation=False))
            fixed = correct_free(head, towards, source, segment=work.solver.max_segment,
                                 thorough=final).plan
            unchanged = head.trajectory.shared_start(fixed.trajectory)
            fixed_hit = scene.first_collision(fixed.trajectory, free_until=unchanged)
            end = fixed.trajectory
            if fixed_hit is None or bool(np.all(scene.valid(end.final_fibre, end.final_base))):
                break
        if fixed_hit is None:
            stack.append(fixed)
            if tail is None:
                break
            plan, free = tail.starting_at(fixed.trajectory.final_fibre), 0.0
        elif bool(np.all(scene.valid(fixed.trajectory.final_fibre, fixed.trajectory.final_base))):
            plan, free = fixed.then(tail), unchanged  # a new collision: correct again
        elif stack:
            popped = stack.pop()  # extend backwards and retry
            plan, free = popped.then(fixed).then(tail), popped.trajectory.duration
        else:
            return Run(None, "too close to an obstacle to correct (its end collides)")
    else:
        return Run(None, f"no collision-free correction in {MAX_STEPS} steps")
    out = stack[0]
    for part in stack[1:]:
        out = out.then(part)
    return Run(out, "")
