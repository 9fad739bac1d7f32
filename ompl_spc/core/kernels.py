"""The Magnus integration of ``magnus.MagnusPieces`` compiled (numba) for SE(3), and SO(3)
through it.

An SPC correction of an SE(3) system integrates a few pieces of a dozen sub-steps many
times; in NumPy that is some forty array operations on small arrays each time, and their
overhead, not the arithmetic, sets the cost.  This loop does the same in compiled code:
the Magnus coefficients from the twists at the nodes, Omega(c), its closed-form exponential
and the product along the sub-steps, for real or complex stretch factors (complex-step
derivatives).  numba is
imported, and the kernel compiled (then cached beside this file), on first use, or before a
correction's budget starts; without numba, or with ``OMPL_SPC_NUMBA=0``, the NumPy path
runs, with the same results to rounding.
"""

from __future__ import annotations

import os

import numpy as np

from .lie import SE3, SO3
from .planar import GL_NODES as _GL_NODES
from .planar import GL_WEIGHTS as _GL_WEIGHTS
from .planar import INTEGRATE as _INTEGRATE
from .planar import TURN_PER_STEP as _PLANAR_TURN

COMPILED = ("SE3", "SO3")  # groups this kernel integrates
_compiled = None  # the compiled ``magnus_se3``, False when it cannot be had


def compiler():
    """numba's ``njit`` as every kernel here is compiled (cached beside this file, no GIL),
    or None: no numba, or ``OMPL_SPC_NUMBA=0``."""
    if os.environ.get("OMPL_SPC_NUMBA", "1") == "0":
        return None
    try:
        from numba import njit
    except ImportError:
        return None
    return njit(cache=True, nogil=True)


def compiled_magnus():
    """The compiled ``magnus_se3`` kernel, or None (no numba, or ``OMPL_SPC_NUMBA=0``)."""
    global _compiled
    if _compiled is None:
        _compiled = False
        compile_ = compiler()
        if compile_ is not None:
            # the kernel calls its helpers by their global names: compile those first
            globals().update(_bracket=compile_(bracket), _omega=compile_(omega))
            _compiled = compile_(magnus_se3)
            _warm_up(_compiled)
    return _compiled or None


def _warm_up(kernel):
    """Compile (or load from the cache) both signatures now, so that the first
    correction's work is not spent compiling."""
    twists = np.zeros((1, 1, 3, 6))
    for stretch in (np.ones(1), np.ones(1, dtype=complex)):
        kernel(twists, np.ones(1), np.ones(1, dtype=np.int64), stretch)


def evaluate(kernel, group, twists, steps, substeps, stretch):
    """End transforms of the pieces as elements of ``group`` (SE3, or SO3 embedded in it
    with zero linear parts), from the twists at the nodes (pieces, sub-steps, 3, dim)."""
    if group is SO3:
        embedded = np.zeros(twists.shape[:-1] + (6,))
        embedded[..., 3:] = twists
        rotation, _ = kernel(embedded, steps, substeps, stretch)
        return SO3(rotation)
    return SE3(*kernel(twists, steps, substeps, stretch))


def bracket(x, y):
    """se(3) bracket [y, x] (right multiplication: ``magnus``) of 6-tuples (v, w)."""
    v1x, v1y, v1z, w1x, w1y, w1z = y
    v2x, v2y, v2z, w2x, w2y, w2z = x
    return (w1y * v2z - w1z * v2y - w2y * v1z + w2z * v1y,
            w1z * v2x - w1x * v2z - w2z * v1x + w2x * v1z,
            w1x * v2y - w1y * v2x - w2x * v1y + w2y * v1x,
            w1y * w2z - w1z * w2y, w1z * w2x - w1x * w2z, w1x * w2y - w1y * w2x)


_bracket = bracket  # the kernel's; its compiled twin once compiled


def omega(c, b1, b2, b3, b4, b5):
    """One entry of Omega(c) = c B1 + c^2 B2 + ... + c^5 B5 (``magnus``)."""
    return c * (b1 + c * (b2 + c * (b3 + c * (b4 + c * b5))))


_omega = omega


