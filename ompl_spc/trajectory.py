"""Trajectories of piecewise-constant controls, with cached per-piece end transforms.

Every piece's effect on the fibre is a group element computed once (``transforms``) and
the world pose at every piece boundary follows by prefix products (``knots``).  Stretching
k pieces then costs k piece integrations plus O(k) group products (paper eq. 8):
``StretchModel`` evaluates the final pose, and its Jacobian, as a function of the k
stretch factors without touching the other pieces.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from .systems import System


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A start state (fibre element, base (v, omega)) and pieces (controls, durations).

    ``substeps`` fixes each piece's integration sub-steps; a stretched piece keeps them,
    so the end state is smooth in the stretch factors (paper section 8).
    """

    system: System
    start_fibre: object
    start_base: np.ndarray
    controls: np.ndarray
    durations: np.ndarray
    substeps: np.ndarray

    @classmethod
    def create(cls, system, start_fibre, start_base, controls, durations, substeps=None):
        start_base = np.asarray(start_base, dtype=float).reshape(2)
        controls = np.asarray(controls, dtype=float).reshape(-1, 2)
        durations = np.asarray(durations, dtype=float).reshape(-1)
        knots = start_base + np.concatenate([[[0.0, 0.0]],
                                             np.cumsum(controls * durations[:, None], 0)])
        if substeps is None:
            substeps = system.substeps(knots[:-1], controls, durations)
        return cls(system, start_fibre, start_base, controls, durations,
                   np.asarray(substeps, dtype=np.int64).reshape(-1))

    @property
    def group(self):
        return self.system.group

    @property
    def n_pieces(self) -> int:
        return self.durations.shape[0]

    @property
    def duration(self) -> float:
        return float(self.durations.sum())

    @cached_property
    def base_knots(self):
        """Base states (v, omega) at the piece boundaries, shape (n+1, 2)."""
        steps = np.cumsum(self.controls * self.durations[:, None], axis=0)
        return self.start_base + np.concatenate([np.zeros((1, 2)), steps])

    @cached_property
    def prepared(self):
        """All pieces prepared for evaluation at any stretch factors."""
        return self.system.prepare(self.base_knots[:-1], self.controls, self.durations,
                                   self.substeps)

    @cached_property
    def transforms(self):
        """End transform of every piece, from the identity (batch of n group elements)."""
        return self.prepared.transforms()[0]

    @cached_property
    def stretch_twists(self):
        """d(piece end transform)/dc at c = 1 as body twists, shape (n, dim G)."""
        return self.prepared.transforms(derivative=True)[1]

    @cached_property
    def knots(self):
        """World fibre poses at the piece boundaries (batch of n+1)."""
        group = self.group
        if self.n_pieces == 0:
            return _stack(group, [self.start_fibre])
        prefix = self.start_fibre.compose(group.cumulative(self.transforms))
        return _stack(group, [self.start_fibre, prefix])

    @cached_property
    def knot_matrices(self):
        """Homogeneous matrices of ``knots`` and of their inverses, for chain products."""
        return self.knots.matrix(), self.knots.inverse().matrix()

    @property
    def final_fibre(self):
        return self.knots[-1]

    @property
    def final_base(self):
        return self.base_knots[-1]

    def min_stretch(self):
        """Smallest stretch factor per piece that keeps its controls within the limits."""
        return self.system.limits.min_stretch(self.controls)

    # --- derived trajectories ----------------------------------------------------------
    def stretched(self, indices, factors) -> Trajectory:
        """Pieces ``indices`` stretched by ``factors`` (controls / c, duration * c)."""
        indices = np.asarray(indices, dtype=np.int64)
        factors = np.asarray(factors, dtype=float)
        controls = self.controls.copy()
        durations = self.durations.copy()
        controls[indices] /= factors[:, None]
        durations[indices] *= factors
        return replace(self, controls=controls, durations=durations)

    def split(self, index: int, first_duration: float) -> Trajectory:
        """Piece ``index`` cut in two at ``first_duration`` (both keep its control)."""
        d = self.durations[index]
        fraction = first_duration / d
        steps = self.substeps[index]
        parts = np.array([max(1, int(np.ceil(steps * fraction))),
                          max(1, int(np.ceil(steps * (1 - fraction))))])
        return replace(
            self,
            controls=np.insert(self.controls, index, self.controls[index], axis=0),
            durations=np.concatenate([self.durations[:index], [first_duration, d - first_duration],
                                      self.durations[index + 1:]]),
            substeps=np.concatenate([self.substeps[:index], parts, self.substeps[index + 1:]]),
        )

    def refined(self, max_duration: float):
        """Long pieces cut into equal parts no longer than ``max_duration``.

        Returns the refined trajectory and, per refined piece, the index of its source piece.
        """
        parts = np.maximum(1, np.ceil(self.durations / max_duration - 1e-9)).astype(np.int64)
        owner = np.repeat(np.arange(self.n_pieces), parts)
        substeps = np.maximum(1, np.ceil(self.substeps / parts).astype(np.int64))[owner]
        return replace(self, controls=self.controls[owner],
                       durations=(self.durations / parts)[owner], substeps=substeps), owner

    def merged(self, owner):
        """Undo ``refined`` where neighbouring parts of one source piece still share a control.

        Returns the merged trajectory and, per merged piece, the index of its first part.
        """
        owner = np.asarray(owner)
        if self.n_pieces == 0:
            return self, np.zeros(0, np.int64)
        same = (owner[1:] == owner[:-1]) & np.all(self.controls[1:] == self.controls[:-1], axis=1)
        group_id = np.concatenate([[0], np.cumsum(~same)])
        first = np.nonzero(np.concatenate([[True], ~same]))[0]
        return replace(self, controls=self.controls[first],
                       durations=np.bincount(group_id, self.durations),
                       substeps=np.bincount(group_id, self.substeps).astype(np.int64)), first

    def slice(self, start: int, stop: int) -> Trajectory:
        """Pieces ``start:stop`` as a trajectory starting at the state before ``start``."""
        return Trajectory(self.system, self.knots[start], self.base_knots[start],
                          self.controls[start:stop], self.durations[start:stop],
                          self.substeps[start:stop])

    def then(self, other: Trajectory) -> Trajectory:
        """This trajectory followed by the pieces of ``other`` (its start is ignored)."""
        return replace(self, controls=np.concatenate([self.controls, other.controls]),
                       durations=np.concatenate([self.durations, other.durations]),
                       substeps=np.concatenate([self.substeps, other.substeps]))

    def with_start(self, fibre, base=None) -> Trajectory:
        return replace(self, start_fibre=fibre,
                       start_base=self.start_base if base is None else np.asarray(base, float))

    # --- dense states ------------------------------------------------------------------
    def sample(self, max_step: float):
        """States every ``max_step`` of time at most (piece boundaries included).

        Returns (times, fibre batch, base (N, 2), piece index per sample); the first
        sample is the start state.
        """
        counts = np.maximum(1, np.ceil(self.durations / max_step - 1e-9)).astype(np.int64)
        piece = np.repeat(np.arange(self.n_pieces), counts)
        k = np.arange(piece.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts) + 1
        partial = self.durations[piece] * k / counts[piece]
        base0 = self.base_knots[:-1][piece]
        controls = self.controls[piece]
        substeps = np.maximum(1, np.ceil(self.substeps[piece] * k / counts[piece])).astype(np.int64)
        rel = self.system.pieces(base0, controls, partial, substeps)[0]
        fibre = self.knots[:-1][piece].compose(rel)
        group = self.group
        starts = np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])
        times = np.concatenate([[0.0], starts[piece] + partial])
        base = np.concatenate([self.start_base[None], base0 + controls * partial[:, None]])
        return (times, _stack(group, [self.start_fibre, fibre]), base,
                np.concatenate([[0], piece]))

    def state_at(self, time: float):
        """(fibre, base) at ``time`` (clamped to the trajectory)."""
        ends = np.cumsum(self.durations)
        index = int(min(np.searchsorted(ends, time, side="left"), self.n_pieces - 1))
        offset = float(np.clip(time - (ends[index] - self.durations[index]), 0.0,
                               self.durations[index]))
        base0 = self.base_knots[index]
        steps = max(1, int(np.ceil(self.substeps[index] * offset / max(self.durations[index],
                                                                       1e-300))))
        rel = self.system.pieces(base0[None], self.controls[index][None], [offset], [steps])[0]
        return self.knots[index].compose(rel[0]), base0 + self.controls[index] * offset

    def final_after_stretch(self, indices, factors):
        """Final fibre pose after stretching ``indices`` by ``factors`` (cached eq. 8)."""
        return StretchModel(self, indices).final(factors)


