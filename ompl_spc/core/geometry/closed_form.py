"""Robot-obstacle distances between primitives in closed form (NumPy), many states at once.

FCL answers one pair per call, which dominated the cost of checking paths near obstacles;
and its GJK distances are wrong for some primitive pairs (two boxes: fcl issue 508; a box
and a cylinder).  ``tests/test_scene.py`` holds these against FCL and exact geometry.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import compiler
from .shapes import Shape

_CORNERS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


class ClosedForm:
    """Robot-obstacle distances of many states at once, in closed form (NumPy), for the
    margins of ``first_collision``: FCL answers one pair per call, which dominated the cost
    of checking paths near obstacles.  A distance <= 0 means contact; inside is -1 (FCL's
    convention).  Planar: rectangles (separating axes for overlap, nearest corners for the
    distance of disjoint ones) and circles; spatial: a point or sphere against spheres and
    rotated boxes.  Pairs (state, obstacle) are evaluated only where they can be the
    nearest.  ``tests/test_scene.py`` holds them against FCL."""

    def __init__(self, dim, robot: Shape, obstacles):
        self.dim = dim
        self.robot = robot
        self.planar_box = dim == 2 and robot.type == "box"
        self.robot_radius = robot.radius if robot.type in ("sphere", "circle") else 0.0
        self.round = np.array([o.type in ("circle", "sphere") for o in obstacles], dtype=bool)
        self.centers = np.array([o.center for o in obstacles]).reshape(-1, dim)
        self.radii = np.array([o.radius if o.radius is not None else 0.0 for o in obstacles])
        self.halves = np.array([o.size / 2 if o.type == "box" else np.zeros(dim)
                                for o in obstacles]).reshape(-1, dim)
        self.rotations = np.array([o.rotation(dim) for o in obstacles]).reshape(-1, dim, dim)

    def margins(self, pos, rot, bounding, exact):
        """Per state, the distance to the nearest obstacle (``exact``) or its lower bound
        from the centre distances less ``bounding`` (the part's bounding radius), by the
        compiled kernel; None where it cannot run (no numba, or not a planar scene)."""
        kernel = _compiled() if self.dim == 2 else None
        if kernel is None:
            return None
        if not len(self.round):
            return np.full(len(pos), np.inf)
        return kernel(np.ascontiguousarray(pos, dtype=float),
                      np.ascontiguousarray(rot[:, 0, 0]), np.ascontiguousarray(rot[:, 1, 0]),
                      self.centers, self.rotations[:, 0, 0].copy(),
                      self.rotations[:, 1, 0].copy(), self.halves, self.radii, self.round,
                      self.planar_box, self.robot.size / 2 if self.planar_box else np.zeros(2),
                      float(self.robot_radius), float(bounding), exact)

    def centre_distances(self, pos):
        """(N, M) distances from points (the robot's centre) to the obstacles; an upper
        bound of the robot's distance, and, less its bounding radius, a lower bound."""
        local = np.einsum("nmj,mji->nmi", pos[:, None] - self.centers[None], self.rotations)
        return np.where(self.round, np.linalg.norm(local, axis=-1) - self.radii,
                        _outside(local, self.halves[None]))

    def nearest(self, pos, rot, lower, upper):
        """Distance from each state to its nearest obstacle, given lower bounds (N, M) of
        every pair and an upper bound (N,) of the nearest: pairs whose lower bound exceeds
        it cannot be the nearest and are skipped."""
        n, m = np.nonzero(lower <= upper[:, None])
        out = np.full(lower.shape, np.inf)
        out[n, m] = self.pairs(pos[n], rot[n], m)
        return out.min(axis=1, initial=np.inf)

    def distances(self, pos, rot):
        """(N, M) distances from the robot at ``pos`` (N, dim) with FCL rotations ``rot``
        (N, 3, 3) to every obstacle."""
        n, m = np.indices((len(pos), len(self.round))).reshape(2, -1)
        return self.pairs(pos[n], rot[n], m).reshape(len(pos), len(self.round))

    def pairs(self, pos, rot, m):
        """Distances of the robot at ``pos``, ``rot`` (P rows) to obstacles ``m`` (P,)."""
        out = np.empty(len(m))
        round_ = self.round[m]
        if np.any(round_):
            out[round_] = self._to_round(pos[round_], rot[round_], m[round_])
        if not np.all(round_):
            box = ~round_
            out[box] = self._to_box(pos[box], rot[box], m[box])
        return out

    def _to_round(self, pos, rot, m):
        if self.planar_box:  # the circle's centre in the robot's frame
            local = np.einsum("pj,pji->pi", self.centers[m] - pos, rot[:, :2, :2])
            return _outside(local, self.robot.size / 2) - self.radii[m]
        return np.linalg.norm(pos - self.centers[m], axis=-1) - self.radii[m] - \
            self.robot_radius

    def _to_box(self, pos, rot, m):
        box_axes = self.rotations[m]  # columns: the box's axes
        half = self.halves[m]
        if not self.planar_box:  # a point or sphere: its centre in the box's frame
            local = np.einsum("pj,pji->pi", pos - self.centers[m], box_axes)
            return _outside(local, half) - self.robot_radius
        robot_half = self.robot.size / 2
        robot_axes = rot[:, :2, :2]
        offset = self.centers[m] - pos
        separated = np.zeros(len(m), dtype=bool)
        for axis in (robot_axes[..., 0], robot_axes[..., 1], box_axes[..., 0],
                     box_axes[..., 1]):  # separating axes of two rectangles
            reach = (robot_half[0] * np.abs(_dot(axis, robot_axes[..., 0]))
                     + robot_half[1] * np.abs(_dot(axis, robot_axes[..., 1]))
                     + half[:, 0] * np.abs(_dot(axis, box_axes[..., 0]))
                     + half[:, 1] * np.abs(_dot(axis, box_axes[..., 1])))
            separated |= np.abs(_dot(offset, axis)) > reach
        # disjoint convex polygons are nearest at a corner of one of them
        robot_corners = pos[:, None] + np.einsum("kj,pij->pki", _CORNERS * robot_half,
                                                 robot_axes)
        first = _outside(np.einsum("pkj,pji->pki", robot_corners - self.centers[m][:, None],
                                   box_axes), half[:, None]).min(axis=1)
        box_corners = self.centers[m][:, None] + np.einsum("pkj,pij->pki",
                                                           _CORNERS * half[:, None], box_axes)
        second = _outside(np.einsum("pkj,pji->pki", box_corners - pos[:, None], robot_axes),
                          robot_half).min(axis=1)
        return np.where(separated, np.minimum(first, second), -1.0)


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _outside(local, half):
    """Distance from points (in a box's frame) to the box (half sizes ``half``), -1 inside."""
    excess = np.abs(local) - half
    distance = np.linalg.norm(np.maximum(excess, 0.0), axis=-1)
    return np.where(np.all(excess < 0, axis=-1), -1.0, distance)


def corner_distance(center, rot, half, other_center, other_rot, other_half):
    """Distance from the corners of one rectangle to another.  The smaller of the two ways
    round is the distance of disjoint rectangles: disjoint convex polygons are nearest at a
    vertex of one of them."""
    corners = center + (_CORNERS * half) @ rot.T
    local = (corners - other_center) @ other_rot
    return float(np.min(np.linalg.norm(np.maximum(np.abs(local) - other_half, 0), axis=1)))


# --- the compiled narrow phase ---------------------------------------------------------
# The NumPy closed forms above spend their time in the overhead of some forty small array
# operations per query, not in arithmetic; a whole-path check asks a dozen such queries.
# ``planar_nearest`` does the same arithmetic for every state and obstacle in one compiled
# loop (numba, compiled on first use and cached beside this file).  Without numba, or with
# ``OMPL_SPC_NUMBA=0``, the NumPy forms run, with the same results to rounding
# (``benchmarks/collision.py`` compares them).

_kernel = None  # the compiled ``planar_nearest``; False when it cannot be had
_enabled = True  # ``use_compiled``'s switch; ``compiler()`` reads ``OMPL_SPC_NUMBA``


def compiled_available() -> bool:
    """True when the compiled narrow phase can run (numba importable, not switched off)."""
    return _compiled() is not None


def use_compiled(flag: bool):
    """Switch the compiled narrow phase on or off (for ``benchmarks/collision.py``)."""
    global _enabled
    _enabled = bool(flag)


def _compiled():
    global _kernel
    if not _enabled:
        return None
    if _kernel is None:
        _kernel = False
        compile_ = compiler()
        if compile_ is None:
            return None
        globals().update(_outside_2d=compile_(_outside_py), _box_box=compile_(_box_box_py))
        _kernel = compile_(planar_nearest)
    return _kernel or None


def _outside_py(x, y, hx, hy):
    """``_outside`` of one point (x, y) in a box's frame."""
    ex, ey = abs(x) - hx, abs(y) - hy
    if ex < 0 and ey < 0:
        return -1.0
    return math.hypot(max(ex, 0.0), max(ey, 0.0))


def _box_box_py(px, py, c, s, rhx, rhy, ox, oy, oc, os_, hx, hy):
    """``ClosedForm._to_box`` of one planar pair: the robot rectangle at (px, py) turned by
    (c, s) = (cos, sin), half sizes (rhx, rhy); the obstacle's at (ox, oy), (oc, os_), (hx,
    hy).  Separating axes, then the nearest corners; -1 when they overlap."""
    dx, dy = ox - px, oy - py
    axes = ((c, s), (-s, c), (oc, os_), (-os_, oc))
    for ax, ay in axes:
        reach = (rhx * abs(ax * c + ay * s) + rhy * abs(-ax * s + ay * c)
                 + hx * abs(ax * oc + ay * os_) + hy * abs(-ax * os_ + ay * oc))
        if abs(dx * ax + dy * ay) > reach:
            break
    else:
        return -1.0
    best = np.inf
    for sx, sy in ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)):
        # a robot corner in the obstacle's frame
        wx = px + sx * rhx * c - sy * rhy * s - ox
        wy = py + sx * rhx * s + sy * rhy * c - oy
        best = min(best, _outside_2d(wx * oc + wy * os_, -wx * os_ + wy * oc, hx, hy))
        # an obstacle corner in the robot's frame
        wx = ox + sx * hx * oc - sy * hy * os_ - px
        wy = oy + sx * hx * os_ + sy * hy * oc - py
        best = min(best, _outside_2d(wx * c + wy * s, -wx * s + wy * c, rhx, rhy))
    return best


