"""The residual SPC drives to zero: final pose against the goal, in the coordinates the
goal fixes, and its derivative with respect to body twists at the final pose."""

from __future__ import annotations

import math

import numpy as np

from ..core.goal import Goal
from ..core.lie import so3_log


class GoalResidual:
    """Residual r(F) between a final pose F (homogeneous matrix) and a target pose.

    SE(2): (p_F - p_goal, wrap(theta_F - theta_goal)); SE(3): (p_F - p_goal,
    rotvec(R_goal^T R_F)).  Positions in metres, angles in radians.  Without
    ``orientation`` only the position rows count (point goals, and the intermediate goals of
    Algorithm 2, where getting the path off an obstacle is what matters): fewer rows ask
    for fewer segments and are easier to reach.
    """

    def __init__(self, group, target, orientation=True):
        self.group = group
        self.target = target
        self.goal_matrix = target.matrix()
        self.npos = group.position_dim
        self.rotation_rows = group.rotation_dim if orientation else 0
        self.dim = self.npos + self.rotation_rows

    @classmethod
    def of(cls, goal: Goal) -> GoalResidual:
        return cls(goal.group, goal.fibre, goal.fixes_orientation)

    def towards(self, target) -> GoalResidual:
        """The same rows towards another target."""
        return GoalResidual(self.group, target, self.rotation_rows > 0)

    def residual(self, final):
        g = self.goal_matrix
        n = self.npos
        r = np.empty(self.dim)
        r[:n] = final[:n, n] - g[:n, n]
        if self.rotation_rows == 1:
            r[2] = np.arctan2(g[0, 0] * final[1, 0] - g[1, 0] * final[0, 0],
                              g[0, 0] * final[0, 0] + g[1, 0] * final[1, 0])
        elif self.rotation_rows == 3:
            r[3:] = so3_log(g[:3, :3].T @ final[:3, :3])
        return r

    def jacobian(self, final, body_columns, residual=None):
        """dr/dc from body-twist columns; SE(3) rotations use the exact inverse right Jacobian."""
        n = self.npos
        out = body_columns[:self.dim].copy()
        out[:n] = final[:n, :n] @ body_columns[:n]
        if self.rotation_rows == 3 and residual is not None:
            out[3:] = so3_right_jacobian_inverse(residual[3:]) @ body_columns[n:]
        return out

    def errors(self, r):
        """(position error, orientation error) of a residual (0 for a free orientation)."""
        return math.hypot(*r[:self.npos]), math.hypot(*r[self.npos:])

    def within(self, r, tolerance) -> bool:
        pos, ori = self.errors(r)
        return pos <= tolerance and ori <= tolerance


def distance(r) -> float:
    return math.hypot(*r)  # np.linalg.norm costs more than the rest on 3 to 6 entries


def so3_right_jacobian_inverse(phi):
    """J_r^-1(phi): d log(R exp(w)) / dw at w = 0 (closed form)."""
    theta = math.hypot(*phi)
    k = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < 1e-6:
        return np.eye(3) + 0.5 * k + (k @ k) / 12.0
    coef = 1.0 / theta**2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) + 0.5 * k + coef * (k @ k)

