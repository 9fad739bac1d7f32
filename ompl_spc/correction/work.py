"""What the stages of one correction share."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .budget import Budget
from .options import SolverOptions
from .residual import GoalResidual


@dataclass(frozen=True)
class Work:
    """One correction's goal (``residual``) and ``tolerance``, its ``solver`` options, its
    random numbers and its work ``budget``: every stage takes them together, and a stage
    that changes one (an intermediate goal, cheaper solvers, a share of the budget) hands
    on a copy."""

    residual: GoalResidual
    tolerance: float
    solver: SolverOptions
    rng: np.random.Generator
    budget: Budget

    def towards(self, residual: GoalResidual) -> Work:
        return replace(self, residual=residual)

    def with_solver(self, solver: SolverOptions) -> Work:
        return replace(self, solver=solver)

    def portion(self, fraction: float) -> Work:
        """The same work on ``fraction`` of the budget left (``Budget.portion``)."""
        return replace(self, budget=self.budget.portion(fraction))
