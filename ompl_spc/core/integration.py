"""Integration of single pieces (constant controls) into group elements.

A piece starts at base state (v0, omega0) and applies controls (a, rho) for a duration d.
By the symmetry of the dynamics its effect on the fibre is a group element that depends
only on the base state, the controls and the duration, never on where the piece starts in
G (paper eq. 6), so every piece is integrated from the identity, all pieces at once.

Stretching by c (controls / c, duration * c) is built in: with tau = t / c the base state
is the same function of tau in [0, d] and only the fibre velocity is scaled by c.  So a
piece is first *prepared* (everything that does not depend on c: quadrature nodes, Magnus
coefficients), then evaluated at any stretch factors, as often as an optimiser likes.
Each piece has a fixed number of sub-steps that does not depend on c, so the result is a
smooth function of c (paper section 8).  Evaluation also returns d/dc as a body twist at
the end of each piece.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from . import kernels
from .lie import SE2, SE3

GAUSS_NODES = 8
_x, _w = np.polynomial.legendre.leggauss(GAUSS_NODES)
GL_NODES = 0.5 * (_x + 1.0)  # on [0, 1]
GL_WEIGHTS = 0.5 * _w

PLANAR_TURN_PER_STEP = 0.5  # rad of heading change per Gauss-Legendre sub-step at c = 1
NEEDLE_TURN_PER_STEP = 0.25  # (rotation rate + speed) * duration per Magnus sub-step at c = 1
COMPLEX_STEP = 1e-30


def _arrays(base0, controls, durations, substeps):
    return (np.atleast_2d(np.asarray(base0, dtype=float)),
            np.atleast_2d(np.asarray(controls, dtype=float)),
            np.atleast_1d(np.asarray(durations, dtype=float)),
            np.atleast_1d(np.asarray(substeps, dtype=np.int64)))


def _rows(offsets, indices):
    """Sub-step rows of the pieces ``indices`` given per-piece row offsets."""
    return np.concatenate([np.arange(offsets[i], offsets[i + 1]) for i in indices]
                          or [np.zeros(0, np.int64)])


class _Prepared:
    """Common part of prepared pieces: ``count`` pieces of ``substeps`` rows each."""

    def __init__(self, substeps):
        self.substeps = substeps
        self.count = substeps.shape[0]
        self.offsets = np.concatenate([[0], np.cumsum(substeps)])
        self.single = bool(np.all(substeps == 1))
        self.owner = np.arange(self.count) if self.single else np.repeat(np.arange(self.count),
                                                                          substeps)

    def _take_rows(self, indices):
        return indices if self.single else _rows(self.offsets, indices)

    def _stretch(self, stretch):
        if stretch is None:
            return np.ones(self.count)
        return np.broadcast_to(np.asarray(stretch, dtype=float), (self.count,))

    def _sum(self, values):
        """Sum row values (S, ...) per piece."""
        if self.single:
            return values
        return np.stack([np.bincount(self.owner, v, minlength=self.count)
                         for v in np.moveaxis(values, -1, 0)], -1) if values.ndim > 1 else \
            np.bincount(self.owner, values, minlength=self.count)


def planar_heading(v0, w0, a, rho, tau, turn_with_speed):
    """Heading change Theta(tau) at c = 1: the integral of omega*v (car) or omega (segway)."""
    if turn_with_speed:
        return tau * (w0 * v0 + tau * ((w0 * a + rho * v0) / 2.0 + tau * (rho * a / 3.0)))
    return tau * (w0 + tau * (rho / 2.0))


_MAX_STEPS = 2.0 ** 40  # per piece: beyond anything integrable


def _step_count(turns):
    """At least one sub-step; overflowing counts saturate (and are refused by callers
    that bound the total) rather than wrap round."""
    turns = np.nan_to_num(np.ceil(turns), nan=_MAX_STEPS, posinf=_MAX_STEPS)
    return np.clip(turns, 1, _MAX_STEPS).astype(np.int64)


def planar_substeps(base0, controls, durations, turn_with_speed):
    """Sub-step count from the heading rate at c = 1, bounded at the piece's end points."""
    v0, w0 = base0[..., 0], base0[..., 1]
    v1 = v0 + controls[..., 0] * durations
    w1 = w0 + controls[..., 1] * durations
    wmax = np.maximum(np.abs(w0), np.abs(w1))
    rate = wmax * np.maximum(np.abs(v0), np.abs(v1)) if turn_with_speed else wmax
    return _step_count(rate * durations / PLANAR_TURN_PER_STEP)


