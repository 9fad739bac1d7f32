"""SE(2), rigid motions of the plane: ``params = (..., 3)`` = (x, y, theta)."""

from __future__ import annotations

import math

import numpy as np

from ._maths import one_minus_cos_over2, pack, parts, sin_over, wrap_angle
from .group import LieGroup


class SE2(LieGroup):
    """Twists (vx, vy, omega): body-frame velocity, turn rate.  theta is kept unwrapped by
    ``compose`` so that the heading along a path stays continuous."""

    name = "SE2"
    dim = 3
    position_dim = 2
    rotation_dim = 1
    matrix_dim = 3
    linear = slice(0, 2)
    angular = slice(2, 3)
    FIELDS = (("x", None), ("y", None), ("theta", None))
    ORIENTATION_FIELD = "theta"
    _TRAILING = (1,)

    def __init__(self, params):
        self.params = np.asarray(params)

    def _arrays(self):
        return (self.params,)

    @classmethod
    def identity(cls, batch=()):
        return cls(np.zeros(tuple(batch) + (3,)))

    @property
    def translation(self):
        return self.params[..., :2]

    @property
    def theta(self):
        return self.params[..., 2]

    def orientation_matrix(self):
        c, s = np.cos(self.theta), np.sin(self.theta)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)

    @classmethod
    def from_matrix(cls, m):
        m = np.asarray(m)
        return cls(np.stack([m[..., 0, 2], m[..., 1, 2], np.arctan2(m[..., 1, 0], m[..., 0, 0])],
                            -1))

    @staticmethod
    def hat(twist):
        """se(2) matrix of a twist (vx, vy, w)."""
        twist = np.asarray(twist)
        m = np.zeros(twist.shape[:-1] + (3, 3), dtype=twist.dtype)
        m[..., 0, 1], m[..., 1, 0] = -twist[..., 2], twist[..., 2]
        m[..., :2, 2] = twist[..., :2]
        return m

    @staticmethod
    def vee(m):
        return np.stack([m[..., 0, 2], m[..., 1, 2], m[..., 1, 0]], -1)

    def matrix(self):
        m = np.zeros(self.params.shape[:-1] + (3, 3), dtype=self.params.dtype)
        c, s = np.cos(self.params[..., 2]), np.sin(self.params[..., 2])
        m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1] = c, -s, s, c
        m[..., 0, 2], m[..., 1, 2] = self.params[..., 0], self.params[..., 1]
        m[..., 2, 2] = 1.0
        return m

    def compose(self, other: SE2) -> SE2:
        x1, y1, t1 = parts(self.params)
        x2, y2, t2 = parts(other.params)
        c, s = np.cos(t1), np.sin(t1)
        return SE2(pack(x1 + c * x2 - s * y2, y1 + s * x2 + c * y2, t1 + t2))

    def inverse(self) -> SE2:
        x, y, t = parts(self.params)
        c, s = np.cos(t), np.sin(t)
        return SE2(pack(-c * x - s * y, s * x - c * y, -t))

    def act(self, points):
        """Apply to points ``(..., 2)``."""
        points = np.asarray(points)
        return np.einsum("...ij,...j->...i", self.orientation_matrix(), points) + self.translation

    @classmethod
    def exp(cls, twist) -> SE2:
        vx, vy, w = parts(twist)
        a, b = sin_over(w), one_minus_cos_over2(w) * w
        return cls(pack(a * vx - b * vy, b * vx + a * vy, w))

    def log(self):
        """Twist with the angle wrapped to [-pi, pi)."""
        x, y, t = parts(self.params)
        w = wrap_angle(t)
        a, b = sin_over(w), one_minus_cos_over2(w) * w
        det = a * a + b * b
        return pack((a * x + b * y) / det, (-b * x + a * y) / det, w)

    def adjoint(self):
        """Matrix ``Ad`` with ``Ad @ xi == vee(g hat(xi) g^-1)``."""
        x, y, _ = parts(self.params)
        ad = np.zeros(self.params.shape[:-1] + (3, 3))
        ad[..., :2, :2] = self.orientation_matrix()
        ad[..., 0, 2] = y
        ad[..., 1, 2] = -x
        ad[..., 2, 2] = 1.0
        return ad

    @staticmethod
    def bracket(xi, eta):
        """Lie bracket [xi, eta] of se(2) twists."""
        xi, eta = np.asarray(xi), np.asarray(eta)
        vx1, vy1, w1 = parts(xi)
        vx2, vy2, w2 = parts(eta)
        return pack(-w1 * vy2 + w2 * vy1, w1 * vx2 - w2 * vx1, np.zeros_like(w1 * w2))

    @classmethod
    def cumulative(cls, elements: SE2) -> SE2:
        """Prefix products ``g_0, g_0 g_1, ..., g_0 ... g_{n-1}`` along axis 0 (closed form)."""
        x, y, t = parts(elements.params)
        heading = np.cumsum(t, axis=0)
        before = heading - t
        c, s = np.cos(before), np.sin(before)
        px = np.cumsum(c * x - s * y, axis=0)
        py = np.cumsum(s * x + c * y, axis=0)
        return cls(pack(px, py, heading))

    def distance(self, other: SE2):
        """(position error, orientation error) between two poses."""
        d = np.real(self.params - other.params)
        return np.hypot(d[..., 0], d[..., 1]), np.abs(wrap_angle(d[..., 2]))

    @classmethod
    def random(cls, rng, low, high, size=()):
        """Positions uniform in [low, high], headings uniform."""
        shape = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        position = rng.uniform(low, high, shape + (2,))
        return cls(np.concatenate([position, cls.random_orientation(rng, shape).params[..., 2:]],
                                  -1))

    @classmethod
    def random_orientation(cls, rng, size=()):
        """Uniform headings at the origin."""
        shape = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
        heading = rng.uniform(-np.pi, np.pi, shape)
        return cls(np.stack([np.zeros_like(heading), np.zeros_like(heading), heading], -1))

    def world_velocity(self, twist):
        """World-frame velocity of the body origin under a body twist."""
        return np.einsum("...ij,...j->...i", self.orientation_matrix(), np.asarray(twist)[..., :2])

    def features(self):
        """(positions, heading vectors (cos, sin)): Euclidean distances between features are
        chordal distances of the poses."""
        theta = np.real(self.theta)
        return np.real(self.translation), np.stack([np.cos(theta), np.sin(theta)], -1)

    # --- coordinates ------------------------------------------------------------------------
    def to_fields(self) -> dict:
        x, y, theta = (float(t) for t in np.real(np.reshape(self.params, 3)))
        return {"x": x, "y": y, "theta": theta}

    @classmethod
    def from_fields(cls, fields: dict) -> SE2:
        """From checked coordinates; a missing theta is 0."""
        return cls(np.array([fields["x"], fields["y"], fields.get("theta", 0.0)], dtype=float))

    def floats(self):
        x, y, theta = np.real(np.reshape(self.params, 3)).tolist()
        return (x, y), (theta,)

    @classmethod
    def residual(cls, final, goal, orientation=True):
        """``LieGroup.residual`` in plain floats (a Newton step's 3 x 3: NumPy's per-call
        overhead would be the cost)."""
        (f00, _, fx), (f10, _, fy), _ = np.real(final).tolist()
        (g00, _, gx), (g10, _, gy), _ = goal.tolist()
        if not orientation:
            return np.array([fx - gx, fy - gy])
        return np.array([fx - gx, fy - gy,
                         math.atan2(g00 * f10 - g10 * f00, g00 * f00 + g10 * f10)])

    @classmethod
    def residual_jacobian(cls, final, body_columns, residual=None, orientation=True):
        """``LieGroup.residual_jacobian``: the heading's row is the body's turn (the
        rotation's log is the angle itself)."""
        out = np.empty((3 if orientation else 2, body_columns.shape[1]))
        out[:2] = final[:2, :2] @ body_columns[:2]
        if orientation:
            out[2] = body_columns[2]
        return out

    @staticmethod
    def orientation_error(r1, r2) -> float:
        return abs((r2[0] - r1[0] + math.pi) % (2 * math.pi) - math.pi)

    @staticmethod
    def _rotation_residual(goal, final):
        return np.arctan2(goal[0, 0] * final[1, 0] - goal[1, 0] * final[0, 0],
                          goal[0, 0] * final[0, 0] + goal[1, 0] * final[1, 0])

    @staticmethod
    def _rotation_jacobian(rotation_residual):
        return np.ones((1, 1))