def _stack(group, items):
    """Concatenate single elements and batches of one group into one batch."""
    if group.dim == 3:
        params = [np.atleast_2d(g.params) for g in items]
        return group(np.concatenate(params))
    rot = [g.rotation.reshape(-1, 3, 3) for g in items]
    trans = [g.translation.reshape(-1, 3) for g in items]
    return group(np.concatenate(rot), np.concatenate(trans))


def suffix_products(mats):
    """``out[j] = mats[j] @ mats[j+1] @ ... @ mats[-1]`` by a doubling scan (log2 n steps)."""
    out = mats.copy()
    n = out.shape[0]
    shift = 1
    while shift < n:
        out[:-shift] = out[:-shift] @ out[shift:]
        shift *= 2
    return out


class StretchModel:
    """Final fibre pose of a trajectory as a function of stretch factors of chosen pieces.

    With the pieces ``i_1 < ... < i_k`` stretched, the final pose is
    ``G_0 s_1(c_1) G_1 ... s_k(c_k) G_k`` where the G_j are cached products of the
    untouched pieces; only the k chosen pieces are ever re-integrated.
    """

    def __init__(self, trajectory: Trajectory, indices):
        self.trajectory = trajectory
        self.indices = np.asarray(indices, dtype=np.int64)
        self.order = np.argsort(self.indices)
        idx = self.indices[self.order]
        if np.any(np.diff(idx) <= 0):
            raise ValueError("stretched pieces must be distinct")
        self.group = trajectory.group
        at, inverse = trajectory.knot_matrices
        ends = np.append(idx[1:], trajectory.n_pieces)
        self.gaps = [at[idx[0]], *(inverse[idx + 1] @ at[ends])]
        self.later_gaps = np.stack(self.gaps[1:])
        self.prepared = trajectory.prepared.take(idx)

    def _pieces(self, factors, derivative):
        c = np.asarray(factors, dtype=float)[self.order]
        pieces, twists = self.prepared.transforms(c, derivative)
        return pieces.matrix(), twists

    def final(self, factors):
        """Final pose as a homogeneous matrix."""
        pieces, _ = self._pieces(factors, False)
        return self.gaps[0] @ suffix_products(pieces @ self.later_gaps)[0]

    def final_and_jacobian(self, factors):
        """Final pose (matrix) and d(final)/dc as body twists at the final pose, (dim, k)."""
        pieces, twists = self._pieces(factors, True)
        after = suffix_products(pieces @ self.later_gaps)  # s_j G_j ... s_k G_k
        final = self.gaps[0] @ after[0]
        # the tail after s_j is G_j s_{j+1} G_{j+1} ... s_k G_k
        tails = self.later_gaps.copy()
        tails[:-1] = self.later_gaps[:-1] @ after[1:]
        columns = self.group.vee(np.linalg.inv(tails) @ self.group.hat(twists) @ tails).T
        inverse_order = np.empty_like(self.order)
        inverse_order[self.order] = np.arange(len(self.order))
        return final, columns[:, inverse_order]
