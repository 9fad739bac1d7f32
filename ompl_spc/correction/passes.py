"""Symmetry Path Correction without obstacles (paper section 4, Algorithm 1).

A trajectory whose end misses a goal on the fibre is corrected by stretching dim G of its
segments (controls / c, duration * c).  The base-space path is kept as a curve (eq. 7), so
only the fibre end pose moves, by group operations (eq. 8).  Steps:

1. candidates: the pieces, long ones cut into parts (a part keeps its piece's control);
2. the Jacobian of the final pose in the stretch factors at c = 1, one analytic column per
   candidate (the piece's own derivative carried to the end by the adjoint of the tail);
3. selections of dim G candidates (as many as the goal fixes coordinates) with the smallest
   condition numbers, from seeded draws;
4. a bounded Newton solve (default) or the paper's conjugate gradient on the selection;
   when no selection makes progress, all candidates at once (``solve_continued``);
5. passes while the distance drops by at least ``progress``, retrying the next selections.

The output is unverified here: ``correct`` verifies it.
"""

from __future__ import annotations

import numpy as np

from ..core.trajectory import StretchModel, Trajectory
from .plan import Plan
from .residual import distance
from .result import StageOutcome, Status
from .selection import MIN_SCORE, candidate_columns, rank_selections, segment_length
from .solvers import Solution, solve_cg, solve_continued, solve_newton
from .work import Work


def run_passes(plan: Plan, work: Work, thorough=True) -> StageOutcome:
    """Algorithm 1 passes on ``plan``'s pieces as they are; the best plan reached.

    ``thorough`` adds scipy's least squares as the last resort; intermediate goals, which
    need not be reached exactly (Algorithm 2), go without it.
    """
    residual, tolerance, options, budget = work.residual, work.tolerance, work.solver, work.budget
    dim = residual.dim
    solver = solve_newton if options.method == "newton" else solve_cg
    stop = 1e-3 * tolerance
    plan.trajectory.stretch_twists  # noqa: B018 (computes the transforms along with them)
    r = residual.residual(plan.trajectory.final_fibre.matrix())
    passes = 0
    while True:
        if residual.within(r, tolerance):
            return StageOutcome(plan, passes, Status.REACHED, "reached the goal")
        if passes >= options.max_passes:
            return StageOutcome(plan, passes, Status.NO_PROGRESS,
                                f"pass limit {options.max_passes} reached")
        if budget.exhausted():
            return StageOutcome(plan, passes, Status.BUDGET_EXHAUSTED,
                                "work or time budget exhausted")
        current = plan.trajectory
        dist = distance(r)
        low, high = current.stretch_bounds()
        usable = (current.durations > 1e-9) & (high > low)
        candidates = np.intersect1d(np.nonzero(usable)[0], current.window_starts())
        if len(candidates) < dim:
            return StageOutcome(plan, passes, Status.DEGENERATE,
                                f"only {len(candidates)} usable segments, {dim} needed to "
                                f"span the goal's coordinates")
        low = np.maximum(low, 1e-3)
        high = np.maximum(low, np.minimum(high, options.max_stretch))
        enough = dist * (1.0 - options.progress)
        best, chosen = None, None
        columns = candidate_columns(current, residual)
        selections, scores = rank_selections(columns, candidates, dim, options.selections,
                                             work.rng)
        for selection in selections[scores > MIN_SCORE][:options.retries]:
            found = solver(StretchModel(current, selection), residual, low[selection],
                           high[selection], stop, budget=budget)
            if best is None or found.distance < best.distance:
                best, chosen = found, selection
            if found.distance <= enough or found.distance <= stop:
                break
        if (options.fallback and (best is None or best.distance > enough)
                and not budget.exhausted()):
            found = solve_continued(StretchModel(current, candidates), residual,
                                    low[candidates], high[candidates], stop, work.rng,
                                    last_resort=thorough and options.last_resort,
                                    budget=budget)
            if best is None or found.distance < best.distance:
                best, chosen = found, candidates
        if best is None:
            return StageOutcome(plan, passes, Status.DEGENERATE,
                                "path has too few features to span the group: every selection "
                                f"of {dim} segments is singular (straight line or single arc?)")
        if not best.distance < dist:
            return StageOutcome(plan, passes, Status.NO_PROGRESS,
                                f"no selection makes progress (distance {dist:.3g})")
        plan = _apply(plan, chosen, best)
        passes += 1
        r = residual.residual(plan.trajectory.final_fibre.matrix())
        if best.distance > enough and not residual.within(r, tolerance):
            return StageOutcome(plan, passes, Status.NO_PROGRESS,
                                f"progress below {options.progress:.0%} per pass")


def _apply(plan: Plan, selection, solution: Solution) -> Plan:
    moved = np.abs(solution.factors - 1.0) > 1e-15
    return plan.stretched(selection[moved], solution.factors[moved])


def correct_free(plan: Plan, work: Work, source: Trajectory, segment=None,
                 thorough=True) -> StageOutcome:
    """Algorithm 1 on a plan: candidates cut from its pieces (at most ``segment`` s long; by
    default adapted to the path's length), the output's parts of one ``source`` piece with
    one stretch joined again."""
    length = segment_length(plan.trajectory, work.solver.max_segment) if segment is None \
        else segment
    outcome = run_passes(plan.refined(length), work, thorough)
    return outcome.with_plan(outcome.plan.merged(source))
