"""Pieces (constant controls from a base state) integrated into group elements: what the
integrators share.

By the symmetry a piece's effect on the fibre is a group element that depends only on the
base state, the control and the duration, never on where the piece starts in G (paper
eq. 6), so every piece is integrated from the identity, all pieces at once.

Stretching by c (controls / c, duration * c) is built in: with tau = t / c the base is the
same function of tau in [0, d] and only the twist is scaled by c, Phi' = Phi (c xi(z(tau))).
So a piece is first *prepared* (the twist at the quadrature nodes and everything else that
does not depend on c), then evaluated at any stretch factors, as often as an optimiser
likes.  Each piece keeps a number of sub-steps fixed by the unstretched piece, so the result
is a smooth function of c (paper section 8).  Evaluation also returns d/dc as a body twist
at the end of each piece.

Two integrators: ``magnus.MagnusPieces`` (any group: a 6th-order Magnus step on three
Gauss-Legendre nodes, compiled for SE(3) and SO(3) when numba is there) and
``planar.PlanarPieces`` (SE(2): the heading is a quadrature of the turn rate and the
position a quadrature along it, closed form in c).  A system uses its group's
(``system.OWN_INTEGRATORS``), unless it asks for the generic one
(``SymmetricSystem(..., integrator="magnus")``), which the tests hold the others against.
"""

from __future__ import annotations

import math

import numpy as np

_MAX_STEPS = 2.0**40  # per piece: beyond anything integrable
PROBES = 9  # points along a piece where the twist is sampled for step counts and speed bounds


def step_count(amount):
    """Sub-steps for an amount (of turning) given in steps: at least one; overflowing counts
    saturate (callers that bound the total refuse them) rather than wrap round."""
    amount = np.nan_to_num(np.ceil(amount), nan=_MAX_STEPS, posinf=_MAX_STEPS)
    return np.clip(amount, 1, _MAX_STEPS).astype(np.int64)


def one_step_count(amount) -> int:
    """``step_count`` of one amount, in plain floats (single pieces are called often)."""
    amount = float(amount)
    if not amount < _MAX_STEPS:  # inf and NaN too
        return int(_MAX_STEPS)
    return max(1, math.ceil(amount))


def arrays(base0, controls, durations, substeps, m, k):
    durations = np.atleast_1d(np.asarray(durations, dtype=float))
    n = durations.shape[0]
    return (np.asarray(base0, dtype=float).reshape(n, m),
            np.asarray(controls, dtype=float).reshape(n, k), durations,
            np.atleast_1d(np.asarray(substeps, dtype=np.int64)))


class Pieces:
    """What prepared pieces share: ``count`` pieces of ``substeps`` rows each, and for every
    row its piece (``owner``), its index in the piece and its start time at c = 1."""

    def __init__(self, system, base0, controls, durations, substeps):
        self.system = system
        self.base0, self.controls, self.durations, self.substeps = arrays(
            base0, controls, durations, substeps, system.m, system.k)
        self.count = self.substeps.shape[0]
        self.offsets = np.concatenate([[0], np.cumsum(self.substeps)])
        self.single = bool(np.all(self.substeps == 1))
        self.owner = np.arange(self.count) if self.single else np.repeat(np.arange(self.count),
                                                                          self.substeps)

    def rows(self, indices):
        """Sub-step rows of the pieces ``indices``."""
        if self.single:
            return indices
        return np.concatenate([np.arange(self.offsets[i], self.offsets[i + 1]) for i in indices]
                              or [np.zeros(0, np.int64)])

    def row_times(self, fractions):
        """Node times (rows, k) of every row at c = 1, for node ``fractions`` of a sub-step,
        and the rows' sub-step lengths."""
        index = np.arange(self.owner.shape[0]) - self.offsets[:-1][self.owner]
        h = (self.durations / np.maximum(self.substeps, 1))[self.owner]
        return h[:, None] * (index[:, None] + np.asarray(fractions)), h

    def twist_at(self, times):
        """The twist at times (rows, k) of every row's piece, shape (rows, k, dim)."""
        owner = self.owner
        z = self.base0[owner, None, :] + self.controls[owner, None, :] * times[..., None]
        return self.system.twist(z)

    def stretch(self, stretch):
        if stretch is None:
            return np.ones(self.count)
        return np.broadcast_to(np.asarray(stretch, dtype=float), (self.count,))

    def deformed(self, stretch):
        """(controls, durations) of the pieces stretched by c: (u / c, c d), the paper's
        change that keeps each piece's base curve."""
        c = self.stretch(stretch)
        return self.controls / c[:, None], self.durations * c

    def stretch_bounds(self):
        """(low, high) of c per piece: the controls / c stay within their limits."""
        return self.system.limits.min_stretch(self.controls), np.full(self.count, np.inf)

    def take(self, indices):
        """The prepared pieces ``indices`` only, with what was computed carried over."""
        indices = np.asarray(indices, dtype=np.int64)
        new = type(self)(self.system, self.base0[indices], self.controls[indices],
                         self.durations[indices], self.substeps[indices])
        self.carry(new, indices)
        return new

    def carry(self, new, indices):
        """Copy cached tables of the pieces ``indices`` into ``new``."""

    chain = None  # a class evaluating chains of stretched pieces quickly, where one exists

    @staticmethod
    def warm_up(system):
        """Compile what this integrator compiles for ``system`` (nothing by default)."""
