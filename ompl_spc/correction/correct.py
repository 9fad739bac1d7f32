"""``correct``: the one entry point of symmetry path correction.

Without a scene: Algorithm 1.  With a scene: Algorithm 1 first, kept when its output is
collision free (the cheap, common case); otherwise Algorithm 2 on a share of the budget,
then the re-stretching search on the rest.  Every stage's output is verified
independently (``verify``) and only a verified output is a success.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..core import checks
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from .budget import DEFAULT_ITERATIONS, SAFETY_SECONDS, Budget
from .obstacles import Reference, correct_with_obstacles
from .options import CorrectionOptions
from .passes import correct_free
from .plan import Plan
from .residual import GoalResidual
from .result import CorrectionResult, StageOutcome, Status
from .search import restretch_search
from .verify import Verification, verify
from .work import Work


def correct(trajectory: Trajectory, goal, tolerance: float = 1e-3, *, scene=None,
            original: Trajectory | None = None, options: CorrectionOptions | None = None,
            time_limit: float = SAFETY_SECONDS,
            max_iterations: int | None = DEFAULT_ITERATIONS, stop=None,
            original_times=None, known_free: float = 0.0) -> CorrectionResult:
    """Correct ``trajectory`` so that its end reaches ``goal`` by stretching its segments.

    ``goal`` is a ``Goal`` (a point goal leaves the orientation free) or a fibre element
    (a full pose).  With a ``scene`` obstacles are avoided, with ``original`` (default:
    ``trajectory``) as the reference path of Algorithm 2; ``original_times`` (the
    original's time at each knot of ``trajectory``) says where the two correspond when it
    is known (tracking), else they are matched piece by piece or by arc length.

    The budget is work: ``max_iterations`` solver iterations (``DEFAULT_ITERATIONS``),
    shared between the stages, so that the same input and seed give the same answer on any
    machine; ``time_limit`` seconds is only a safety net far above that work (with
    ``max_iterations=None`` the time alone is the budget, and answers depend on the
    machine's speed).  ``stop`` (a callable, e.g. an OMPL termination condition) ends the
    work early when it returns True.  ``known_free``: seconds of ``trajectory`` from its
    start already known collision free in ``scene`` (a planner's verified path), which
    Algorithm 2 does not search again; every output is still verified whole.  Never raises
    for a path that cannot be corrected: the result says why, and only a verified output is
    a success.
    """
    trajectory.system.warm_up()  # compiled once per process, outside the budget
    began = time.perf_counter()
    goal = goal if isinstance(goal, Goal) else Goal(goal)
    options = options or CorrectionOptions()
    checks.positive(tolerance, "tolerance")
    checks.positive(time_limit, "time_limit")
    known_free = checks.finite(known_free, "known_free", minimum=0.0)
    if max_iterations is not None:
        checks.integer(max_iterations, "max_iterations", low=0)
    rng = np.random.default_rng(options.seed)
    budget = Budget(time_limit, max_iterations, stop)
    residual = GoalResidual.of(goal)

    def finish(stage, outcome: StageOutcome, check: Verification | None, closest=None):
        if check is not None and check.ok:
            plan = outcome.plan
            return CorrectionResult(True, Status.REACHED, outcome.message, plan.trajectory,
                                    check.errors, outcome.passes, budget.used,
                                    time.perf_counter() - began, stage,
                                    plan.stretched_pieces(trajectory), sources=_sources(plan))
        status = outcome.status
        message = outcome.message
        if check is not None:
            if status == Status.REACHED:
                status = Status.NOT_VERIFIED
            message = "; ".join(m for m in (message, check.reason)
                                if m and m != "reached the goal")
        errors = goal.errors(trajectory.final_fibre,
                             trajectory.final_base if goal.fixes_base else None)
        return CorrectionResult(False, status, message, trajectory, errors, outcome.passes,
                                budget.used, time.perf_counter() - began, stage,
                                closest=None if closest is None else closest.trajectory,
                                sources=None if closest is None else _sources(closest))

    start_free = scene is None or bool(np.all(scene.valid(trajectory.start_fibre,
                                                            trajectory.start_base)))
    if not start_free:
        return finish("free", StageOutcome(Plan.of(trajectory), 0, Status.START_IN_COLLISION,
                                           "the start state is in collision"), None)
    checked = []  # (plan, verification) of every stage's output, for ``closest``

    def check(plan) -> Verification:
        verification = verify(trajectory, plan.trajectory, goal, tolerance, scene)
        checked.append((plan, verification))
        return verification

    work = Work(residual, tolerance, options.solver, rng, budget)
    outcome = correct_free(Plan.of(trajectory), work, trajectory)
    stage, verification = "free", check(outcome.plan)
    if not verification.ok and _widens(trajectory.system) and not budget.exhausted():
        outcome = _wider_windows(trajectory, work)
        verification = check(outcome.plan)
    if scene is not None and not verification.ok:
        stage = "obstacles"
        reference = Reference(trajectory, trajectory if original is None else original,
                              original_times)
        outcome = correct_with_obstacles(trajectory, work.portion(1.0 - options.search.share),
                                         options.obstacles, scene, reference, known_free)
        verification = check(outcome.plan)
        if not verification.ok and options.search.share > 0 and not budget.exhausted():
            stage = "search"
            outcome = restretch_search(trajectory, work, options.search,
                                       lambda plan: check(plan).ok)
            verification = checked[-1][1] if outcome.status == Status.REACHED else None
    if verification is not None and verification.ok:
        return finish(stage, outcome, verification)
    admissible = [(v.errors.worst, p) for p, v in checked if not v.problem]
    closest = min(admissible, key=lambda pair: pair[0])[1] if admissible else None
    return finish(stage, outcome, verification, closest)


def _widens(system) -> bool:
    """Whether a failed free correction is tried again with windows one piece wider: for
    a base kept at every knot of its own windows (general form with a base)."""
    return system.general and system.m > 0


def _wider_windows(trajectory, work: Work) -> StageOutcome:
    """Algorithm 1 again from the input with windows of one piece more: the base is kept
    only at every window's end, so a window can move what one-piece windows cannot."""
    system = trajectory.system
    wide = replace(trajectory, system=system.with_window(system.window + 1))
    outcome = correct_free(Plan.of(wide), work, wide)
    plan = outcome.plan
    return outcome.with_plan(replace(plan, trajectory=replace(plan.trajectory, system=system)))


def _sources(plan: Plan) -> np.ndarray:
    return np.column_stack([plan.source_start, plan.source_rate])