_outside_2d = _outside_py  # the kernel's helpers; their compiled twins once compiled
_box_box = _box_box_py


def planar_nearest(pos, cos, sin, centers, ocos, osin, halves, radii, round_, robot_box,
                   robot_half, robot_radius, bounding, exact):
    """Per state (N,), the distance from the robot to its nearest obstacle (``exact``) or
    the lower bound of ``Scene._margins`` (centre distances less the bounding radius).
    Exact: only obstacles whose lower bound is below the least centre distance (an upper
    bound: the robot holds its centre) can be the nearest, as in ``ClosedForm.nearest``."""
    n, m = pos.shape[0], centers.shape[0]
    out = np.full(n, np.inf)
    centre = np.empty(m)
    for i in range(n):
        px, py = pos[i, 0], pos[i, 1]
        upper = np.inf
        for j in range(m):
            dx, dy = px - centers[j, 0], py - centers[j, 1]
            if round_[j]:
                d = math.hypot(dx, dy) - radii[j]
            else:
                d = _outside_2d(dx * ocos[j] + dy * osin[j], -dx * osin[j] + dy * ocos[j],
                                halves[j, 0], halves[j, 1])
            centre[j] = d
            upper = min(upper, d)
        if not exact:
            out[i] = upper - bounding
            continue
        best = np.inf
        for j in range(m):
            if centre[j] - bounding > upper:
                continue
            c, s = cos[i], sin[i]
            if round_[j]:
                if robot_box:
                    dx, dy = centers[j, 0] - px, centers[j, 1] - py
                    d = _outside_2d(dx * c + dy * s, -dx * s + dy * c, robot_half[0],
                                    robot_half[1]) - radii[j]
                else:
                    d = math.hypot(px - centers[j, 0], py - centers[j, 1]) - radii[j] \
                        - robot_radius
            elif robot_box:
                d = _box_box(px, py, c, s, robot_half[0], robot_half[1], centers[j, 0],
                             centers[j, 1], ocos[j], osin[j], halves[j, 0], halves[j, 1])
            else:
                d = centre[j] - robot_radius
            best = min(best, d)
        out[i] = best
    return out