def magnus_se3(twists, steps, substeps, stretch):
    """(rotations, translations) of pieces from the twists (v, w) at the three nodes of each
    sub-step (pieces, sub-steps, 3, 6) and the sub-step lengths: the Magnus coefficients of
    ``magnus``, Omega(c), its closed-form exponential (the series of ``lie.SE3.exp`` at small
    angles), composed in order, for real or complex stretch factors."""
    n = substeps.shape[0]
    zero = stretch[0] * 0.0
    rot = np.zeros((n, 3, 3), dtype=stretch.dtype)
    trans = np.zeros((n, 3), dtype=stretch.dtype)
    root = np.sqrt(15.0)
    for i in range(n):
        c = stretch[i]
        h = steps[i]
        r00, r01, r02 = 1.0 + zero, zero, zero
        r10, r11, r12 = zero, 1.0 + zero, zero
        r20, r21, r22 = zero, zero, 1.0 + zero
        t0, t1, t2 = zero, zero, zero
        for step in range(substeps[i]):
            x = twists[i, step]
            a1 = (h * x[1, 0], h * x[1, 1], h * x[1, 2], h * x[1, 3], h * x[1, 4], h * x[1, 5])
            q = root / 3.0 * h
            a2 = (q * (x[2, 0] - x[0, 0]), q * (x[2, 1] - x[0, 1]), q * (x[2, 2] - x[0, 2]),
                  q * (x[2, 3] - x[0, 3]), q * (x[2, 4] - x[0, 4]), q * (x[2, 5] - x[0, 5]))
            q = 10.0 / 3.0 * h
            a3 = (q * (x[2, 0] - 2.0 * x[1, 0] + x[0, 0]), q * (x[2, 1] - 2.0 * x[1, 1] + x[0, 1]),
                  q * (x[2, 2] - 2.0 * x[1, 2] + x[0, 2]), q * (x[2, 3] - 2.0 * x[1, 3] + x[0, 3]),
                  q * (x[2, 4] - 2.0 * x[1, 4] + x[0, 4]), q * (x[2, 5] - 2.0 * x[1, 5] + x[0, 5]))
            k1 = _bracket(a1, a2)
            lead = (-20.0 * a1[0] - a3[0], -20.0 * a1[1] - a3[1], -20.0 * a1[2] - a3[2],
                    -20.0 * a1[3] - a3[3], -20.0 * a1[4] - a3[4], -20.0 * a1[5] - a3[5])
            a13 = _bracket(a1, a3)
            a1k = _bracket(a1, k1)
            b2 = _bracket(lead, a2)
            b3a, b3b = _bracket(lead, a13), _bracket(k1, a2)
            b4a, b4b = _bracket(lead, a1k), _bracket(k1, a13)
            b5 = _bracket(k1, a1k)
            o = (
                _omega(c, a1[0] + a3[0] / 12.0, b2[0] / 240.0, (b3a[0] / -30.0 + b3b[0]) / 240.0,
                       (b4a[0] / -60.0 + b4b[0] / -30.0) / 240.0, b5[0] / -14400.0),
                _omega(c, a1[1] + a3[1] / 12.0, b2[1] / 240.0, (b3a[1] / -30.0 + b3b[1]) / 240.0,
                       (b4a[1] / -60.0 + b4b[1] / -30.0) / 240.0, b5[1] / -14400.0),
                _omega(c, a1[2] + a3[2] / 12.0, b2[2] / 240.0, (b3a[2] / -30.0 + b3b[2]) / 240.0,
                       (b4a[2] / -60.0 + b4b[2] / -30.0) / 240.0, b5[2] / -14400.0),
                _omega(c, a1[3] + a3[3] / 12.0, b2[3] / 240.0, (b3a[3] / -30.0 + b3b[3]) / 240.0,
                       (b4a[3] / -60.0 + b4b[3] / -30.0) / 240.0, b5[3] / -14400.0),
                _omega(c, a1[4] + a3[4] / 12.0, b2[4] / 240.0, (b3a[4] / -30.0 + b3b[4]) / 240.0,
                       (b4a[4] / -60.0 + b4b[4] / -30.0) / 240.0, b5[4] / -14400.0),
                _omega(c, a1[5] + a3[5] / 12.0, b2[5] / 240.0, (b3a[5] / -30.0 + b3b[5]) / 240.0,
                       (b4a[5] / -60.0 + b4b[5] / -30.0) / 240.0, b5[5] / -14400.0))
            vx, vy, vz, wx, wy, wz = o[0], o[1], o[2], o[3], o[4], o[5]
            theta2 = wx * wx + wy * wy + wz * wz
            if abs(theta2) < 1e-8:  # series, as lie.SE3.exp below 1e-4 rad
                ca = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0
                cb = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0
            else:
                theta = np.sqrt(theta2)
                ca = np.sin(theta) / theta
                half = np.sin(0.5 * theta) / theta
                cb = 2.0 * half * half
            if abs(theta2) < 1e-4:
                cc = 1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0
            else:
                theta = np.sqrt(theta2)
                cc = (theta - np.sin(theta)) / (theta2 * theta)
            e00 = 1.0 - cb * (wy * wy + wz * wz)
            e11 = 1.0 - cb * (wx * wx + wz * wz)
            e22 = 1.0 - cb * (wx * wx + wy * wy)
            e01, e10 = -ca * wz + cb * wx * wy, ca * wz + cb * wx * wy
            e02, e20 = ca * wy + cb * wx * wz, -ca * wy + cb * wx * wz
            e12, e21 = -ca * wx + cb * wy * wz, ca * wx + cb * wy * wz
            dot = wx * vx + wy * vy + wz * vz
            keep = 1.0 - cc * theta2
            sx = keep * vx + cb * (wy * vz - wz * vy) + cc * dot * wx
            sy = keep * vy + cb * (wz * vx - wx * vz) + cc * dot * wy
            sz = keep * vz + cb * (wx * vy - wy * vx) + cc * dot * wz
            t0 = t0 + r00 * sx + r01 * sy + r02 * sz
            t1 = t1 + r10 * sx + r11 * sy + r12 * sz
            t2 = t2 + r20 * sx + r21 * sy + r22 * sz
            r00, r01, r02 = (r00 * e00 + r01 * e10 + r02 * e20, r00 * e01 + r01 * e11 + r02 * e21,
                             r00 * e02 + r01 * e12 + r02 * e22)
            r10, r11, r12 = (r10 * e00 + r11 * e10 + r12 * e20, r10 * e01 + r11 * e11 + r12 * e21,
                             r10 * e02 + r11 * e12 + r12 * e22)
            r20, r21, r22 = (r20 * e00 + r21 * e10 + r22 * e20, r20 * e01 + r21 * e11 + r22 * e21,
                             r20 * e02 + r21 * e12 + r22 * e22)
        rot[i, 0, 0], rot[i, 0, 1], rot[i, 0, 2] = r00, r01, r02
        rot[i, 1, 0], rot[i, 1, 1], rot[i, 1, 2] = r10, r11, r12
        rot[i, 2, 0], rot[i, 2, 1], rot[i, 2, 2] = r20, r21, r22
        trans[i, 0], trans[i, 1], trans[i, 2] = t0, t1, t2
    return rot, trans


