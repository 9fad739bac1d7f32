"""The state propagator: OMPL asks it to integrate one control for exactly the duration it
gives (any real duration, SPEC section 4), so stretched paths propagate as they are.

Written in plain float math (a Python callable is the propagator: the wheel does not let
``StatePropagator`` be subclassed), with the same rules as ``core.integration``: the same
Gauss-Legendre nodes, sub-step counts, heading polynomial and Magnus coefficients, so
OMPL's states and our trajectories agree to rounding.
"""

from __future__ import annotations

import math

from ..core.integration import GL_NODES, GL_WEIGHTS, NEEDLE_TURN_PER_STEP, PLANAR_TURN_PER_STEP
from ..core.kernels import bracket_right
from ..core.lie import SE2
from .spaces import wrap

_NODES = tuple(zip(GL_NODES.tolist(), GL_WEIGHTS.tolist(), strict=True))


def make_propagator(system):
    """``propagate(start, control, duration, result)`` integrating exactly ``duration``.

    OMPL propagates in place (``start`` is ``result``) for multi-step motions, so the start
    is read completely before the result is written.
    """
    if system.group is SE2:
        return _planar_propagator(system.turn_with_speed)
    return _needle_propagator(system.curvature)


def _planar_propagator(turn_with_speed):
    """Car/segway in plain float math: the same composite Gauss-Legendre rule, sub-step count
    and heading polynomial as ``integration.PlanarPieces`` (about 10x faster on one piece)."""
    cos, sin, ceil = math.cos, math.sin, math.ceil
    nodes = _NODES
    step_turn = PLANAR_TURN_PER_STEP

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        x, y, theta = fibre.getX(), fibre.getY(), fibre.getYaw()
        v0, w0 = base[0], base[1]
        a, rho = control[0], control[1]
        d = duration
        v1, w1 = v0 + a * d, w0 + rho * d
        rate = max(abs(w0), abs(w1))
        if turn_with_speed:  # theta' = omega v
            rate *= max(abs(v0), abs(v1))
            c1, c2, c3 = w0 * v0, 0.5 * (w0 * a + rho * v0), rho * a / 3.0
        else:  # theta' = omega
            c1, c2, c3 = w0, 0.5 * rho, 0.0
        n = max(1, ceil(rate * d / step_turn))
        h = d / n
        ix = iy = 0.0
        for k in range(n):
            for node, weight in nodes:
                tau = h * (k + node)
                phi = tau * (c1 + tau * (c2 + tau * c3))
                wt = (v0 + a * tau) * (h * weight)
                ix += cos(phi) * wt
                iy += sin(phi) * wt
        turn = d * (c1 + d * (c2 + d * c3))
        ct, st = cos(theta), sin(theta)
        out = result[0]
        out.setXY(x + ct * ix - st * iy, y + st * ix + ct * iy)
        out.setYaw(wrap(theta + turn))
        b = result[1]
        b[0], b[1] = v1, w1

    return propagate


def _needle_propagator(curvature):
    """Needle in plain float math: the 6th-order Magnus step, sub-step count and stretch-free
    coefficients of ``integration.NeedlePieces``, composed by quaternions (about 20x faster
    than the batched version on one piece)."""
    k = curvature
    sqrt, ceil, hypot = math.sqrt, math.ceil, math.hypot
    step_turn = NEEDLE_TURN_PER_STEP

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        r = fibre.rotation()
        qw, qx, qy, qz = r.w, r.x, r.y, r.z
        px, py, pz = fibre.getX(), fibre.getY(), fibre.getZ()
        v0, w0 = base[0], base[1]
        a, rho = control[0], control[1]
        d = duration
        v1, w1 = v0 + a * d, w0 + rho * d
        rate = max(hypot(k * v0, w0), hypot(k * v1, w1)) + max(abs(v0), abs(v1))
        rate += sqrt(abs(rho) + k * abs(a))  # as integration.needle_substeps
        n = max(1, ceil(rate * d / step_turn))
        h = d / n
        hh = h * h
        a2 = (0.0, 0.0, hh * a, hh * k * a, 0.0, hh * rho)  # h^2 times the twist's rate
        norm = sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
        for i in range(n):
            tau = h * (i + 0.5)
            v = v0 + a * tau
            a1 = (0.0, 0.0, h * v, h * k * v, 0.0, h * (w0 + rho * tau))
            (sw, sx, sy, sz), (tx, ty, tz) = _se3_exp(_magnus(a1, a2))
            # p += R(q) t, then q = q s
            cx, cy, cz = qy * tz - qz * ty, qz * tx - qx * tz, qx * ty - qy * tx
            px += tx + 2.0 * (qw * cx + qy * cz - qz * cy)
            py += ty + 2.0 * (qw * cy + qz * cx - qx * cz)
            pz += tz + 2.0 * (qw * cz + qx * cy - qy * cx)
            qw, qx, qy, qz = (qw * sw - qx * sx - qy * sy - qz * sz,
                              qw * sx + qx * sw + qy * sz - qz * sy,
                              qw * sy - qx * sz + qy * sw + qz * sx,
                              qw * sz + qx * sy - qy * sx + qz * sw)
        norm = sqrt(qw * qw + qx * qx + qy * qy + qz * qz)  # OMPL checks |q| = 1 to 1e-9
        out = result[0]
        out.setXYZ(px, py, pz)
        q = out.rotation()
        q.w, q.x, q.y, q.z = qw / norm, qx / norm, qy / norm, qz / norm
        b = result[1]
        b[0], b[1] = v1, w1

    return propagate


def _magnus(a1, a2):
    """Omega at c = 1 of ``NeedlePieces``: B1 + ... + B5 written out."""
    c1 = bracket_right(a1, a2)
    c2 = tuple(-t / 60.0 for t in bracket_right(a1, c1))
    return [p - (q + t) / 12.0 + (r + s) / 240.0 for p, q, r, s, t in
            zip(a1, c1, bracket_right(c1, a2), bracket_right(c1, c2), bracket_right(a1, c2),
                strict=True)]


def _se3_exp(twist):
    """(unit quaternion, translation) of exp(twist), with the series of ``lie.SE3.exp``."""
    vx, vy, vz, wx, wy, wz = twist
    t2 = wx * wx + wy * wy + wz * wz
    t = math.sqrt(t2)
    if t < 1e-4:
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        half_sinc = 0.5 - t2 / 48.0  # sin(t/2) / t
    else:
        b = (1.0 - math.cos(t)) / t2
        half_sinc = math.sin(0.5 * t) / t
    c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 if t < 1e-2 else (t - math.sin(t)) / (t2 * t)
    cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx  # w x v
    dx, dy, dz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx  # w x (w x v)
    return ((math.cos(0.5 * t), half_sinc * wx, half_sinc * wy, half_sinc * wz),
            (vx + b * cx + c * dx, vy + b * cy + c * dy, vz + b * cz + c * dz))
