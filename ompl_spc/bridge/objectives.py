"""Path costs as OMPL optimisation objectives, and what our planners read from them.

OMPL computes no cost of a control path (``PathControl::cost`` is implemented for
geometric paths only), so the objective a user sets on a ``SimpleSetup`` (or its problem
definition) is recognised by its class and the cost measured on the path's controls
(``correction.cost``):

- ``DurationObjective`` (ours, a Python subclass of ``ob.OptimizationObjective``): the
  path's duration in seconds;
- ``ob.PathLengthOptimizationObjective``: the distance the body origin travels, in metres
  (OMPL's state-space distance would count the base (v, omega) as distance too);
- any other objective (and a path length without a position, SO(3)): its cost of the
  path made geometric (``PathControl.asGeometric().cost``), the path's states at the
  propagation step.
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob

from ..core.base_control import twist_samples
from ..core.errors import InputError
from ..correction.cost import NAMES
from .spaces import state_to_fibre_base, trajectory_to_path

SPEED_PROBES = 5  # base values per axis at which the top speed is sampled


class DurationObjective(ob.OptimizationObjective):
    """The duration of a path (s).  Recognised by ompl-spc's planners and simplifier; a
    motion's cost between two states alone is not defined, so ``motionCost`` gives a lower
    bound (their distance at the system's top speed), as OMPL's heuristics expect."""

    def __init__(self, si):
        super().__init__(si)
        self.system = si.system
        # over a grid of base values (and of controls, with the limits' corners, in the
        # general form)
        twist = twist_samples(self.system, SPEED_PROBES, SPEED_PROBES)
        self.top_speed = float(np.max(np.linalg.norm(twist[:, self.system.group.linear],
                                                     axis=-1), initial=0.0))

    def stateCost(self, state):
        return self.identityCost()

    def motionCost(self, a, b):
        if not self.top_speed:
            return self.identityCost()
        fibre_a, _ = state_to_fibre_base(self.system, a)
        fibre_b, _ = state_to_fibre_base(self.system, b)
        return ob.Cost(float(fibre_a.distance(fibre_b)[0]) / self.top_speed)


def make_objective(si, name: str):
    """The OMPL objective of ``name`` ("duration" or "length") on ``si``."""
    if name == "duration":
        return DurationObjective(si)
    if name == "length":
        if not si.system.group.position_dim:
            raise InputError("--optimize", f"length needs a position and "
                             f"{si.system.group.name} has none: use duration")
        return ob.PathLengthOptimizationObjective(si)
    raise InputError("--optimize", f"must be one of {', '.join(NAMES)}, got {name!r}")


def problem_objective(pdef, si):
    """What a problem definition asks to minimise (``simplify_objective`` of its
    objective), or None when it has no objective."""
    if not pdef.hasOptimizationObjective():
        return None
    return simplify_objective(pdef.getOptimizationObjective(), si)


def simplify_objective(objective, si):
    """An OMPL objective as ``correction.simplify`` takes it: "duration", "length" or a
    function of a trajectory (another OMPL objective); anything else as it is."""
    if not isinstance(objective, ob.OptimizationObjective):
        return objective
    if isinstance(objective, DurationObjective):
        return "duration"
    if isinstance(objective, ob.PathLengthOptimizationObjective) and si.system.position_dim:
        return "length"

    def cost(trajectory):
        return trajectory_to_path(si, trajectory).asGeometric().cost(objective).value()

    cost.__name__ = type(objective).__name__
    return cost