# --- one piece of a built-in in plain floats: the OMPL propagator's step ---------------------
# The built-ins' twists (``robots``) in scalar form, by kind; ``bridge.propagator`` picks the
# kind by the built-in's identity and its tests hold these against the vectorised twists.
CAR, SEGWAY, STEERED = 0, 1, 2  # planar kinds: turn (omega + bias) v, omega + bias, v tan(phi) / L
_flows = {}  # name -> compiled flow kernel (False when it cannot be had)
# Magnus's three Gauss-Legendre nodes and sub-step amount (``magnus`` takes them from here, so
# that the compiled needle flow and the NumPy path share them without an import cycle)
_ROOT = np.sqrt(15.0)
MAGNUS_NODES = np.array([0.5 - _ROOT / 10.0, 0.5, 0.5 + _ROOT / 10.0])
MAGNUS_TURN_PER_STEP = 0.25  # (rotation rate + speed + sqrt of the twist's rate) * duration, c = 1
_NODES = _NEEDLE_TURN = None  # set on compiling


def compiled_flow(name):
    """The compiled one-piece kernel ``"planar"`` (``planar_flow``) or ``"needle"``
    (``needle_flow``), or None (no numba, or ``OMPL_SPC_NUMBA=0``)."""
    if name not in _flows:
        _flows[name] = False
        magnus = compiled_magnus()  # None without numba
        if magnus is None:
            return None
        compile_ = compiler()
        if name == "planar":
            globals()["_planar_rates"] = compile_(planar_rates)
            _flows[name] = compile_(planar_flow)
            _flows[name](CAR, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.1, 0.1, 1.0)
        else:
            globals().update(_NODES=MAGNUS_NODES, _NEEDLE_TURN=MAGNUS_TURN_PER_STEP,
                             _magnus=magnus)
            _flows[name] = compile_(needle_flow)
            _flows[name](0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.1, 0.1, 1.0, 1.0)
    return _flows[name] or None


MAX_FLOW_STEPS = 1e4  # sub-steps (thousands of rad) past which the kernels decline


def planar_rates(kind, p0, p1, p2, v, w):
    """(forward speed, turn rate) of a planar built-in's twist (speed, 0, turn) at base (v, w):
    p = (speed_scale, turn_scale, turn_bias), or (speed_scale, turn_scale, wheelbase)."""
    speed = p0 * v
    if kind == CAR:
        return speed, p1 * (w + p2) * speed
    if kind == SEGWAY:
        return speed, p1 * w + p2
    return speed, p1 * speed * np.tan(w) / p2


