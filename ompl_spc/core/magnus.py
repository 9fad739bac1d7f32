"""Pieces of any system by a 6th-order Magnus integrator on three Gauss-Legendre nodes
(Blanes, Casas & Ros 2000), evaluated at any stretch factors.

Per sub-step of length h, with the twist A_i at the nodes 1/2 -+ sqrt(15)/10 and 1/2:
a1 = h A_2, a2 = sqrt(15)/3 h (A_3 - A_1), a3 = 10/3 h (A_3 - 2 A_2 + A_1),
C1 = [a1, a2], C2 = -[a1, 2 a3 + C1] / 60, Omega = a1 + a3 / 12 + [-20 a1 - a3 + C1,
a2 + C2] / 240, with brackets for g' = g A (right multiplication: the series of Y' = A Y
with every bracket reversed).  Stretched by c every A_i is c A_i, so Omega(c) is a
polynomial of degree 5 in c whose coefficients follow from the twists at the nodes, which
are evaluated once per piece; evaluating a piece is then exp(Omega(c)) per sub-step and
their product.  On SE(3) and SO(3) all of that is compiled (``kernels``); elsewhere, or
without numba, the coefficients are computed once and the rest runs in NumPy on the
group's own ``exp`` and ``compose``.  d/dc is a complex step (exact to rounding, no cancellation).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from . import kernels
from .pieces import Pieces, one_step_count, step_count

_ROOT = np.sqrt(15.0)
NODES = kernels.MAGNUS_NODES
TURN_PER_STEP = kernels.MAGNUS_TURN_PER_STEP
COMPLEX_STEP = 1e-30


def _coefficients(group, xi, h):
    """B1 ... B5 of Omega(c) = c B1 + c^2 B2 + ... + c^5 B5, from the twists (rows, 3, dim)
    at the nodes and the sub-step lengths (rows,)."""
    def br(x, y):  # bracket for right multiplication
        return group.bracket(y, x)

    h = h[:, None]
    a1 = h * xi[:, 1]
    a2 = (_ROOT / 3.0) * h * (xi[:, 2] - xi[:, 0])
    a3 = (10.0 / 3.0) * h * (xi[:, 2] - 2.0 * xi[:, 1] + xi[:, 0])
    k1 = br(a1, a2)
    lead = -20.0 * a1 - a3
    a13, a1k = br(a1, a3), br(a1, k1)
    return np.stack([
        a1 + a3 / 12.0,
        br(lead, a2) / 240.0,
        (br(lead, a13) / -30.0 + br(k1, a2)) / 240.0,
        (br(lead, a1k) / -60.0 + br(k1, a13) / -30.0) / 240.0,
        br(k1, a1k) / (-60.0 * 240.0)])


class MagnusPieces(Pieces):
    """Pieces of any group, ready for any stretch (see the module)."""

    @staticmethod
    def substeps(system, base0, controls, durations):
        """From the twist sampled along the piece: its largest angular and linear parts and
        how fast it turns (the square root of its angular part's rate of change)."""
        xi, spacing = system.probes(base0, controls, durations)
        return _step_count(system.group, xi, spacing, durations)

    @staticmethod
    def flow(system, base0, control, duration):
        """One piece at c = 1 from the identity: ``transforms`` for a single piece without
        the bookkeeping of batches (the propagator's and the simulator's step)."""
        group = system.group
        xi, spacing = system.probes(base0, control, duration)
        steps = one_step_count(_step_count(group, xi, spacing, duration, counted=False))
        h = duration / steps
        times = h * (np.arange(steps)[:, None] + NODES)
        nodes = system.twist(base0 + control * times[..., None])  # (steps, 3, dim)
        compiled = kernels.compiled_magnus() if group.name in kernels.COMPILED else None
        if compiled is not None:
            return kernels.evaluate(compiled, group, nodes[None], np.array([h]),
                                    np.array([steps]), np.ones(1))[0]
        b = _coefficients(group, nodes, np.full(steps, h))
        return _product_along_steps(group.exp(b.sum(0))[None])[0]

    @staticmethod
    def warm_up(system):
        if system.group.name in kernels.COMPILED:
            kernels.compiled_magnus()
        if system.group.name == "SE3":
            kernels.compiled_chain()

    @cached_property
    def node_twists(self):
        """The twist at the three nodes of every sub-step at c = 1, padded to (pieces, max
        sub-steps, 3, dim) (zero twists are identity sub-steps)."""
        times, _ = self.row_times(NODES)
        index = np.arange(self.owner.shape[0]) - self.offsets[:-1][self.owner]
        out = np.zeros((self.count, int(self.substeps.max(initial=1)), 3,
                        self.system.group.dim))
        out[self.owner, index] = self.twist_at(times)
        return out

    @cached_property
    def step_lengths(self):
        return self.durations / self.substeps

    @cached_property
    def coefficients(self):
        """B1 ... B5 per sub-step, (5, pieces, max sub-steps, dim)."""
        twists = self.node_twists
        h = np.broadcast_to(self.step_lengths[:, None], twists.shape[:2])
        rows = _coefficients(self.system.group, twists.reshape(-1, 3, twists.shape[-1]),
                             h.reshape(-1))
        return rows.reshape((5,) + twists.shape[:2] + (twists.shape[-1],))

    def carry(self, new, indices):
        steps = int(new.substeps.max(initial=1))
        if "node_twists" in self.__dict__:
            new.__dict__["node_twists"] = self.node_twists[indices, :steps]
        if "coefficients" in self.__dict__:
            new.__dict__["coefficients"] = self.coefficients[:, indices, :steps]

    @property
    def chain(self):
        """``MagnusChain`` on SE(3) when the kernel is compiled, else None (matrices)."""
        if self.system.group.name == "SE3" and kernels.compiled_chain() is not None:
            return MagnusChain
        return None

    def transforms(self, stretch=None, derivative=False):
        """(group batch of end transforms, body twists d/dc or None)."""
        group = self.system.group
        c = np.array(self.stretch(stretch))  # a writable copy: one compiled signature
        if derivative:
            c = c + 1j * COMPLEX_STEP
        compiled = kernels.compiled_magnus() if group.name in kernels.COMPILED else None
        if compiled is not None:
            result = kernels.evaluate(compiled, group, self.node_twists, self.step_lengths,
                                      self.substeps, c)
        else:
            cs = c[:, None, None]
            b = self.coefficients
            omega = cs * (b[0] + cs * (b[1] + cs * (b[2] + cs * (b[3] + cs * b[4]))))
            result = _product_along_steps(group.exp(omega))
        if not derivative:
            return result, None
        return result.complex_step(COMPLEX_STEP)


class MagnusChain:
    """``G_0 s_1(c_1) G_1 ... s_k(c_k) G_k`` on SE(3) and its Jacobian in one compiled call
    (``kernels.se3_chain``): the matrix path of ``StretchModel`` makes some twenty NumPy
    calls on small arrays per evaluation, whose overhead, not arithmetic, is the cost.  The
    gaps and the pieces' node twists are taken once here; only c changes per call."""

    def __init__(self, trajectory, indices):
        at, inverse = trajectory.knot_matrices
        ends = np.append(indices[1:], trajectory.n_pieces)
        self.gaps = np.ascontiguousarray(np.concatenate([at[indices[:1]],
                                                         inverse[indices + 1] @ at[ends]]))
        prepared = trajectory.prepared
        self.substeps = np.ascontiguousarray(prepared.substeps[indices], dtype=np.int64)
        steps = int(self.substeps.max(initial=1))
        self.twists = np.ascontiguousarray(prepared.node_twists[indices, :steps])
        self.steps = np.ascontiguousarray(prepared.step_lengths[indices], dtype=float)
        self.kernel = kernels.compiled_chain()

    def final(self, c):
        return self.kernel(self.twists, self.steps, self.substeps, np.array(c, dtype=float),
                           self.gaps, False, COMPLEX_STEP)[0]

    def final_and_jacobian(self, c):
        """Final pose and, sorted, d(final)/dc as body twists (see ``StretchModel``)."""
        return self.kernel(self.twists, self.steps, self.substeps, np.array(c, dtype=float),
                           self.gaps, True, COMPLEX_STEP)


def _step_count(group, xi, spacing, durations, counted=True):
    """Sub-steps from the probes (or, not ``counted``, the amount of turning they see)."""
    angular, linear = xi[..., group.angular], xi[..., group.linear]
    rate = np.sqrt((angular * angular).sum(-1)).max(-1) + \
        np.sqrt((linear * linear).sum(-1)).max(-1)
    change = np.abs(angular[..., 1:, :] - angular[..., :-1, :]).sum(-1).max(-1, initial=0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        turning = np.where(spacing > 0, change / spacing, 0.0)
    amount = (rate + np.sqrt(turning)) * np.asarray(durations, dtype=float) / TURN_PER_STEP
    return step_count(amount) if counted else amount


def _product_along_steps(steps):
    """Product over axis 1 (the sub-steps of each piece, in order) by pairwise reduction:
    log2(steps) rounds of batched products instead of a loop over steps."""
    group = type(steps)
    while steps.batch_shape[1] > 1:
        if steps.batch_shape[1] % 2:  # pad with the identity
            steps = group.concatenate([steps, group.identity((steps.batch_shape[0], 1))], axis=1)
        steps = steps[:, 0::2].compose(steps[:, 1::2])
    return steps[:, 0]
