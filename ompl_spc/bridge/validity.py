"""The state validity checker OMPL planners call on every state they make."""

from __future__ import annotations

import numpy as np

from .spaces import state_to_fibre_base


def make_validity_checker(state_space, system, scene):
    """``is_valid(state)``: the base within its limits and, with a scene, the position within
    the scene's bounds and the robot clear of every obstacle.  Without a scene positions are
    free (the state space's position bounds only say where to sample).

    Bounds are checked on the state space, not on the space information: C++ holds this
    callable, and a reference from it to the space information would be a cycle through C++
    that is never collected ("nanobind: leaked" at exit).
    """
    base_space = state_space.getSubspace(1)
    if scene is None:
        return lambda state: bool(base_space.satisfiesBounds(state[1]))
    within = state_space.satisfiesBounds
    valid = scene.valid

    def is_valid(state):
        return bool(within(state)) and bool(np.all(valid(state_to_fibre_base(system, state)[0])))

    return is_valid
