"""Pieces of the general form g' = g xi(z, u), z' = f(z, u) (SPEC section 6), and the change
of a piece that leaves the rest of the path as it was.

**Integration.** Base and fibre together, by the Runge-Kutta-Munthe-Kaas method of order 4:
on each sub-step the fibre is g exp(Omega) with Omega(0) = 0 and

    Omega' = dexp^-1_{-Omega}(xi) = xi + [Omega, xi] / 2 + [Omega, [Omega, xi]] / 12,

integrated with z' = f(z, u) by the classical RK4 tableau (the truncated series keeps order 4;
on R^n it is RK4 itself).  Sub-step counts are fixed by the unchanged piece, so the end state
is a smooth function of the piece's parameters (paper section 8).  A first-order robot (no
base), and any robot whose twist does not follow its base (the kinematic car, a trailer),
has a constant twist along a piece: its end transform is exp(d xi(u)), exactly, and only the
base is integrated (RK4).

**Base-preserving deformation** (SYSTEMS_NOTES, "The general form").  In the paper's form a
stretch (u / c, c d) keeps a piece's base curve.  Here a piece's parameters p = (u, d) are
moved along one direction n of the null space of d z_end / dp, the one that moves the fibre
most (the leading right singular vector of the fibre's Jacobian on that null space; so a
driftless robot's "same path, other speed" direction, which moves nothing, is never taken),
and the end base is restored by a few chord-Newton steps on p.  The deformation parameter
is c (c = 1: the piece as it is), so every correction algorithm written for stretch factors
(Newton over a few pieces, Algorithm 2, the simplifier) works on these pieces unchanged:
each piece is a one-piece window whose end base, and so the rest of the path, stays put.
Coordinates are scaled (controls by half their range, the duration by itself) so that the
direction does not depend on units.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .pieces import PROBES, Pieces, one_step_count, step_count

STEP_AMOUNT = 0.07  # (turn rate + speed + |z'|) * h per sub-step at c = 1
PROBE_STEPS = 8  # RK4 steps of the probe that sets a piece's sub-steps
DIFFERENCE = 1e-6  # step (scaled coordinates, and in c) of the finite differences
COMPLEX_STEP = 1e-30  # imaginary step of complex-step derivatives
RESTORE_STEPS = 12  # chord-Newton steps restoring the end base
ADMISSIBLE_STEPS = 6  # of them at a bound: slower convergence counts as not admissible
RESTORED = 1e-12  # end base error at which the restoration stops
CONVERGED = 1e-7  # an error below this is below RESTORED after one more Newton step
BOUND_SHARE = 0.98  # share of the way to a control limit the linear deformation may go
MAX_MOVE = 4.0  # largest deformation parameter (c - 1: scaled units along the direction)
BOUND_HALVINGS = 6  # halvings of a bound whose restored deformation is not admissible
BASE_SLACK = 1e-9  # a base may sit this far outside its limits (the path check's slack)
ROOM_FLOOR = 0.05  # least unit of a control near its limit (share of half its range)


def _rkmk4(system, z, u, h):
    """One RK4 (Munthe-Kaas) step of (z, Omega) from (z, 0) for rows of pieces: (z, Omega)."""
    bracket = system.group.bracket

    def field(zz, omega):
        xi, rate = system.flow_rates(zz, u)
        inner = bracket(omega, xi)
        return rate, xi + 0.5 * inner + bracket(omega, inner) / 12.0

    h = h[:, None]
    k1z, k1o = field(z, np.zeros((z.shape[0], system.group.dim)))
    k2z, k2o = field(z + 0.5 * h * k1z, 0.5 * h * k1o)
    k3z, k3o = field(z + 0.5 * h * k2z, 0.5 * h * k2o)
    k4z, k4o = field(z + h * k3z, h * k3o)
    return (z + h / 6.0 * (k1z + 2.0 * (k2z + k3z) + k4z),
            h / 6.0 * (k1o + 2.0 * (k2o + k3o) + k4o))


def _rk4_base(system, z, u, h):
    """One RK4 step of the base alone."""
    h = h[:, None]
    rate = system.base_rate
    k1 = rate(z, u)
    k2 = rate(z + 0.5 * h * k1, u)
    k3 = rate(z + 0.5 * h * k2, u)
    k4 = rate(z + h * k3, u)
    return z + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


def integrate(system, base0, controls, durations, substeps, fibre=True, base=True):
    """(end bases (n, m) or None, end transforms from the identity (batch of n) or None) of
    pieces, each in its own number of equal sub-steps."""
    group = system.group
    durations = np.asarray(durations, dtype=float)
    n = durations.shape[0]
    base0 = np.asarray(base0, dtype=float).reshape(n, system.m)
    constant = not system.twist_follows_base
    moved = None
    if fibre and constant:  # the twist is constant along the piece: exact
        moved = group.exp(durations[:, None] * system.twist(base0, controls))
    if system.m == 0:
        return base0.copy(), moved
    if constant and not base:
        return None, moved
    substeps = np.asarray(substeps, dtype=np.int64)
    h = durations / substeps
    z = base0.copy()
    joint = fibre and not constant
    if joint:
        moved = group.identity((n,))
    for j in range(int(substeps.max(initial=1))):
        hj = np.where(j < substeps, h, 0.0)
        if joint:
            z, omega = _rkmk4(system, z, controls, hj)
            moved = moved.compose(group.exp(omega))
        else:
            z = _rk4_base(system, z, controls, hj)
    return z, moved


def _probe(system, base0, controls, durations):
    """Base states at ``PROBE_STEPS + 1`` evenly spaced times of each piece (n, P, m)."""
    h = np.asarray(durations, dtype=float) / PROBE_STEPS
    z = np.array(base0, dtype=float)
    out = [z]
    for _ in range(PROBE_STEPS):
        z = _rk4_base(system, z, controls, h)
        out.append(z)
    return np.stack(out, axis=1)


def _amount(system, base0, controls, durations):
    """Sub-steps each piece needs (as a real number), from its probed base path."""
    group = system.group
    if system.m == 0:
        return np.zeros(np.shape(durations))
    z = _probe(system, base0, controls, durations)
    u = np.broadcast_to(controls[:, None, :], z.shape[:2] + (system.k,))
    rate = np.linalg.norm(system.rate(z, u), axis=-1) + _stiffness(system, z, u)
    if system.twist_follows_base:  # the fibre is integrated along with the base
        xi = system.twist(z, u)
        rate = rate + np.linalg.norm(xi[..., group.angular], axis=-1) \
            + np.linalg.norm(xi[..., group.linear], axis=-1)
    return rate.max(axis=-1) * np.asarray(durations, dtype=float) / STEP_AMOUNT


def _rows(system, base0, controls, durations):
    """Pieces as rows: bases (n, m), controls (n, k), durations (n,)."""
    durations = np.atleast_1d(np.asarray(durations, dtype=float))
    n = durations.shape[0]
    return (np.asarray(base0, dtype=float).reshape(n, system.m),
            np.asarray(controls, dtype=float).reshape(n, system.k), durations)


def _stiffness(system, z, u):
    """|d z' / d z| (Frobenius, by differences): the base dynamics' own rate (1/s)."""
    bumps = DIFFERENCE * np.eye(system.m)
    rates = system.rate(z[..., None, :] + bumps, u[..., None, :])  # (..., m, m)
    change = (rates - system.rate(z, u)[..., None, :]) / DIFFERENCE
    return np.sqrt((change * change).sum(axis=(-1, -2)))


class GeneralPieces(Pieces):
    """Pieces of a general-form system, ready for any deformation parameters (the module)."""

    def __init__(self, system, base0, controls, durations, substeps):
        super().__init__(system, base0, controls, durations, substeps)
        self._offsets = np.zeros((self.count, system.window * (system.k + 1)))  # restorations
        self._last = (None, None)  # (c, parameters) of the last ``deformed``

    @staticmethod
    def substeps(system, base0, controls, durations):
        base0, controls, durations = _rows(system, base0, controls, durations)
        return step_count(_amount(system, base0, controls, durations))

    @staticmethod
    def probes(system, base0, controls, durations):
        """Twists at ``PROBES`` evenly spaced times of each piece (n, PROBES, dim) and the
        times' spacing, along the integrated base."""
        shape = np.shape(durations)
        base0, controls, durations = _rows(system, base0, controls, durations)
        n = durations.shape[0]
        if system.m == 0:
            z = np.zeros((n, PROBES, 0))
        else:
            steps = GeneralPieces.substeps(system, base0, controls, durations)
            share = np.maximum(1, np.ceil(steps / (PROBES - 1))).astype(np.int64)
            z = [base0]
            for _ in range(PROBES - 1):
                z.append(integrate(system, z[-1], controls, durations / (PROBES - 1), share,
                                   fibre=False)[0])
            z = np.stack(z, axis=1)
        u = np.broadcast_to(controls[:, None, :], (n, PROBES, system.k))
        xi = system.twist(z, u)
        return xi.reshape(shape + xi.shape[-2:]), (durations / (PROBES - 1)).reshape(shape)

    @staticmethod
    def base_knots(system, start, controls, durations, substeps=None):
        """Base states at the piece boundaries, integrated piece after piece, and the
        sub-steps (set piece by piece from the base the piece starts from, if not given)."""
        n = durations.shape[0]
        if system.m == 0:
            steps = np.ones(n, np.int64) if substeps is None else np.asarray(substeps)
            return np.zeros((n + 1, 0)), steps.astype(np.int64)
        knots = np.empty((n + 1, system.m))
        knots[0] = start
        steps = np.empty(n, np.int64) if substeps is None else np.asarray(substeps, np.int64)
        for i in range(n):
            z, u, d = knots[i:i + 1], controls[i:i + 1], durations[i:i + 1]
            if substeps is None:
                steps[i] = one_step_count(_amount(system, z, u, d)[0])
            knots[i + 1] = integrate(system, z, u, d, steps[i:i + 1], fibre=False)[0][0]
        return knots, steps

    @staticmethod
    def end_base(system, base0, controls, durations, substeps=None):
        base0, controls, durations = _rows(system, base0, controls, durations)
        if substeps is None:
            substeps = GeneralPieces.substeps(system, base0, controls, durations)
        return integrate(system, base0, controls, durations, substeps, fibre=False)[0]

    @staticmethod
    def flow(system, base0, control, duration):
        """One piece from the identity: (end transform, end base)."""
        z, u, d = base0.reshape(1, system.m), control.reshape(1, system.k), np.array([duration])
        steps = [1] if system.m == 0 else [one_step_count(_amount(system, z, u, d)[0])]
        end, moved = integrate(system, z, u, d, np.array(steps, np.int64))
        return moved[0], end[0]

    # --- the deformation ----------------------------------------------------------------
    @cached_property
    def window_parts(self):
        """(controls (n, w, k), durations (n, w), sub-steps (n, w), whether the window is
        whole (n,)) of the window of ``system.window`` pieces each piece starts."""
        w = self.system.window
        index = np.arange(self.count)[:, None] + np.arange(w)
        whole = index[:, -1] < self.count
        index = np.minimum(index, self.count - 1)
        return self.controls[index], self.durations[index], self.substeps[index], whole

    @cached_property
    def scale(self):
        """Per window and parameter (each piece's controls, then its duration): the unit of
        scaled coordinates.  Controls: half their range, or for a twist that does not
        follow the base (driftless robots: a speed and a duration trade freely) the room
        to the nearer limit, so that the direction moves what can move (a reversing speed
        just above its limit would stop a deformation at once)."""
        low, high = self.system.limits.control_bounds()
        half = 0.5 * (high - low)
        half = np.where(np.isfinite(half) & (half > 0), half, 1.0)
        controls, durations, _, _ = self.window_parts
        unit = np.broadcast_to(half, controls.shape)
        if not self.system.twist_follows_base:
            room = np.minimum(controls - low, high - controls)
            unit = np.clip(np.nan_to_num(room, nan=np.inf), ROOM_FLOOR * half, half)
        d = np.where(durations > 1e-9, durations, 1e-3)
        return np.concatenate([unit, d[..., None]], axis=2).reshape(self.count, -1)

    @cached_property
    def parameters(self):
        """(controls, duration) of every piece of every window, (n, w (k + 1))."""
        controls, durations, _, _ = self.window_parts
        return np.concatenate([controls, durations[..., None]], axis=2).reshape(self.count, -1)

    def split(self, parameters):
        """(controls (rows, w, k), durations (rows, w)) of window parameters."""
        p = parameters.reshape(len(parameters), self.system.window, self.system.k + 1)
        return p[..., :-1], np.maximum(p[..., -1], 0.0)

    def _evaluate(self, parameters, fibre=True, owner=slice(None), base=True):
        """End bases and transforms of the windows ``owner`` with other parameters."""
        controls, durations = self.split(parameters)
        substeps = self.window_parts[2][owner]
        z, moved = self.base0[owner], None
        with np.errstate(invalid="ignore", over="ignore"):  # far deformations: refused later
            for j in range(self.system.window):
                last = j == self.system.window - 1
                z, step = integrate(self.system, z, controls[:, j], durations[:, j],
                                    substeps[:, j], fibre, base or not last)
                moved = step if moved is None or step is None else moved.compose(step)
        return z, moved

    @cached_property
    def _free(self):
        """Parameters that may move (n, w (k + 1)): controls not at a limit, durations."""
        low, high = self.system.limits.control_bounds()
        margin = 1e-9 * np.maximum(high - low, 1.0)
        controls, durations, _, _ = self.window_parts
        inside = (controls > low + margin) & (controls < high - margin)
        return np.concatenate([inside, np.ones(durations.shape + (1,), bool)],
                              axis=2).reshape(self.count, -1)

    @cached_property
    def _directions(self):
        """(direction (n, W), pseudo-inverse of d z_end / dq (n, W, m)) in scaled q, W the
        window's parameters."""
        system, n, width = self.system, self.count, self.parameters.shape[1]
        moved = self._evaluate(self.parameters, base=False)[1]
        steps = DIFFERENCE * np.concatenate([np.eye(width), -np.eye(width)])  # (2w, w)
        shifted = (self.parameters[:, None, :] + steps[None] * self.scale[:, None, :])
        rows = shifted.reshape(-1, width)
        owner = np.repeat(np.arange(n), 2 * width)
        z, t = self._evaluate(rows, owner=owner)
        change = moved[owner].inverse().compose(t).log().reshape(n, 2, width, -1)
        jac_g = np.swapaxes((change[:, 0] - change[:, 1]) / (2 * DIFFERENCE), 1, 2)
        z = z.reshape(n, 2, width, system.m)
        jac_z = np.swapaxes((z[:, 0] - z[:, 1]) / (2 * DIFFERENCE), 1, 2)  # (n, m, w)
        free = self._free[:, None, :]  # a control at its limit stays there
        jac_g, jac_z = jac_g * free, jac_z * free
        if system.m:
            _, sing, vt = np.linalg.svd(jac_z, full_matrices=True)
            null = np.swapaxes(vt[:, system.m:, :], 1, 2)  # (n, w, w - m)
            inverse = np.linalg.pinv(jac_z)  # (n, w, m)
        else:
            null = np.broadcast_to(np.eye(width), (n, width, width))
            inverse = np.zeros((n, width, 0))
        if null.shape[2] == 0:
            return np.zeros((n, width)), inverse
        _, _, wt = np.linalg.svd(jac_g @ null)
        direction = (null @ wt[:, 0, :, None])[..., 0]
        lead = np.where(np.abs(direction[:, -1]) > 1e-9, direction[:, -1],
                        direction[np.arange(n), np.argmax(np.abs(direction), axis=1)])
        return direction * np.where(lead < 0, -1.0, 1.0)[:, None], inverse

    def deformed(self, stretch):
        """(controls (n, w, k), durations (n, w)) of the windows at deformation parameters c
        (kept for ``transforms`` at the same c)."""
        c = self.stretch(stretch)
        p = self._deform(np.arange(self.count), c)
        self._last = (c.tobytes(), p)
        return self.split(p)

    def _deform(self, owner, c, warm=True, steps=RESTORE_STEPS):
        """Parameters (rows, k + 1) of the pieces ``owner`` at deformation parameters c: a
        step along the direction, then Newton steps back to the end base, each along the
        pseudo-inverse's columns with their Jacobian from one batch of differences; with
        ``warm`` started from (and kept for the next call) the last restoration's offset;
        at most ``steps`` Newton steps."""
        p = self.parameters[owner].copy()
        moving = np.nonzero(c != 1.0)[0]
        if not moving.size:
            return p
        owner = owner[moving]
        direction, inverse = self._directions
        scale = self.scale[owner]
        linear = p[moving] + (c[moving] - 1.0)[:, None] * direction[owner] * scale
        q = linear + self._offsets[owner] if warm else linear
        m = self.system.m
        if m:
            target, back = self._target[owner], inverse[owner] * scale[:, :, None]  # (r, w, m)
            rows = np.repeat(owner, m + 1)
            bumps = np.concatenate([np.zeros((len(owner), 1, q.shape[1])),
                                    DIFFERENCE * np.swapaxes(back, 1, 2)], axis=1)
            for _ in range(steps):
                trial = (q[:, None, :] + bumps).reshape(-1, q.shape[1])
                z = self._evaluate(trial, False, rows)[0].reshape(len(owner), m + 1, m)
                error = z[:, 0] - target
                largest = np.max(np.abs(error), initial=0.0)
                if not largest > RESTORED:
                    break
                jac = np.swapaxes(z[:, 1:] - z[:, :1], 1, 2) / DIFFERENCE  # (r, m, m)
                try:
                    step = np.linalg.solve(jac, error[..., None])[..., 0]
                except np.linalg.LinAlgError:
                    step = error
                q = q - (back @ step[..., None])[..., 0]
                if largest < CONVERGED:  # Newton's next error is below RESTORED: done
                    break
            if warm:
                self._offsets[owner] = q - linear
        p[moving] = q
        p[:, -1] = np.maximum(p[:, -1], 0.0)
        return p

    @cached_property
    def _target(self):
        """End bases of the pieces as they are: what a deformation keeps."""
        return self._evaluate(self.parameters, fibre=False)[0]

    def stretch_bounds(self):
        """(low, high) of c per piece: the linear deformation keeps controls within their
        limits and the duration positive."""
        direction, _ = self._directions
        lower, upper = self._parameter_bounds()
        rate = direction * self.scale
        with np.errstate(divide="ignore", invalid="ignore"):
            to_low = (lower - self.parameters) / rate
            to_high = (upper - self.parameters) / rate
        below = np.where(rate > 0, to_low, np.where(rate < 0, to_high, -np.inf))
        above = np.where(rate > 0, to_high, np.where(rate < 0, to_low, np.inf))
        lo = 1.0 + BOUND_SHARE * np.minimum(np.nan_to_num(below.max(axis=1), nan=0.0), 0.0)
        hi = 1.0 + BOUND_SHARE * np.maximum(np.nan_to_num(above.min(axis=1), nan=0.0), 0.0)
        still = ~np.any(direction != 0, axis=1) | ~self.window_parts[3]
        lo, hi = np.where(still, 1.0, lo), np.where(still, 1.0, np.minimum(hi, MAX_MOVE))
        if self.system.m:
            lo, hi = self._admissible(lo, hi)
        return lo, hi

    def _parameter_bounds(self):
        """(low, high) of every window parameter (n, W): the control limits, durations >= 0."""
        low, high = self.system.limits.control_bounds()
        shape = self.window_parts[1].shape + (1,)
        k = self.system.k
        lower = np.concatenate([np.broadcast_to(low, shape[:-1] + (k,)), np.zeros(shape)], 2)
        upper = np.concatenate([np.broadcast_to(high, shape[:-1] + (k,)),
                                np.full(shape, np.inf)], 2)
        return lower.reshape(self.count, -1), upper.reshape(self.count, -1)

    def _admissible(self, lo, hi):
        """Bounds moved towards 1 until the restored deformation there keeps the controls
        within their limits, the end base where it was (the restoration is nonlinear) and
        the base at the window's inner knots within its limits."""
        n = self.count
        owner = np.tile(np.arange(n), 2)
        lower, upper = (np.tile(bound, (2, 1)) for bound in self._parameter_bounds())
        target = np.tile(self._target, (2, 1))
        c = np.concatenate([lo, hi])
        low, high = self.system.limits.base_bounds()
        for halving in range(BOUND_HALVINGS + 1):
            p = self._deform(owner, c, warm=False, steps=ADMISSIBLE_STEPS)
            bases = self._knot_bases(p, owner)
            error = np.abs(bases[:, -1] - target).max(axis=1, initial=0.0)
            inner = bases[:, :-1]  # only the end base is kept: the inner ones must stay
            outside = np.any((inner < low - BASE_SLACK) | (inner > high + BASE_SLACK),
                             axis=(1, 2))  # within the limits the path's check holds
            bad = (np.any(p < lower, axis=1) | np.any(p > upper, axis=1)
                   | ~(error <= 1e3 * RESTORED) | outside)
            if not np.any(bad):
                break
            c = np.where(bad, 1.0 if halving == BOUND_HALVINGS else 1.0 + 0.5 * (c - 1.0), c)
        return c[:n], c[n:]

    def _knot_bases(self, parameters, owner):
        """Bases at the end of every piece of the windows ``owner`` with other parameters
        (rows, window, m): the last is the window's end base."""
        controls, durations = self.split(parameters)
        substeps = self.window_parts[2][owner]
        z, out = self.base0[owner], []
        with np.errstate(invalid="ignore", over="ignore"):  # far deformations: refused
            for j in range(self.system.window):
                z = integrate(self.system, z, controls[:, j], durations[:, j], substeps[:, j],
                              fibre=False)[0]
                out.append(z)
        return np.stack(out, axis=1)

    def carry(self, new, indices):
        new.__dict__["window_parts"] = tuple(part[indices] for part in self.window_parts)
        for name in ("scale", "parameters", "_target", "_free", "_anchor"):
            if name in self.__dict__:
                new.__dict__[name] = self.__dict__[name][indices]
        new._offsets = self._offsets[indices].copy()
        if "_directions" in self.__dict__:
            direction, inverse = self._directions
            new.__dict__["_directions"] = direction[indices], inverse[indices]

    def _complex_step(self, c):
        """Transforms and d/dc of a first-order robot's pieces by one complex step: the
        deformation is linear in c and the transform exp(d xi(u)) complex-safe."""
        direction, _ = self._directions
        p = self.parameters + (c + 1j * COMPLEX_STEP - 1.0)[:, None] * direction * self.scale
        xi = self.system.raw_twist(np.zeros((self.count, 0)), p[:, :-1])
        value, twists = self.system.group.exp(p[:, -1:] * xi).complex_step(COMPLEX_STEP)
        return value, twists

    @cached_property
    def _anchor(self):
        """T_W(1)^-1 T_1(1) per window: what turns a window's transform into its first
        piece's, the others as they are."""
        first = integrate(self.system, self.base0, self.controls, self.durations,
                          self.substeps, base=False)[1]
        return self._evaluate(self.parameters, base=False)[1].inverse().compose(first)

    def _effective(self, moved, owner=slice(None)):
        """Window transforms T_W(c) as the first piece's effective transform
        T_W(c) T_W(1)^-1 T_1(1): the window's later pieces stay in the chain as they were,
        so the final pose is a product over pieces as for one-piece changes."""
        if self.system.window == 1:
            return moved
        return moved.compose(self._anchor[owner])

    def transforms(self, stretch=None, derivative=False):
        """(group batch of end transforms, body twists d/dc or None); d/dc by central
        differences, the three deformations of a piece restored in one batch."""
        c = self.stretch(stretch)
        n, group = self.count, self.system.group
        if derivative and not self.system.m and self.system.complex_twist:
            return self._complex_step(c)
        if not derivative:
            known, p = self._last
            p = p if known == c.tobytes() else self._deform(np.arange(n), c)
            return self._effective(self._evaluate(p, base=False)[1]), None
        owner = np.tile(np.arange(n), 3)
        moved = self._evaluate(self._deform(owner, np.concatenate(
            [c, c + DIFFERENCE, c - DIFFERENCE])), owner=owner, base=False)[1]
        moved = self._effective(moved, owner)
        here, up, down = moved[:n], moved[n:2 * n], moved[2 * n:]
        inverse = here.inverse()
        twists = (inverse.compose(up).log() - inverse.compose(down).log()) / (2.0 * DIFFERENCE)
        return here, np.asarray(twists, dtype=float).reshape(n, group.dim)
