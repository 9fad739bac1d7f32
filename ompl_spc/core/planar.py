"""SE(2) pieces in closed form in the stretch factor, and fast chains of them.

On SE(2) the rotation part is abelian: along a piece the heading is the integral of the
turn rate, Theta(tau) = int_0^tau omega, and the position the integral of the rotated body
velocity, p(tau) = int_0^tau e^{i Theta} (vx + i vy).  Stretched by c, Theta_c = c Theta and
p_c(d) = c int_0^d e^{i c Theta} (vx + i vy) dtau: the twist is needed only at c = 1.  Each
sub-step has 8 Gauss-Legendre nodes; the heading at the nodes is the integral of the
polynomial through the turn rates at the nodes (exact when the turn rate is a polynomial
of degree at most 7 in time, as for the car's omega v), and the sub-steps are one per
``TURN_PER_STEP`` rad of heading change, so the position quadrature converges fast.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.polynomial import legendre

from .pieces import Pieces, one_step_count, step_count

GAUSS_NODES = 8
_x, _w = legendre.leggauss(GAUSS_NODES)
GL_NODES = 0.5 * (_x + 1.0)  # on [0, 1]
GL_WEIGHTS = 0.5 * _w
TURN_PER_STEP = 0.5  # rad of heading change per sub-step, at c = 1


def _step_count(xi, durations):
    rate = np.abs(xi[..., 2]).max(axis=-1)
    return step_count(rate * np.asarray(durations, dtype=float) / TURN_PER_STEP)


def _node_tables(xi, h):
    """From the twists at the nodes (rows, 8, 3) and the sub-step lengths (scalar, or
    (rows, 1)): each row's heading change, the heading at its nodes from the row's start,
    and velocity times weight at the nodes (complex)."""
    turn = xi[..., 2]
    step_turn = (h[:, 0] if np.ndim(h) else h) * (turn @ GL_WEIGHTS)
    return (step_turn, h * (turn @ INTEGRATE.T),
            (xi[..., 0] + 1j * xi[..., 1]) * (h * GL_WEIGHTS))


def _integration_matrix(x):
    """W with (W f)_j = int_0^{x_j} p(s) ds for the polynomial p through (x_i, f_i) on [0, 1]
    (Legendre basis: well conditioned)."""
    t = 2.0 * x - 1.0
    basis = np.linalg.inv(legendre.legvander(t, len(x) - 1))  # columns: Lagrange bases
    out = np.empty((len(x), len(x)))
    for i in range(len(x)):
        out[:, i] = 0.5 * legendre.legval(t, legendre.legint(basis[:, i], lbnd=-1))
    return out


INTEGRATE = _integration_matrix(GL_NODES)


class PlanarPieces(Pieces):
    """SE(2) pieces ready for any stretch; tables at c = 1 are made on first use."""

    @staticmethod
    def substeps(system, base0, controls, durations):
        """One sub-step per ``TURN_PER_STEP`` of the largest turn rate along the piece."""
        xi, _ = system.probes(base0, controls, durations)
        return _step_count(xi, durations)

    @staticmethod
    def flow(system, base0, control, duration):
        """One piece at c = 1 from the identity: ``transforms`` for a single piece without
        the bookkeeping of batches (the propagator's and the simulator's step)."""
        from .lie import SE2

        xi, _ = system.probes(base0, control, duration)
        steps = one_step_count(np.abs(xi[:, 2]).max() * duration / TURN_PER_STEP)
        h = duration / steps
        times = h * (np.arange(steps)[:, None] + GL_NODES)
        step_turn, heading, weight = _node_tables(system.twist(base0 + control * times[..., None]),
                                                  h)
        if steps > 1:
            heading += (np.cumsum(step_turn) - step_turn)[:, None]
        position = (weight * np.exp(1j * heading)).sum()
        return SE2(np.array([position.real, position.imag, step_turn.sum()]))

    @cached_property
    def _tables(self):
        """(heading at the nodes (rows, 8), velocity * weight at the nodes (rows, 8), complex,
        total heading per piece) at c = 1."""
        times, h = self.row_times(GL_NODES)
        step_turn, heading, weight = _node_tables(self.twist_at(times), h[:, None])
        total = np.bincount(self.owner, step_turn, minlength=self.count)
        before = np.cumsum(step_turn) - step_turn  # heading at each row's start ...
        before = before - before[self.offsets[:-1][self.owner]]  # ... within its piece
        return before[:, None] + heading, weight, total

    def carry(self, new, indices):
        if "_tables" in self.__dict__:
            heading, weight, total = self._tables
            rows = self.rows(indices)
            new.__dict__["_tables"] = heading[rows], weight[rows], total[indices]

    def phasors(self, indices):
        """The pieces ``indices`` for evaluation as complex numbers x + iy, e^{i theta}.

        Returns (owner, starts, phase, weight): i * heading at every node of the pieces
        (nodes of piece j from starts[j]) then i * total per piece, with owner the piece of
        each entry and weight zero on the totals.  At stretch factors c, with
        e = exp(c[owner] * phase), piece j ends at translation c_j * (sum of weight * e over
        its nodes) and rotation e[-k + j], so one exp serves both.
        """
        heading, weight, total = self._tables
        indices = np.asarray(indices, dtype=np.int64)
        rows = self.rows(indices)
        nodes = GAUSS_NODES * self.substeps[indices]
        pieces = np.arange(len(indices))
        owner = np.concatenate([np.repeat(pieces, nodes), pieces])
        phase = 1j * np.concatenate([heading[rows].ravel(), total[indices]])
        weights = np.concatenate([weight[rows].ravel(), np.zeros(len(indices), complex)])
        return owner, nodes.cumsum() - nodes, phase, weights

    def transforms(self, stretch=None, derivative=False):
        """(SE2 batch of end transforms, body twists d/dc or None)."""
        from .lie import SE2

        c = self.stretch(stretch)
        heading, weight, total = self._tables
        phi = (1j * c[self.owner, None]) * heading
        terms = weight * np.exp(phi)
        position = self._per_piece(terms.sum(1))
        theta = c * total
        pieces = SE2(np.stack([c * position.real, c * position.imag, theta], -1))
        if not derivative:
            return pieces, None
        d = self._per_piece((terms * (1.0 + phi)).sum(1))
        body = d * np.exp(-1j * theta)
        return pieces, np.stack([body.real, body.imag, total], -1)

    def _per_piece(self, rows):
        """Complex sums over each piece's rows (the rows themselves with one row a piece)."""
        if self.single:
            return rows
        return np.bincount(self.owner, rows.real, minlength=self.count) + 1j * \
            np.bincount(self.owner, rows.imag, minlength=self.count)

    @property
    def chain(self):
        return PlanarChain


class PlanarChain:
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
        params = trajectory.knots.params
        z, u = params[:, 0] + 1j * params[:, 1], np.exp(1j * params[:, 2])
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
