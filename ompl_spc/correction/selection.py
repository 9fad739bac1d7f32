"""Which segments to stretch: candidate Jacobian columns and well-conditioned selections."""

from __future__ import annotations

import numpy as np

from ..core.trajectory import Trajectory
from .residual import GoalResidual

MAX_CONDITION = 1e8  # selections worse than this cannot move the end in every direction


def candidate_columns(trajectory: Trajectory, residual: GoalResidual):
    """Jacobian columns (rows, n) of the residual in every piece's stretch factor at c = 1.

    d(final)/dc_i = final * Ad(final^-1 knot_{i+1}) eta_i with eta_i the piece's own body
    derivative (eq. 9, analytic).
    """
    knots = trajectory.knots
    final = knots[-1]
    tail_inverse = final.inverse().compose(knots[1:])  # final^-1 * knot_{i+1}
    body = np.einsum("nij,nj->in", tail_inverse.adjoint(), trajectory.stretch_twists)
    return residual.jacobian(final.matrix(), body)


def rank_selections(columns, candidates, dim, draws, rng):
    """Distinct random selections of ``dim`` candidates (rows), best condition number first."""
    m = len(candidates)
    if m < dim:
        return np.zeros((0, dim), np.int64), np.zeros(0)
    if m < 4 * dim:
        picks = np.argsort(rng.random((draws, m)), axis=1)[:, :dim]
    else:  # cheap for long paths: draw with replacement, drop the rare repeats
        picks = rng.integers(0, m, size=(draws, dim))
    picks = np.sort(picks, axis=1)
    picks = picks[np.all(np.diff(picks, axis=1) > 0, axis=1)]
    mats = np.moveaxis(columns[:, candidates[picks]], 0, 1)  # (draws, dim, dim)
    with np.errstate(all="ignore"):
        conds = np.linalg.cond(mats, "fro")  # within a factor dim of the 2-norm's, 3x cheaper
    conds = np.where(np.isfinite(conds), conds, np.inf)
    order = np.lexsort((*picks.T[::-1], conds))  # by condition; repeated draws side by side
    picks, conds = picks[order], conds[order]
    first = np.ones(len(picks), dtype=bool)
    first[1:] = np.any(picks[1:] != picks[:-1], axis=1)
    return candidates[picks[first]], conds[first]


def segment_length(trajectory: Trajectory, max_segment: float) -> float:
    """Longest candidate segment: ``max_segment``, shorter on short paths so that there are
    at least ``4 dim G`` candidates to select from."""
    length = trajectory.duration / (4 * trajectory.group.dim)
    return min(max_segment, length) if length > 0 else max_segment
