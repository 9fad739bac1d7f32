"""The state propagator: OMPL asks it to integrate one control for exactly the duration it
gives (any real duration, SPEC section 4), so stretched paths propagate as they are.

It is built from the system's own pieces (``SymmetricSystem.flow``: one piece of the
integration every other part uses, returning the end transform and the end base), so
OMPL's states and our trajectories agree to rounding.  (A Python callable is the
propagator: the wheel does not let ``StatePropagator`` be subclassed.)

First-order planar systems (SE(2), no base: the kinematic car, the unicycle) have a
constant twist along a piece, and their end pose is one closed-form SE(2) exponential; for
the built-ins, whose twists are known, that is computed in plain floats on the OMPL state
itself (no NumPy: a few microseconds a call), and checked against the system's own
``flow`` when the propagator is made.
"""

from __future__ import annotations

import math

import numpy as np

from .spaces import control_values, fibre_base_to_state, state_to_fibre_base, wrap

_SERIES = 1e-4  # |turn| below which sin(a)/a and (1 - cos a)/a are taken from series
_CHECK_TOLERANCE = 1e-9  # the float path must agree with ``flow`` this well


def make_propagator(system):
    """``propagate(start, control, duration, result)`` integrating exactly ``duration``.

    OMPL propagates in place (``start`` is ``result``) for multi-step motions, so the start
    is read completely before the result is written.
    """
    fast = _planar_first_order(system)
    if fast is not None:
        return fast

    def propagate(start, control, duration, result):
        fibre, base = state_to_fibre_base(system, start)
        rate = control_values(system, control)
        moved, end = system.flow(base, rate, duration)
        fibre_base_to_state(system, fibre.compose(moved), end, result)

    return propagate


def _builtin_twist(system):
    """A plain-float twist ``(v, w) -> (vx, vy, omega)`` of a first-order built-in (its
    twist function defined in ``core.robots`` and its model parameters), or None."""
    twist = getattr(system, "_twist", None)
    if getattr(twist, "__module__", None) != "ompl_spc.core.robots":
        return None
    kind = getattr(twist, "__qualname__", "").split(".")[0]
    model = system.model
    if set(model) != {"speed_scale", "turn_scale"}:
        return None
    speed, turn = float(model["speed_scale"]), float(model["turn_scale"])
    if kind == "unicycle":
        return lambda u0, u1: (speed * u0, 0.0, turn * u1)
    if kind == "kinematic_car":
        wheelbase = float(system.params.get("wheelbase", 1.0))
        tan = math.tan
        return lambda u0, u1: (speed * u0, 0.0, turn * speed * u0 * tan(u1) / wheelbase)
    return None


def _planar_first_order(system):
    """The float propagator of an SE(2) built-in without a base, or None."""
    if system.group.name != "SE2" or system.m or system.k != 2 or not system.general:
        return None
    twist = _builtin_twist(system)
    if twist is None:
        return None
    cos, sin = math.cos, math.sin

    def propagate(start, control, duration, result):
        x, y, theta = start.getX(), start.getY(), start.getYaw()
        vx, vy, w = twist(control[0], control[1])
        a = w * duration
        if abs(a) > _SERIES:
            s, c = sin(a) / w, (1.0 - cos(a)) / w
        else:
            a2 = a * a
            s = duration * (1.0 - a2 / 6.0)
            c = duration * a * (0.5 - a2 / 24.0)
        dx, dy = s * vx - c * vy, c * vx + s * vy
        ct, st = cos(theta), sin(theta)
        result.setXY(x + ct * dx - st * dy, y + st * dx + ct * dy)
        result.setYaw(wrap(theta + a))

    return propagate if _agrees(system, twist) else None


def _agrees(system, twist) -> bool:
    """The float twist equals the system's own at a few controls within the limits."""
    low, high = system.limits.control_bounds()
    rng = np.random.default_rng(0)
    for u in np.concatenate([[low, high, 0.5 * (low + high)], rng.uniform(low, high, (4, 2))]):
        expected = system.twist(np.zeros(0), u)
        if np.max(np.abs(np.array(twist(float(u[0]), float(u[1]))) - expected)) > \
                _CHECK_TOLERANCE * max(1.0, float(np.max(np.abs(expected)))):
            return False
    return True
