"""The goal as OMPL sees it: a sampleable region around a ``core.goal.Goal``."""

from __future__ import annotations

import numpy as np
from ompl import base as ob
from ompl import util as ou

from ..core.goal import Goal, GoalErrors
from .spaces import base_part, fibre_base_to_state, fibre_floats


class GoalRegion(ob.GoalSampleableRegion):
    """States within ``tolerance`` of ``goal`` (threshold), sampleable for goal bias.

    ``distanceGoal`` is ``goal.errors(...).worst``: the largest of the errors the goal fixes
    (position, orientation, base), so ``isSatisfied`` is exactly the planning problem's
    success test.  Samples of a point goal (or a free base) draw the free coordinates at
    random (seeded from ``ompl.util.RNG``).
    """

    def __init__(self, si, system, goal: Goal, tolerance):
        super().__init__(si)
        self.setThreshold(float(tolerance))
        self.system = system
        self.goal = goal
        self._rng = None

    def errors(self, state) -> GoalErrors:
        position, rotation = fibre_floats(self.system, state)
        base = base_part(self.system, state)
        values = [base[i] for i in range(self.system.m)] if base is not None else ()
        return self.goal.errors_at(position, rotation, values)

    def distanceGoal(self, state):
        return self.errors(state).worst

    def sampleGoal(self, state):
        goal = self.goal
        if self._rng is None:
            self._rng = np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 1))
        fibre = goal.fibre
        if not goal.fixes_orientation:  # a random orientation at the goal's position
            fibre = goal.group.random(self._rng, goal.position, goal.position)
        base = goal.base_from(self._rng.uniform(*self.system.limits.base_bounds()))
        fibre_base_to_state(self.system, fibre, base, state)

    def maxSampleCount(self):
        whole = ((self.goal.fixes_orientation or not self.goal.group.rotation_dim)
                 and self.goal.fixes_base and not np.any(np.isnan(self.goal.base)))
        return 1 if whole else 2**31 - 1
