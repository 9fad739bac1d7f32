"""Tuning of a correction, grouped by concern; the defaults are what the benchmarks measure.

``SolverOptions`` tune Algorithm 1 (selection, solvers, passes), ``ObstacleOptions``
Algorithm 2, ``SearchOptions`` the re-stretching search that follows it; a
``CorrectionOptions`` holds one of each and the seed.  Invalid values raise ``InputError``
naming the option.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..core import checks
from ..core.errors import InputError

METHODS = ("newton", "cg")


@dataclass(frozen=True)
class SolverOptions:
    """Algorithm 1: which segments to stretch and how to solve for their factors."""

    method: str = "newton"  # "newton" (bounded Gauss-Newton) or "cg" (paper's conjugate gradient)
    selections: int = 200  # random draws of dim G candidates (paper: maxSelections)
    retries: int = 3  # next-best selections tried when a pass makes no progress
    max_passes: int = 8
    progress: float = 0.3  # a pass (and a round of Algorithm 2) must cut the distance this much
    max_segment: float = 0.5  # candidate segments longer than this (s) are cut into parts
    max_stretch: float = 10.0  # upper bound of a stretch factor per pass
    fallback: bool = True  # when no selection of dim G works, stretch all candidates at once
    last_resort: bool = True  # then scipy's least squares (slow on long paths: planners skip it)

    def __post_init__(self):
        if self.method not in METHODS:
            raise InputError("method", f"must be one of {', '.join(METHODS)}, got "
                             f"{self.method!r}")
        checks.integer(self.selections, "selections", low=0)
        checks.integer(self.retries, "retries", low=0)
        checks.integer(self.max_passes, "max_passes", low=0)
        checks.fraction(self.progress, "progress")
        checks.positive(self.max_segment, "max_segment")
        if not checks.is_number(self.max_stretch) or not self.max_stretch > 1:
            raise InputError("max_stretch", f"must be > 1, got {self.max_stretch!r}")


@dataclass(frozen=True)
class ObstacleOptions:
    """Algorithm 2: intermediate goals and restarts."""

    alpha: float = 0.5  # intermediate goals pulled back by alpha^n (paper: 1/2)
    restarts: int = 3  # Algorithm 2 runs again from the plan (other selections) when one fails

    def __post_init__(self):
        if not checks.is_number(self.alpha) or not 0 < self.alpha < 1:
            raise InputError("alpha", f"must be in (0, 1), got {self.alpha!r}")
        checks.integer(self.restarts, "restarts", low=0)


@dataclass(frozen=True)
class SearchOptions:
    """The re-stretching search (not in the paper): free SPC from random log-normal
    re-stretchings of the whole path, for obstacles Algorithm 2 does not get round."""

    share: float = 0.75  # of the budget left after the free attempt (Algorithm 2 gets the rest)
    trials: int = 100

    def __post_init__(self):
        checks.fraction(self.share, "share")
        checks.integer(self.trials, "trials", low=0)


@dataclass(frozen=True)
class CorrectionOptions:
    solver: SolverOptions = field(default_factory=SolverOptions)
    obstacles: ObstacleOptions = field(default_factory=ObstacleOptions)
    search: SearchOptions = field(default_factory=SearchOptions)
    seed: int = 0

    def __post_init__(self):
        checks.integer(self.seed, "seed", low=0)