_planar_rates = planar_rates  # the kernels'; its compiled twin once compiled
_magnus = magnus_se3


def planar_flow(kind, p0, p1, p2, v0, w0, a, rho, d, x, y, theta):
    """(x, y, theta, ok) at the end of one piece from the pose (x, y, theta): the rules of
    ``planar.PlanarPieces.flow`` (its probes, sub-steps, nodes and heading polynomial) for
    a twist (speed, 0, turn) of ``planar_rates``; ok False past ``MAX_FLOW_STEPS``."""
    peak = 0.0
    for p in range(9):
        t = d * (p / 8.0)
        peak = max(peak, abs(_planar_rates(kind, p0, p1, p2, v0 + a * t, w0 + rho * t)[1]))
    amount = peak * d / _PLANAR_TURN
    if not amount < MAX_FLOW_STEPS:
        return x, y, theta, False
    steps = max(1, int(np.ceil(amount)))
    h = d / steps
    speeds = np.empty(8)
    turns = np.empty(8)
    px, py, before = 0.0, 0.0, 0.0
    for s in range(steps):
        step_turn = 0.0
        for j in range(8):
            t = h * (s + _GL_NODES[j])
            speeds[j], turns[j] = _planar_rates(kind, p0, p1, p2, v0 + a * t, w0 + rho * t)
            step_turn += turns[j] * _GL_WEIGHTS[j]
        for j in range(8):
            row = _INTEGRATE[j]
            heading = 0.0
            for i in range(8):
                heading += turns[i] * row[i]
            heading = h * heading + before
            weight = speeds[j] * (h * _GL_WEIGHTS[j])
            px += weight * np.cos(heading)
            py += weight * np.sin(heading)
        before += h * step_turn
    c, s_ = np.cos(theta), np.sin(theta)
    return x + c * px - s_ * py, y + s_ * px + c * py, theta + before, True


