"""Robot-obstacle distances between primitives in closed form (NumPy), many states at once.

FCL answers one pair per call, which dominated the cost of checking paths near obstacles;
and its GJK distances are wrong for some primitive pairs (two boxes: fcl issue 508; a box
and a cylinder).  ``tests/test_scene.py`` holds these against FCL and exact geometry.
"""

from __future__ import annotations

import numpy as np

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
