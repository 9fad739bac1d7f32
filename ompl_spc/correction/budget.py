"""The work a correction may do."""

from __future__ import annotations

import time

import numpy as np


class Budget:
    """Newton iterations, which make runs repeatable (RRT-Correct is deterministic for a
    seed), a wall-clock deadline as the safety net, and an optional ``stop`` callable (an
    OMPL termination condition, a Ctrl-C flag) that ends the work when it returns True.  A
    ``portion`` counts towards the budget it was taken from."""

    def __init__(self, seconds=np.inf, iterations=None, stop=None):
        self.deadline = time.perf_counter() + seconds
        self.iterations = iterations
        self.stop = stop
        self.used = 0
        self.parent = None

    def spend(self):
        self.used += 1
        if self.parent is not None:
            self.parent.spend()

    def portion(self, fraction: float) -> Budget:
        """A budget for ``fraction`` of what is left here; its spending counts here too."""
        left = max(0.0, self.deadline - time.perf_counter())
        part = Budget(fraction * left if fraction > 0 else 0.0,
                      None if self.iterations is None
                      else int(fraction * max(0, self.iterations - self.used)), self.stop)
        part.parent = self
        return part

    def exhausted(self) -> bool:
        return ((self.iterations is not None and self.used >= self.iterations)
                or time.perf_counter() > self.deadline
                or (self.stop is not None and bool(self.stop())))
