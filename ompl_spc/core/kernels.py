"""The needle's piece integration compiled (numba): the arithmetic of ``NeedlePieces``.

A needle correction integrates a few pieces of a dozen Magnus sub-steps many times; in
NumPy that is some forty array operations on small arrays each time, and their overhead,
not the arithmetic, sets the cost.  This loop does the same in compiled code, 5-15x
faster on a correction's pieces and about 2x on a whole correction (``benchmarks/
integration.py``, ``benchmarks/correct.py``).  The planar pieces stay in NumPy: compiled,
a car correction was measured no faster.  numba is imported, and the kernel compiled
(then cached beside this file), on the first needle integration, or before a needle
correction's budget starts; without numba, or with
``OMPL_SPC_NUMBA=0``, the NumPy path runs, with the same results to rounding.
"""

from __future__ import annotations

import os

import numpy as np

_compiled = None  # the compiled ``needle``, False when it cannot be had


def compiled_needle():
    """The compiled ``needle`` kernel, or None (no numba, or ``OMPL_SPC_NUMBA=0``)."""
    global _compiled
    if _compiled is None:
        _compiled = False
        if os.environ.get("OMPL_SPC_NUMBA", "1") != "0":
            try:
                from numba import njit
            except ImportError:
                return None
            compile_ = njit(cache=True, nogil=True)
            # the kernel calls its helpers by their global names: compile those first
            globals().update(_bracket_right=compile_(bracket_right), _omega=compile_(_omega))
            _compiled = compile_(needle)
            _warm_up(_compiled)
    return _compiled or None


def _warm_up(kernel):
    """Compile (or load from the cache) both signatures now, so that the first
    correction's time budget is not spent compiling."""
    base0 = np.zeros((1, 2))
    controls = np.ones((1, 2))
    for stretch in (np.ones(1), np.ones(1, dtype=complex)):
        kernel(base0, controls, np.ones(1), np.ones(1, dtype=np.int64), 1.0, stretch)


def bracket_right(x, y):
    """se(3) bracket [y, x] (right-multiplication Magnus series) of 6-tuples (v, w), in
    plain float arithmetic (the propagator's too)."""
    v1x, v1y, v1z, w1x, w1y, w1z = y
    v2x, v2y, v2z, w2x, w2y, w2z = x
    return (w1y * v2z - w1z * v2y - w2y * v1z + w2z * v1y,
            w1z * v2x - w1x * v2z - w2z * v1x + w2x * v1z,
            w1x * v2y - w1y * v2x - w2x * v1y + w2y * v1x,
            w1y * w2z - w1z * w2y, w1z * w2x - w1x * w2z, w1x * w2y - w1y * w2x)


_bracket_right = bracket_right  # the needle kernel's; its compiled twin once compiled


def _omega(c, b1, c1, b3, b4, b5):
    """One entry of Omega(c) = c B1 + c^2 B2 + ... + c^5 B5 (``NeedlePieces``)."""
    return c * (b1 + c * (c1 / -12.0 + c * (b3 / 240.0 + c * (b4 / -12.0 + c * (b5 / 240.0)))))


def needle(base0, controls, durations, substeps, curvature, stretch):
    """End transforms (rotations, translations) of needle pieces at stretch factors
    (real or complex, for complex-step derivatives): the 6th-order Magnus steps of
    ``NeedlePieces``, composed in order."""
    n = durations.shape[0]
    zero = stretch[0] * 0.0
    rot = np.zeros((n, 3, 3), dtype=stretch.dtype)
    trans = np.zeros((n, 3), dtype=stretch.dtype)
    k = curvature
    for i in range(n):
        c = stretch[i]
        h = durations[i] / substeps[i]
        a, rho = controls[i, 0], controls[i, 1]
        a2 = (0.0, 0.0, h * h * a, h * h * k * a, 0.0, h * h * rho)
        r00, r01, r02 = 1.0 + zero, zero, zero
        r10, r11, r12 = zero, 1.0 + zero, zero
        r20, r21, r22 = zero, zero, 1.0 + zero
        t0, t1, t2 = zero, zero, zero
        for step in range(substeps[i]):
            tau = h * (step + 0.5)
            v = base0[i, 0] + a * tau
            a1 = (0.0, 0.0, h * v, h * k * v, 0.0, h * (base0[i, 1] + rho * tau))
            c1 = _bracket_right(a1, a2)
            b2 = _bracket_right(a1, c1)
            c2 = (b2[0] / -60.0, b2[1] / -60.0, b2[2] / -60.0, b2[3] / -60.0, b2[4] / -60.0,
                  b2[5] / -60.0)
            b3 = _bracket_right(c1, a2)
            b4 = _bracket_right(a1, c2)
            b5 = _bracket_right(c1, c2)
            vx = _omega(c, a1[0], c1[0], b3[0], b4[0], b5[0])
            vy = _omega(c, a1[1], c1[1], b3[1], b4[1], b5[1])
            vz = _omega(c, a1[2], c1[2], b3[2], b4[2], b5[2])
            wx = _omega(c, a1[3], c1[3], b3[3], b4[3], b5[3])
            wy = _omega(c, a1[4], c1[4], b3[4], b4[4], b5[4])
            wz = _omega(c, a1[5], c1[5], b3[5], b4[5], b5[5])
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
