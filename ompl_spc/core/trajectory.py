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

from .system import SymmetricSystem

KNOT_TIME = 1e-9  # s: a time this close to a knot is at the knot
BASE_SAMPLE = 0.02  # s between the states where a general system's base limits are checked


@dataclass(frozen=True)
class Samples:
    """States along a trajectory: ``times`` (N,), ``fibre`` (batch of N), ``base`` (N, m)
    and the ``piece`` each sample ends (the start state's is 0)."""

    times: np.ndarray
    fibre: object
    base: np.ndarray
    piece: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A start state (fibre element, base (m,)) and pieces (controls (n, k), durations (n,)).

    ``substeps`` fixes each piece's integration sub-steps; a stretched piece keeps them,
    so the end state is smooth in the stretch factors (paper section 8).
    """

    system: SymmetricSystem
    start_fibre: object
    start_base: np.ndarray
    controls: np.ndarray
    durations: np.ndarray
    substeps: np.ndarray

    @classmethod
    def create(cls, system, start_fibre, start_base, controls, durations, substeps=None):
        start_base = np.asarray(start_base, dtype=float).reshape(system.m)
        controls = np.asarray(controls, dtype=float).reshape(-1, system.k)
        durations = np.asarray(durations, dtype=float).reshape(-1)
        knots = None
        if substeps is None:
            knots, substeps = system.base_knots(start_base, controls, durations)
        out = cls(system, start_fibre, start_base, controls, durations,
                  np.asarray(substeps, dtype=np.int64).reshape(-1))
        if knots is not None:
            out.__dict__["base_knots"] = knots
        return out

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
        """Base states at the piece boundaries, shape (n+1, m)."""
        return self.system.base_knots(self.start_base, self.controls, self.durations,
                                      self.substeps)[0]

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
            return group.stack([self.start_fibre])
        prefix = self.start_fibre.compose(group.cumulative(self.transforms))
        return group.stack([self.start_fibre, prefix])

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

    def base_checkpoints(self):
        """(base states, for each the knot it ends at or the piece it ends in, plus one)
        where the base limits are checked: the knots in the paper's form (the base is
        linear inside a piece) and for one base variable (a scalar z' = f(z, u) with u
        constant is monotone), states every ``BASE_SAMPLE`` otherwise."""
        if not self.system.general or self.system.m <= 1:
            return self.base_knots, np.arange(self.n_pieces + 1)
        samples = self.sample(BASE_SAMPLE)
        return samples.base, samples.piece + (np.arange(len(samples.piece)) > 0)

    def reintegrated(self) -> Trajectory:
        """The same controls integrated afresh (new sub-step counts, no cached pieces): what
        an independent check of a stretched trajectory sees."""
        return Trajectory.create(self.system, self.start_fibre, self.start_base, self.controls,
                                 self.durations)

    def window_starts(self) -> np.ndarray:
        """Pieces that start the windows a correction may change together, none overlapping
        (every piece, but for systems whose pieces change in windows of several)."""
        window = self.system.window
        return np.arange(0, self.n_pieces - window + 1, window)

    def stretch_bounds(self):
        """(low, high) stretch factor (deformation parameter) per piece that keeps its
        controls within the limits."""
        return self.prepared.stretch_bounds()

    def locate(self, times):
        """(piece index, time into that piece) of ``times``: the piece running then (the
        later one at a knot, within ``KNOT_TIME``), clamped to the trajectory."""
        times = np.asarray(times, dtype=float)
        index = np.searchsorted(self.knot_times, times + KNOT_TIME, side="right") - 1
        index = np.clip(index, 0, max(self.n_pieces - 1, 0))
        if self.n_pieces == 0:
            return index, np.zeros_like(times)
        offset = np.clip(times - self.knot_times[index], 0.0, self.durations[index])
        return index, offset

    # --- derived trajectories ----------------------------------------------------------
    def stretched(self, indices, factors) -> Trajectory:
        """Distinct pieces ``indices`` stretched by ``factors`` (controls / c, duration * c;
        in the general form the base-preserving deformation at c, ``general``).

        Only the stretched pieces are integrated again (eq. 8): the base knots, which
        stretching keeps, and the other pieces' cached transforms and stretch derivatives
        carry over.  A piece stretched by c is this piece at c, so d/dc' = c d/dc there
        (the general form's deformation does not compose so: its derivatives are not kept).
        With every piece stretched nothing but the base knots carries over: integrating
        afresh, when needed, costs no more.
        """
        indices = np.asarray(indices, dtype=np.int64)
        factors = np.asarray(factors, dtype=float)
        controls = self.controls.copy()
        durations = self.durations.copy()
        taken = self.prepared.take(indices)
        window = self.system.window
        if window > 1:  # windows of pieces: their inner knots move, their end knots stay
            blocks = indices[:, None] + np.arange(window)
            controls[blocks], durations[blocks] = taken.deformed(factors)
            return replace(self, controls=controls, durations=durations)
        if self.system.general:
            new_controls, new_durations = taken.deformed(factors)
            controls[indices], durations[indices] = new_controls[:, 0], new_durations[:, 0]
        else:
            controls[indices], durations[indices] = taken.deformed(factors)
        out = replace(self, controls=controls, durations=durations)
        cache, known = out.__dict__, self.__dict__  # where cached_property keeps its values
        cache["base_knots"] = self.base_knots  # shared, never written in place
        if (0 < len(indices) < self.n_pieces
                and ("transforms" in known or "stretch_twists" in known)):
            derivative = "stretch_twists" in known and not self.system.general
            moved, twists = taken.transforms(factors, derivative)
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

    def cut(self, time: float):
        """(pieces before ``time``, index of the first piece after it) with the piece running
        at ``time`` split there; the cut trajectory has every piece of this one."""
        index, offset = self.locate(time)
        index, offset = int(index), float(offset)
        if offset <= KNOT_TIME:
            return self, index
        if offset >= self.durations[index] - KNOT_TIME:
            return self, index + 1
        return self.split(index, offset), index + 1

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
        if duration >= self.duration - KNOT_TIME:
            return self
        cut, index = self.cut(duration)
        return cut.slice(0, index)

    def suffix(self, duration: float) -> Trajectory:
        """From ``duration`` seconds on (the piece running then cut there), starting at the
        state this trajectory has then."""
        if duration >= self.duration - KNOT_TIME:
            return Trajectory(self.system, self.final_fibre, self.final_base,
                              np.zeros((0, self.system.k)), np.zeros(0), np.zeros(0, np.int64))
        cut, index = self.cut(duration)
        return cut.slice(index, cut.n_pieces)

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

    def shared_start(self, other: Trajectory) -> float:
        """Seconds from the start over which ``other`` is the same motion as this trajectory
        (same start state, same leading pieces): what a check of one says of the other."""
        if (self.system is not other.system or not np.array_equal(self.start_base, other.start_base)
                or not np.array_equal(self.start_fibre.matrix(), other.start_fibre.matrix())):
            return 0.0
        n = min(self.n_pieces, other.n_pieces)
        same = (np.all(self.controls[:n] == other.controls[:n], axis=1)
                & (self.durations[:n] == other.durations[:n])
                & (self.substeps[:n] == other.substeps[:n]))
        return float(self.knot_times[n if same.all() else int(np.argmin(same))])

    def with_start(self, fibre, base=None) -> Trajectory:
        return replace(self, start_fibre=fibre,
                       start_base=self.start_base if base is None else np.asarray(base, float))

    # --- dense states ------------------------------------------------------------------
    def sample(self, max_step: float) -> Samples:
        """States every ``max_step`` of time at most (piece boundaries included).

        Each piece is cut into equal parts no longer than ``max_step``, all parts are
        integrated at once (each with its share of the piece's sub-steps) and chained by
        prefix products, so the cost grows with the number of samples, not with samples
        times sub-steps.  The first sample is the start state.
        """
        counts = np.maximum(1, np.ceil(self.durations / max_step - 1e-9)).astype(np.int64)
        piece = np.repeat(np.arange(self.n_pieces), counts)
        if piece.size == 0:
            return Samples(np.zeros(1), self.group.stack([self.start_fibre]),
                           self.start_base[None], np.zeros(1, np.int64))
        index = np.arange(piece.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
        part = (self.durations / counts)[piece]
        controls = self.controls[piece]
        substeps = np.maximum(1, np.ceil(self.substeps / counts).astype(np.int64))[piece]
        if self.system.general:
            base0, ends = self._part_bases(counts, part, substeps)
        else:
            base0 = self.base_knots[:-1][piece] + controls * (index * part)[:, None]
            ends = base0 + controls * part[:, None]
        parts = self.system.pieces(base0, controls, part, substeps)[0]
        fibre = self.start_fibre.compose(self.group.cumulative(parts))
        times = np.concatenate([[0.0], np.cumsum(part)])
        base = np.concatenate([self.start_base[None], ends])
        return Samples(times, self.group.stack([self.start_fibre, fibre]), base,
                       np.concatenate([[0], piece]))

    def _part_bases(self, counts, part, substeps):
        """Bases at the start and end of every part of ``sample`` (general form: the parts
        of all pieces integrated side by side, part after part)."""
        first = np.cumsum(counts) - counts
        base0 = np.empty((part.shape[0], self.system.m))
        ends = np.empty_like(base0)
        z = self.base_knots[:-1].copy()
        for j in range(int(counts.max(initial=0))):
            pieces = np.nonzero(counts > j)[0]
            rows = first[pieces] + j
            base0[rows] = z[pieces]
            z[pieces] = self.system.end_base(z[pieces], self.controls[pieces], part[rows],
                                             substeps[rows])
            ends[rows] = z[pieces]
        return base0, ends

    def states_at(self, times):
        """(fibre batch, base (N, m)) at many ``times`` at once (clamped to the trajectory);
        each piece's part integrated with its share of the piece's sub-steps."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if self.n_pieces == 0:
            batch = self.group.stack([self.start_fibre] * len(times))
            return batch, np.repeat(self.start_base[None], len(times), 0)
        index, offset = self.locate(times)
        durations = self.durations[index]
        steps = np.ceil(self.substeps[index] * offset / np.maximum(durations, 1e-300))
        base0 = self.base_knots[index]
        steps = np.maximum(1, steps).astype(np.int64)
        rel = self.system.pieces(base0, self.controls[index], offset, steps)[0]
        return (self.knots[index].compose(rel),
                self.system.end_base(base0, self.controls[index], offset, steps))

    def state_at(self, time: float):
        """(fibre, base) at ``time`` (clamped to the trajectory)."""
        fibre, base = self.states_at([time])
        return fibre[0], base[0]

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
    untouched pieces; only the k chosen pieces are ever re-integrated.  Pieces with a chain
    class of their own (SE(2): complex numbers) evaluate it; the generic path works on
    homogeneous matrices (always, with ``fast=False``).
    """

    def __init__(self, trajectory: Trajectory, indices, fast=True):
        self.trajectory = trajectory
        self.indices = np.asarray(indices, dtype=np.int64)
        self.order = np.argsort(self.indices)
        self.sorted = self.indices[self.order]
        if np.any(self.sorted[1:] <= self.sorted[:-1]):
            raise ValueError("stretched pieces must be distinct")
        self.group = trajectory.group
        chain = trajectory.prepared.chain if fast else None
        self.fast = chain(trajectory, self.sorted) if chain is not None else None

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
        if self.fast is not None:
            return self.fast.final(np.asarray(factors, dtype=float)[self.order])
        pieces, _ = self._pieces(factors, False)
        return self.gaps[0] @ suffix_products(pieces @ self.later_gaps)[0]

    def final_and_jacobian(self, factors):
        """Final pose (matrix) and d(final)/dc as body twists at the final pose, (dim, k)."""
        if self.fast is not None:
            final, columns = self.fast.final_and_jacobian(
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
