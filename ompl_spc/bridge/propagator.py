"""The state propagator: OMPL asks it to integrate one control for exactly the duration it
gives (any real duration, SPEC section 4), so stretched paths propagate as they are.

It is built from the system's own pieces (``SymmetricSystem.flow``: one piece of the
integration every other part uses, returning the end transform and the end base), so
OMPL's states and our trajectories agree to rounding.  (A Python callable is the
propagator: the wheel does not let ``StatePropagator`` be subclassed.)

The built-ins have fast paths of the same rules in plain floats on the OMPL state itself
(a few microseconds a call instead of some seventy through group elements; the tests hold
each against the generic path to 1e-12): the car, the segway, the dynamic car and the
needle in compiled kernels (``core.kernels.planar_flow`` and ``needle_flow``: the probes,
sub-steps and quadrature of ``PlanarPieces.flow`` and ``MagnusPieces.flow``, for the
built-in's twist picked by its identity), when numba is there; the first-order planar
built-ins (the kinematic car, the unicycle), whose twist is constant along a piece, by
one closed-form SE(2) exponential, checked against the system's own twist when the
propagator is made.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import kernels, robots
from .spaces import control_values, fibre_base_to_state, state_to_fibre_base, wrap

_SERIES = 1e-4  # |turn| below which sin(a)/a and (1 - cos a)/a are taken from series
_CHECK_TOLERANCE = 1e-9  # the float path must agree with ``flow`` this well


def make_propagator(system, fast=True):
    """``propagate(start, control, duration, result)`` integrating exactly ``duration``.

    OMPL propagates in place (``start`` is ``result``) for multi-step motions, so the start
    is read completely before the result is written.  ``fast=False`` gives the generic path
    on ``system.flow`` even for a built-in (what the fast paths are measured against).
    """
    if fast:
        for make in (_planar_first_order, _planar_compiled, _needle_compiled):
            propagate = make(system)
            if propagate is not None:
                return propagate
    return _generic(system)


def _generic(system):
    def propagate(start, control, duration, result):
        fibre, base = state_to_fibre_base(system, start)
        rate = control_values(system, control)
        moved, end = system.flow(base, rate, duration)
        fibre_base_to_state(system, fibre.compose(moved), end, result)

    return propagate


def _builtin(system):
    """(kind, constant) of a paper-form built-in of ``core.robots`` integrated by its
    group's own integrator, found by its twist function: "car", "segway", "dynamic_car"
    (with its wheelbase) or "needle" (with its curvature); else None."""
    twist = getattr(system, "_twist", None)
    if system.general or system.integrator is not None or \
            getattr(twist, "__module__", None) != robots.__name__:
        return None
    if twist is robots.car_twist:
        return "car", None
    if twist is robots.segway_twist:
        return "segway", None
    kind = getattr(twist, "__qualname__", "").split(".")[0]
    if kind == "dynamic_car":
        return kind, float(system.params.get("wheelbase", 1.0))
    if kind == "needle_twist":
        return "needle", float(system.params["curvature"])
    return None


def _planar_compiled(system):
    """The compiled propagator of the car, the segway or the dynamic car (``kernels.
    planar_flow``: the rules of ``PlanarPieces.flow``), or None."""
    found = _builtin(system)
    if found is None or found[0] == "needle":
        return None
    kernel = kernels.compiled_flow("planar")
    if kernel is None:
        return None
    name, wheelbase = found
    model = system.model
    kind = {"car": kernels.CAR, "segway": kernels.SEGWAY, "dynamic_car": kernels.STEERED}[name]
    third = wheelbase if name == "dynamic_car" else float(model["turn_bias"])
    p0, p1 = float(model["speed_scale"]), float(model["turn_scale"])
    generic = _generic(system)

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        v0, w0, a, rho = base[0], base[1], control[0], control[1]
        x, y, theta, ok = kernel(kind, p0, p1, third, v0, w0, a, rho, duration,
                                 fibre.getX(), fibre.getY(), fibre.getYaw())
        if not ok:
            return generic(start, control, duration, result)
        out = result[0]
        out.setXY(x, y)
        out.setYaw(wrap(theta))
        out = result[1]
        out[0], out[1] = v0 + a * duration, w0 + rho * duration

    return propagate


def _needle_compiled(system):
    """The compiled propagator of the needle (``kernels.needle_flow``: the rules of
    ``MagnusPieces.flow``), or None."""
    found = _builtin(system)
    if found is None or found[0] != "needle":
        return None
    kernel = kernels.compiled_flow("needle")
    if kernel is None:
        return None
    kappa = float(system.model["curvature_scale"]) * found[1]
    generic = _generic(system)

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        q = fibre.rotation()
        v0, w0, a, rho = base[0], base[1], control[0], control[1]
        x, y, z, qw, qx, qy, qz, ok = kernel(fibre.getX(), fibre.getY(), fibre.getZ(), q.w,
                                             q.x, q.y, q.z, v0, w0, a, rho, duration, kappa)
        if not ok:
            return generic(start, control, duration, result)
        out = result[0]
        out.setXYZ(x, y, z)
        q = out.rotation()
        q.w, q.x, q.y, q.z = qw, qx, qy, qz
        out = result[1]
        out[0], out[1] = v0 + a * duration, w0 + rho * duration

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
