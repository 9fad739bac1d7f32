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
    if scene is None:
        if not system.m:  # first order: every pose is a state (positions are free)
            return lambda state: True
        base_space = state_space.getSubspace(1)
        return lambda state: bool(base_space.satisfiesBounds(state[1]))
    within = state_space.satisfiesBounds
    valid = scene_validity(scene, system)

    def is_valid(state):
        return bool(within(state)) and bool(np.all(valid(*state_to_fibre_base(system, state))))

    return is_valid


def scene_validity(scene, system):
    """``valid(fibre, base)`` of a scene: a robot of several parts (``system.frames``) is
    placed by its base; one part by the fibre alone."""
    if system.frames is not None:
        return scene.valid
    return lambda fibre, base: scene.valid(fibre)
