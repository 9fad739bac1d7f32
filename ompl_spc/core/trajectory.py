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

from .lie import SE2, stack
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
    def knot_times(self) -> np.ndarray:
        """The time at each knot: 0, then the end of every piece."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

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
        """d(piece end transform)/dc at c = 1 as body twists, shape (n, dim G); the end
        transforms come with them, and are kept."""
        pieces, twists = self.prepared.transforms(derivative=True)
        self.__dict__.setdefault("transforms", pieces)
        return twists

    @cached_property
    def knots(self):
        """World fibre poses at the piece boundaries (batch of n+1)."""
        group = self.group
        if self.n_pieces == 0:
            return stack(group, [self.start_fibre])
        prefix = self.start_fibre.compose(group.cumulative(self.transforms))
        return stack(group, [self.start_fibre, prefix])

    @cached_property
    def knot_matrices(self):
        """Homogeneous matrices of ``knots`` and of their inverses, for chain products."""
        return self.knots.matrix(), self.knots.inverse().matrix()

    @cached_property
    def planar_knots(self):
        """SE(2) only: ``knots`` as complex translations x + iy and rotations e^{i theta}."""
        params = self.knots.params
        return params[:, 0] + 1j * params[:, 1], np.exp(1j * params[:, 2])

    @property
    def final_fibre(self):
        return self.knots[-1]

    @property
    def final_base(self):
        return self.base_knots[-1]

    def reintegrated(self) -> Trajectory:
        """The same controls integrated afresh (new sub-step counts, no cached pieces): what
        an independent check of a stretched trajectory sees."""
        return Trajectory.create(self.system, self.start_fibre, self.start_base, self.controls,
                                 self.durations)

    def min_stretch(self):
        """Smallest stretch factor per piece that keeps its controls within the limits."""
        return self.system.limits.min_stretch(self.controls)

    # --- derived trajectories ----------------------------------------------------------
    def stretched(self, indices, factors) -> Trajectory:
        """Distinct pieces ``indices`` stretched by ``factors`` (controls / c, duration * c).

        Only the stretched pieces are integrated again (eq. 8): the base knots, which
        stretching keeps, and the other pieces' cached transforms and stretch derivatives
        carry over.  A piece stretched by c is this piece at c, so d/dc' = c d/dc there.
        With every piece stretched nothing but the base knots carries over: integrating
        afresh, when needed, costs no more.
        """
        indices = np.asarray(indices, dtype=np.int64)
        factors = np.asarray(factors, dtype=float)
        controls = self.controls.copy()
        durations = self.durations.copy()
        controls[indices] /= factors[:, None]
        durations[indices] *= factors
        out = replace(self, controls=controls, durations=durations)
        cache, known = out.__dict__, self.__dict__  # where cached_property keeps its values
        cache["base_knots"] = self.base_knots  # shared, never written in place
        if (0 < len(indices) < self.n_pieces
                and ("transforms" in known or "stretch_twists" in known)):
            derivative = "stretch_twists" in known
            moved, twists = self.prepared.take(indices).transforms(factors, derivative)
            if "transforms" in known:
                cache["transforms"] = self.transforms.replaced(indices, moved)
            if derivative:
                cache["stretch_twists"] = self.stretch_twists.copy()
                cache["stretch_twists"][indices] = factors[:, None] * twists
        return out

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

    def prefix(self, duration: float) -> Trajectory:
        """The first ``duration`` seconds (the piece running then cut there)."""
        ends = np.cumsum(self.durations)
        i = int(np.searchsorted(ends, duration, side="left"))
        if i >= self.n_pieces:
            return self
        part = duration - (ends[i] - self.durations[i])
        if part <= 1e-12:
            return self.slice(0, i)
        return self.split(i, part).slice(0, i + 1)

    def suffix(self, duration: float) -> Trajectory:
        """From ``duration`` seconds on (the piece running then cut there), starting at the
        state this trajectory has then."""
        ends = np.cumsum(self.durations)
        i = int(np.searchsorted(ends, duration, side="right"))
        if i >= self.n_pieces:
            fibre, base = self.final_fibre, self.final_base
            return Trajectory(self.system, fibre, base, np.zeros((0, 2)), np.zeros(0),
                              np.zeros(0, np.int64))
        done = duration - (ends[i] - self.durations[i])
        cut = self.split(i, done) if 1e-12 < done < self.durations[i] - 1e-12 else None
        if cut is None:
            return self.slice(i + (done >= self.durations[i] - 1e-12), self.n_pieces)
        return cut.slice(i + 1, cut.n_pieces)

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

        Each piece is cut into equal parts no longer than ``max_step``, all parts are
        integrated at once (each with its share of the piece's sub-steps) and chained by
        prefix products, so the cost grows with the number of samples, not with samples
        times sub-steps.  Returns (times, fibre batch, base (N, 2), piece index per sample);
        the first sample is the start state.
        """
        counts = np.maximum(1, np.ceil(self.durations / max_step - 1e-9)).astype(np.int64)
        piece = np.repeat(np.arange(self.n_pieces), counts)
        if piece.size == 0:
            return (np.zeros(1), stack(self.group, [self.start_fibre]), self.start_base[None],
                    np.zeros(1, np.int64))
        index = np.arange(piece.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
        part = (self.durations / counts)[piece]
        controls = self.controls[piece]
        base0 = self.base_knots[:-1][piece] + controls * (index * part)[:, None]
        substeps = np.maximum(1, np.ceil(self.substeps / counts).astype(np.int64))[piece]
        parts = self.system.pieces(base0, controls, part, substeps)[0]
        fibre = self.start_fibre.compose(self.group.cumulative(parts))
        times = np.concatenate([[0.0], np.cumsum(part)])
        base = np.concatenate([self.start_base[None], base0 + controls * part[:, None]])
        return (times, stack(self.group, [self.start_fibre, fibre]), base,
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
    untouched pieces; only the k chosen pieces are ever re-integrated.  On SE(2) the chain
    is evaluated by ``_PlanarChain``; the generic path works on homogeneous matrices.
    """

    def __init__(self, trajectory: Trajectory, indices):
        self.trajectory = trajectory
        self.indices = np.asarray(indices, dtype=np.int64)
        self.order = np.argsort(self.indices)
        self.sorted = self.indices[self.order]
        if np.any(self.sorted[1:] <= self.sorted[:-1]):
            raise ValueError("stretched pieces must be distinct")
        self.group = trajectory.group
        self.planar = _PlanarChain(trajectory, self.sorted) if self.group is SE2 else None

    @cached_property
    def gaps(self):
        """G_0, ..., G_k as homogeneous matrices, shape (k+1, m, m)."""
        at, inverse = self.trajectory.knot_matrices
        idx = self.sorted
        ends = np.append(idx[1:], self.trajectory.n_pieces)
        return np.concatenate([at[idx[:1]], inverse[idx + 1] @ at[ends]])

    @property
    def later_gaps(self):
        return self.gaps[1:]

    @cached_property
    def prepared(self):
        """The stretched pieces, prepared, in increasing index order."""
        return self.trajectory.prepared.take(self.sorted)

    def _pieces(self, factors, derivative):
        c = np.asarray(factors, dtype=float)[self.order]
        pieces, twists = self.prepared.transforms(c, derivative)
        return pieces.matrix(), twists

    def final(self, factors):
        """Final pose as a homogeneous matrix."""
        if self.planar is not None:
            return self.planar.final(np.asarray(factors, dtype=float)[self.order])
        pieces, _ = self._pieces(factors, False)
        return self.gaps[0] @ suffix_products(pieces @ self.later_gaps)[0]

    def final_and_jacobian(self, factors):
        """Final pose (matrix) and d(final)/dc as body twists at the final pose, (dim, k)."""
        if self.planar is not None:
            final, columns = self.planar.final_and_jacobian(
                np.asarray(factors, dtype=float)[self.order])
            return final, self._unsorted(columns)
        pieces, twists = self._pieces(factors, True)
        after = suffix_products(pieces @ self.later_gaps)  # s_j G_j ... s_k G_k
        final = self.gaps[0] @ after[0]
        # the tail after s_j is G_j s_{j+1} G_{j+1} ... s_k G_k
        tails = self.later_gaps.copy()
        tails[:-1] = self.later_gaps[:-1] @ after[1:]
        columns = self.group.vee(np.linalg.inv(tails) @ self.group.hat(twists) @ tails).T
        return final, self._unsorted(columns)

    def _unsorted(self, columns):
        """Jacobian columns, computed for the sorted pieces, in the order of ``indices``."""
        out = np.empty_like(columns)
        out[:, self.order] = columns
        return out


class _PlanarChain:
    """``G_0 s_1(c_1) G_1 ... s_k(c_k) G_k`` on SE(2) in complex numbers, in few NumPy calls.

    An element is (z, u) = (x + iy, e^{i theta}) and (z1, u1)(z2, u2) = (z1 + u1 z2, u1 u2),
    so the rotations before the elements are a cumulative product and the final position a
    dot product with them.  For a few pieces NumPy's per-call overhead, not arithmetic, is
    the cost: the matrix path makes about 40 NumPy calls, this one about 15 (3x faster).
    Everything that does not depend on c is computed once here (the quadrature data of
    ``PlanarPieces.phasors`` and the gaps); only the pieces' slots are refilled per call.
    """

    def __init__(self, trajectory, indices):
        k = len(indices)
        # rotations [1, G_0, s_1, G_1, ..., s_k, G_k]: the cumulative product is the
        # rotation before each element and, last, the final rotation
        self.rotations = np.ones(2 * k + 2, complex)
        self.translations = np.zeros(2 * k + 1, complex)  # [G_0, s_1, G_1, ..., s_k, G_k]
        # G_0 is the knot before the first piece; G_j runs from the knot after piece j
        # to the knot before piece j + 1 (or the end)
        z, u = trajectory.planar_knots
        after = indices + 1
        ends = np.append(indices[1:], trajectory.n_pieces)
        back = u[after].conj()  # rotation of the inverse of the knot after piece j
        self.rotations[1], self.translations[0] = u[indices[0]], z[indices[0]]
        self.rotations[3::2] = back * u[ends]
        self.translations[2::2] = back * (z[ends] - z[after])
        self.owner, self.starts, self.phase, self.weight = \
            trajectory.prepared.phasors(indices)
        self.turn = self.phase[-k:]  # i * heading change of each piece at c = 1

    def _evaluate(self, c):
        """Rotations before the elements, translations, and the quadrature terms."""
        c = c.astype(complex)
        angle = c[self.owner] * self.phase
        exp = np.exp(angle)
        terms = self.weight * exp
        rotations, translations = self.rotations.copy(), self.translations.copy()
        rotations[2::2] = exp[-len(c):]
        translations[1::2] = c * np.add.reduceat(terms, self.starts)
        return np.multiply.accumulate(rotations), translations, angle, terms

    def final(self, c):
        before, translations, _, _ = self._evaluate(c)
        return _planar_matrix(before[-1], before[:-1].dot(translations))

    def final_and_jacobian(self, c):
        """Final pose and, sorted, d(final)/dc as body twists (see ``StretchModel``)."""
        before, translations, angle, terms = self._evaluate(c)
        positions = np.add.accumulate(before[:-1] * translations)  # after each element
        rotation, end = before[-1], positions[-1]
        # d/dc_j in the world: the piece's own translation changes and everything after it
        # turns about its end at rate total_j
        local = np.add.reduceat(terms * (1.0 + angle), self.starts)
        world = before[1:-1:2] * local + self.turn * (end - positions[1::2])
        body = world * rotation.conjugate()
        return _planar_matrix(rotation, end), np.array([body.real, body.imag, self.turn.imag])


def _planar_matrix(rotation, translation):
    """SE(2) homogeneous matrix of a complex rotation e^{i theta} and translation x + iy."""
    u, z = complex(rotation), complex(translation)
    return np.array([[u.real, -u.imag, z.real], [u.imag, u.real, z.imag], [0.0, 0.0, 1.0]])