class PlanarPieces(_Prepared):
    """Car (theta' = omega v) or segway (theta' = omega) pieces ready for any stretch.

    x(c) = c * int_0^d cos(c Theta) v dtau, y likewise with sin, theta(c) = c Theta(d),
    by composite Gauss-Legendre quadrature; Theta and v * weight at the nodes are tables
    made on first use.
    """

    def __init__(self, base0, controls, durations, substeps, turn_with_speed):
        base0, controls, durations, substeps = _arrays(base0, controls, durations, substeps)
        super().__init__(substeps)
        self.base0, self.controls, self.durations = base0, controls, durations
        self.turn_with_speed = turn_with_speed

    @cached_property
    def _tables(self):
        """(heading at the nodes, v * weight at the nodes, total heading) at c = 1."""
        owner = self.owner
        index = np.arange(owner.shape[0]) - self.offsets[:-1][owner]
        h = (self.durations / self.substeps)[owner]
        tau = h[:, None] * (index[:, None] + GL_NODES)
        v0, w0 = self.base0[owner, 0:1], self.base0[owner, 1:2]
        a, rho = self.controls[owner, 0:1], self.controls[owner, 1:2]
        heading = planar_heading(v0, w0, a, rho, tau, self.turn_with_speed)
        weight = (v0 + a * tau) * (h[:, None] * GL_WEIGHTS)
        total = planar_heading(self.base0[:, 0], self.base0[:, 1], self.controls[:, 0],
                               self.controls[:, 1], self.durations, self.turn_with_speed)
        return heading, weight, total

    def take(self, indices) -> PlanarPieces:
        """The prepared pieces ``indices`` only."""
        indices = np.asarray(indices, dtype=np.int64)
        new = PlanarPieces(self.base0[indices], self.controls[indices],
                           self.durations[indices], self.substeps[indices],
                           self.turn_with_speed)
        if "_tables" in self.__dict__:
            heading, weight, total = self._tables
            rows = self._take_rows(indices)
            new.__dict__["_tables"] = heading[rows], weight[rows], total[indices]
        return new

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
        rows = self._take_rows(indices)
        nodes = GAUSS_NODES * self.substeps[indices]
        pieces = np.arange(len(indices))
        owner = np.concatenate([np.repeat(pieces, nodes), pieces])
        phase = 1j * np.concatenate([heading[rows].ravel(), total[indices]])
        weights = np.concatenate([weight[rows].ravel(), np.zeros(len(indices), complex)])
        return owner, nodes.cumsum() - nodes, phase, weights

    def transforms(self, stretch=None, derivative=False):
        """(SE2 batch of end transforms, body twists d/dc or None)."""
        c = self._stretch(stretch)
        heading, weight, total = self._tables
        phi = c[self.owner, None] * heading
        cos, sin = np.cos(phi), np.sin(phi)
        ix = self._sum((cos * weight).sum(1))
        iy = self._sum((sin * weight).sum(1))
        theta = c * total
        pieces = SE2(np.stack([c * ix, c * iy, theta], -1))
        if not derivative:
            return pieces, None
        dx = ix - self._sum((phi * sin * weight).sum(1))
        dy = iy + self._sum((phi * cos * weight).sum(1))
        ct, st = np.cos(theta), np.sin(theta)
        return pieces, np.stack([ct * dx + st * dy, -st * dx + ct * dy, total], -1)


def needle_twist(v, omega, curvature):
    """Body twist of the needle: linear (0, 0, v), angular (curvature * v, 0, omega)."""
    z = np.zeros_like(v)
    return np.stack([z, z, v, curvature * v, z, omega], -1)


def needle_substeps(base0, controls, durations, curvature):
    """Sub-step count from the body rotation rate, the speed and the twist's turning at c = 1."""
    v0, w0 = base0[..., 0], base0[..., 1]
    v1 = v0 + controls[..., 0] * durations
    w1 = w0 + controls[..., 1] * durations
    rate = np.maximum(np.hypot(curvature * v0, w0), np.hypot(curvature * v1, w1))
    # speed, and how fast the twist itself turns (sqrt of its rate of change, in 1/s)
    rate = rate + np.maximum(np.abs(v0), np.abs(v1))
    rate = rate + np.sqrt(np.abs(controls[..., 1]) + curvature * np.abs(controls[..., 0]))
    return _step_count(rate * durations / NEEDLE_TURN_PER_STEP)


def _product_along_steps(rot, trans):
    """SE3 product over axis 1 (the sub-steps of each piece, in order) by pairwise
    reduction: log2(steps) rounds of array products instead of a loop over steps."""
    while rot.shape[1] > 1:
        if rot.shape[1] % 2:  # pad with the identity
            pad = np.zeros_like(rot[:, :1])
            pad[:, 0] = np.eye(3)
            rot = np.concatenate([rot, pad], 1)
            trans = np.concatenate([trans, np.zeros_like(trans[:, :1])], 1)
        first, second = rot[:, 0::2], rot[:, 1::2]
        trans = trans[:, 0::2] + np.einsum("nkij,nkj->nki", first, trans[:, 1::2])
        rot = first @ second
    return SE3(rot[:, 0], trans[:, 0])