def needle_flow(px, py, pz, qw, qx, qy, qz, v0, w0, a, rho, d, kappa):
    """(position, quaternion (w, x, y, z), ok) at the end of one needle piece (twist (0, 0,
    v, kappa v, 0, omega)) from the pose (p, q): the rules of ``magnus.MagnusPieces.flow``
    (probes, sub-steps, nodes, the Magnus kernel) and the start composed as ``SE3.compose``
    then ``SO3.floats``; ok False past ``MAX_FLOW_STEPS``."""
    spacing = d / 8.0
    angular = linear = change = 0.0
    lw0 = lw1 = 0.0
    for p in range(9):
        t = d * (p / 8.0)
        v, w = v0 + a * t, w0 + rho * t
        wx = kappa * v
        angular = max(angular, np.sqrt(wx * wx + w * w))
        linear = max(linear, np.sqrt(v * v))
        if p:
            change = max(change, abs(wx - lw0) + abs(w - lw1))
        lw0, lw1 = wx, w
    turning = change / spacing if spacing > 0 else 0.0
    amount = (angular + linear + np.sqrt(turning)) * d / _NEEDLE_TURN
    if not amount < MAX_FLOW_STEPS:
        return px, py, pz, qw, qx, qy, qz, False
    steps = max(1, int(np.ceil(amount)))
    h = d / steps
    twists = np.zeros((1, steps, 3, 6))
    for s in range(steps):
        for j in range(3):
            t = h * (s + _NODES[j])
            v = v0 + a * t
            twists[0, s, j, 2] = v
            twists[0, s, j, 3] = kappa * v
            twists[0, s, j, 5] = w0 + rho * t
    rot, trans = _magnus(twists, np.full(1, h), np.full(1, steps), np.ones(1))
    n = np.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    r = np.empty((3, 3))
    r[0, 0], r[0, 1], r[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r[1, 0], r[1, 1], r[1, 2] = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r[2, 0], r[2, 1], r[2, 2] = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    m = r @ rot[0]
    t0, t1, t2 = trans[0, 0], trans[0, 1], trans[0, 2]
    ex = px + r[0, 0] * t0 + r[0, 1] * t1 + r[0, 2] * t2
    ey = py + r[1, 0] * t0 + r[1, 1] * t1 + r[1, 2] * t2
    ez = pz + r[2, 0] * t0 + r[2, 1] * t1 + r[2, 2] * t2
    trace = m[0, 0] + m[1, 1] + m[2, 2]  # Shepperd's method, as ``_maths.quaternion_floats``
    if trace > 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        return (ex, ey, ez, 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s,
                (m[1, 0] - m[0, 1]) / s, True)
    if m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        return (ex, ey, ez, (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s,
                (m[0, 2] + m[2, 0]) / s, True)
    if m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        return (ex, ey, ez, (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s,
                (m[1, 2] + m[2, 1]) / s, True)
    s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
    return (ex, ey, ez, (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s,
            (m[1, 2] + m[2, 1]) / s, 0.25 * s, True)


# --- chains of stretched SE(3) pieces: SPC's final pose and its Jacobian -------------------
def compiled_chain():
    """The compiled ``se3_chain``, or None (no numba, or ``OMPL_SPC_NUMBA=0``)."""
    if "chain" not in _flows:
        _flows["chain"] = False
        magnus = compiled_magnus()
        if magnus is None:
            return None
        compile_ = compiler()
        globals().update(_magnus=magnus, _product=compile_(product))
        _flows["chain"] = compile_(se3_chain)
        gaps = np.broadcast_to(np.eye(4), (2, 4, 4)).copy()
        for derivative in (False, True):
            _flows["chain"](np.zeros((1, 1, 3, 6)), np.ones(1), np.ones(1, dtype=np.int64),
                            np.ones(1), gaps, derivative, 1e-30)
    return _flows["chain"] or None


def product(a, b):
    """a @ b of 4 x 4 rigid motions (the last row 0 0 0 1) in a plain loop."""
    out = np.zeros((4, 4))
    for i in range(3):
        for j in range(4):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
        out[i, 3] += a[i, 3]
    out[3, 3] = 1.0
    return out


_product = product


def se3_chain(twists, steps, substeps, stretch, gaps, derivative, complex_step):
    """(final pose G_0 s_1(c_1) G_1 ... s_k(c_k) G_k (4, 4), d(final)/dc as body twists at the
    final pose (6, k), zero without ``derivative``) from the stretched pieces' twists at the
    nodes (as ``magnus_se3``) and the gaps G_j (k + 1, 4, 4): the generic ``StretchModel``
    (the pieces' derivatives by the complex step, carried to the end by the adjoint of the
    tail after them) in one call."""
    k = stretch.shape[0]
    body = np.zeros((k, 6))
    pieces = np.zeros((k, 4, 4))
    if derivative:
        rot, trans = _magnus(twists, steps, substeps, stretch + 1j * complex_step)
        for j in range(k):
            for a in range(3):  # body twist (R^T dt, vee(R^T dR)) of the piece
                body[j, a] = (rot[j, 0, a].real * trans[j, 0].imag + rot[j, 1, a].real *
                              trans[j, 1].imag + rot[j, 2, a].real * trans[j, 2].imag) / \
                    complex_step
            for a, (row, col) in enumerate(((2, 1), (0, 2), (1, 0))):
                body[j, 3 + a] = (rot[j, 0, row].real * rot[j, 0, col].imag + rot[j, 1, row].real *
                                  rot[j, 1, col].imag + rot[j, 2, row].real *
                                  rot[j, 2, col].imag) / complex_step
            for a in range(3):
                for b in range(3):
                    pieces[j, a, b] = rot[j, a, b].real
                pieces[j, a, 3] = trans[j, a].real
            pieces[j, 3, 3] = 1.0
    else:
        rot, trans = _magnus(twists, steps, substeps, stretch)
        for j in range(k):
            pieces[j, :3, :3] = rot[j]
            pieces[j, :3, 3] = trans[j]
            pieces[j, 3, 3] = 1.0
    columns = np.zeros((6, k))
    after = np.eye(4)
    for j in range(k - 1, -1, -1):
        tail = _product(gaps[j + 1], after)  # G_j s_{j+1} ... G_k
        if derivative:  # Ad(tail^-1) of the body twist (v, w): (R^T (w x t + v), R^T w)
            v0, v1, v2, w0, w1, w2 = body[j, 0], body[j, 1], body[j, 2], body[j, 3], \
                body[j, 4], body[j, 5]
            t0, t1, t2 = tail[0, 3], tail[1, 3], tail[2, 3]
            u0, u1, u2 = w1 * t2 - w2 * t1 + v0, w2 * t0 - w0 * t2 + v1, w0 * t1 - w1 * t0 + v2
            for a in range(3):
                columns[a, j] = tail[0, a] * u0 + tail[1, a] * u1 + tail[2, a] * u2
                columns[3 + a, j] = tail[0, a] * w0 + tail[1, a] * w1 + tail[2, a] * w2
        after = _product(pieces[j], tail)
    return _product(gaps[0], after), columns
