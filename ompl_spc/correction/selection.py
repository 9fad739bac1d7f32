"""Which segments to stretch: candidate Jacobian columns and well-conditioned selections."""

from __future__ import annotations

import numpy as np

from ..core.trajectory import Trajectory
from .residual import GoalResidual

MIN_SCORE = 1e-9  # selections below this cannot move the end in every direction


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
    """Distinct random selections of ``dim`` candidates, best first, with their scores.

    A selection's score is the Hadamard ratio of its Jacobian columns, |det| over the
    product of the column lengths: 1 for orthogonal stretch directions, 0 for dependent
    ones (a cheap stand-in for the condition number, which costs twice as much).
    """
    m = len(candidates)
    if m < dim or draws == 0:
        return np.zeros((0, dim), np.int64), np.zeros(0)
    if m < 4 * dim:
        picks = np.argsort(rng.random((draws, m)), axis=1)[:, :dim]
    else:  # cheap for long paths: draw with replacement, drop the rare repeats
        picks = rng.integers(0, m, size=(draws, dim))
    picks = _distinct_rows(np.sort(picks, axis=1), m)
    mats = np.moveaxis(columns[:, candidates[picks]], 0, 1)  # (draws, rows, dim)
    with np.errstate(all="ignore"):
        scores = np.abs(_det(mats)) / np.prod(np.linalg.norm(mats, axis=1), axis=-1)
    scores = np.where(np.isfinite(scores), scores, 0.0)
    order = np.argsort(-scores, kind="stable")
    return candidates[picks[order]], scores[order]


def _det(mats):
    """Determinants of a batch of square matrices; 3 x 3 (SE(2)) by the triple product,
    without LAPACK's per-matrix LU."""
    if mats.shape[-2:] != (3, 3):
        return np.linalg.det(mats)
    a, b, c = mats[..., 0], mats[..., 1], mats[..., 2]  # columns
    return (a[..., 0] * (b[..., 1] * c[..., 2] - b[..., 2] * c[..., 1])
            + a[..., 1] * (b[..., 2] * c[..., 0] - b[..., 0] * c[..., 2])
            + a[..., 2] * (b[..., 0] * c[..., 1] - b[..., 1] * c[..., 0]))


def _distinct_rows(picks, m):
    """Rows of distinct entries, each row once (by an integer code per row: np.unique with
    axis=0 costs ten times more)."""
    picks = picks[np.all(np.diff(picks, axis=1) > 0, axis=1)]
    if len(picks) < 2 or float(m) ** picks.shape[1] >= 2.0**62:  # nothing to repeat, or
        return picks  # codes would overflow: keep the rare repeats
    codes = picks @ (m ** np.arange(picks.shape[1]))
    order = np.argsort(codes, kind="stable")  # np.unique's first occurrences, without its
    first = order[np.concatenate([[True], codes[order[1:]] != codes[order[:-1]]])]  # overhead
    return picks[np.sort(first)]


def segment_length(trajectory: Trajectory, max_segment: float) -> float:
    """Longest candidate segment: ``max_segment``, shorter on short paths so that there are
    at least ``4 dim G`` candidates to select from."""
    length = trajectory.duration / (4 * trajectory.group.dim)
    return min(max_segment, length) if length > 0 else max_segment