def _bracket_right(x, y):
    """Bracket for g' = g A: transposing the left-multiplication Magnus series flips it."""
    return SE3.bracket(y, x)


class NeedlePieces(_Prepared):
    """Needle pieces on SE(3), by a 6th-order Magnus integrator (Blanes, Casas & Ros 2000).

    The body twist is linear in time inside a piece, so one exponential per piece is not
    exact.  Per sub-step of length h, with A = c xi, alpha1 = h A(mid), alpha2 = h^2 A':
    C1 = [alpha1, alpha2], C2 = -[alpha1, C1] / 60, Omega = alpha1 + [-20 alpha1 + C1,
    alpha2 + C2] / 240 (brackets for right multiplication).  Omega is a polynomial in c of
    degree 5; the NumPy path caches its coefficients, the compiled kernel
    (``kernels.needle``) works them out as it goes.  d/dc is taken by a complex step (exact
    to rounding, no cancellation).
    """

    def __init__(self, base0, controls, durations, substeps, curvature):
        base0, controls, durations, substeps = _arrays(base0, controls, durations, substeps)
        super().__init__(substeps)
        self.base0, self.controls, self.durations = base0, controls, durations
        self.curvature = curvature

    @cached_property
    def coefficients(self):
        """B1 ... B5 of Omega(c) per sub-step, padded to (5, pieces, max sub-steps, 6)
        (zero twists are identity sub-steps)."""
        owner = self.owner
        index = np.arange(owner.shape[0]) - self.offsets[:-1][owner]
        base0, controls = self.base0, self.controls
        h = (self.durations / self.substeps)[owner][:, None]
        tau = h[:, 0] * (index + 0.5)
        mid = needle_twist(base0[owner, 0] + controls[owner, 0] * tau,
                           base0[owner, 1] + controls[owner, 1] * tau, self.curvature)
        a1 = h * mid
        a2 = h * h * needle_twist(controls[owner, 0], controls[owner, 1], self.curvature)
        c1 = _bracket_right(a1, a2)
        # the brackets that need c1, then those that need c2, two at a time (fewer calls)
        c2, b3 = _bracket_right(np.stack([a1, c1]), np.stack([c1, a2]))
        c2 = c2 / -60.0
        b4, b5 = _bracket_right(np.stack([a1, c1]), np.stack([c2, c2]))
        out = np.zeros((5, self.count, int(self.substeps.max(initial=1)), 6))
        out[:, owner, index] = np.stack([a1, c1 / -12.0, b3 / 240.0, b4 / -12.0, b5 / 240.0])
        return out

    def take(self, indices) -> NeedlePieces:
        """The prepared pieces ``indices`` only."""
        indices = np.asarray(indices, dtype=np.int64)
        new = NeedlePieces(self.base0[indices], self.controls[indices],
                           self.durations[indices], self.substeps[indices], self.curvature)
        if "coefficients" in self.__dict__:
            new.__dict__["coefficients"] = self.coefficients[
                :, indices, :int(new.substeps.max(initial=1))]
        return new

    def transforms(self, stretch=None, derivative=False):
        """(SE3 batch of end transforms, body twists d/dc or None)."""
        c = np.array(self._stretch(stretch))  # a writable copy: one compiled signature
        if derivative:
            c = c + 1j * COMPLEX_STEP
        kernel = kernels.compiled_needle()
        if kernel is not None:
            result = SE3(*kernel(self.base0, self.controls, self.durations, self.substeps,
                                 self.curvature, c))
        else:
            cs = c[:, None, None]
            b = self.coefficients
            omega = cs * (b[0] + cs * (b[1] + cs * (b[2] + cs * (b[3] + cs * b[4]))))
            steps = SE3.exp(omega)
            result = _product_along_steps(steps.rotation, steps.translation)
        if not derivative:
            return result, None
        value = SE3(result.rotation.real, result.translation.real)
        d_rot = result.rotation.imag / COMPLEX_STEP
        d_trans = result.translation.imag / COMPLEX_STEP
        rt = np.swapaxes(value.rotation, -1, -2)
        w_hat = rt @ d_rot
        body_w = np.stack([w_hat[:, 2, 1], w_hat[:, 0, 2], w_hat[:, 1, 0]], -1)
        body_v = np.einsum("nij,nj->ni", rt, d_trans)
        return value, np.concatenate([body_v, body_w], -1)
