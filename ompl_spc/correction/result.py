"""What a correction returns, in the manner of ``scipy.optimize.OptimizeResult``."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ..core.goal import GoalErrors
from ..core.trajectory import Trajectory
from .plan import Plan, Stretched


class Status(IntEnum):
    """Why a correction (or one of its stages) stopped."""

    REACHED = 0  # the goal is reached (and, for a result, verified)
    BUDGET_EXHAUSTED = 1  # the work or time budget ran out
    NO_PROGRESS = 2  # passes stopped cutting the distance to the goal
    DEGENERATE = 3  # too few segments, or every selection singular (straight line, one arc)
    START_IN_COLLISION = 4
    BLOCKED = 5  # no collision-free correction found
    NOT_VERIFIED = 6  # the output misses the goal, the limits or the base curve when re-checked


@dataclass
class CorrectionResult:
    """Outcome of ``correct``; ``trajectory`` is a verified answer only when ``success``.

    On failure ``trajectory`` is the input, unchanged, and ``closest`` the verified,
    collision-free path (limits and base curve kept) that came nearest the goal, if any: a
    planner may grow a tree with it.  ``stretched`` lists the output pieces that are
    stretched copies of input pieces, whichever stage made them; ``passes`` counts the
    Algorithm 1 passes (or Algorithm 2 rounds) of that stage, ``iterations`` the solver
    iterations of the whole correction.
    """

    success: bool
    status: Status
    message: str
    trajectory: Trajectory
    errors: GoalErrors
    passes: int
    iterations: int
    time_s: float
    stage: str  # "free" (Algorithm 1), "obstacles" (Algorithm 2) or "search"
    stretched: list[Stretched] = field(default_factory=list)
    closest: Trajectory | None = None
    # per piece of ``trajectory`` on success, of ``closest`` on failure: (input time at its
    # start, input seconds per second), so callers can follow pieces across corrections
    sources: np.ndarray | None = None

    @property
    def position_error(self) -> float:
        return self.errors.position

    @property
    def orientation_error(self) -> float | None:
        return self.errors.orientation


@dataclass(frozen=True)
class StageOutcome:
    """What a stage made: its best plan (unverified), its passes, status and reason."""

    plan: Plan
    passes: int
    status: Status
    message: str

    def with_plan(self, plan: Plan) -> StageOutcome:
        return StageOutcome(plan, self.passes, self.status, self.message)
