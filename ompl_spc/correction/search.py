"""A sampling search over stretch factors, for obstacles Algorithm 2 does not get round.

Not in the paper: free SPC (Algorithm 1) from random log-normal re-stretchings of the whole
path (same base curve, so any output is still a symmetry correction of the input), until
an output is accepted (it reaches the goal and is collision free).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core.trajectory import Trajectory
from .options import SearchOptions
from .passes import correct_free
from .plan import Plan
from .result import StageOutcome, Status
from .work import Work

SPREADS = (0.2, 0.4, 0.7)  # log-normal spreads of the random re-stretchings, in turn


def restretch_search(trajectory: Trajectory, work: Work, options: SearchOptions,
                     accept) -> StageOutcome:
    """Free SPC from randomly stretched copies of the input ``trajectory`` until
    ``accept(plan)`` takes an output; at most ``options.trials`` trials, within the budget."""
    solver, rng, budget = work.solver, work.rng, work.budget
    plan = Plan.of(trajectory)
    low, high = trajectory.stretch_bounds()
    low = np.maximum(low, 1e-3) * (1.0 + 1e-9)
    high = np.maximum(low, np.minimum(high, solver.max_stretch))
    every = trajectory.window_starts()  # every piece but in the general form's windows
    quick = work.with_solver(replace(solver, last_resort=False))
    for trial in range(options.trials):
        if budget.exhausted():
            return StageOutcome(plan, trial, Status.BUDGET_EXHAUSTED,
                                "work or time budget exhausted")
        spread = SPREADS[trial % len(SPREADS)]
        factors = np.clip(np.exp(rng.normal(0.0, spread, trajectory.n_pieces)), low, high)
        outcome = correct_free(plan.stretched(every, factors[every]), quick, trajectory)
        if accept(outcome.plan):
            return StageOutcome(outcome.plan, outcome.passes, Status.REACHED,
                                f"reached the goal after {trial + 1} re-stretchings")
    return StageOutcome(plan, options.trials, Status.BLOCKED,
                        f"no collision-free correction in {options.trials} re-stretchings")
