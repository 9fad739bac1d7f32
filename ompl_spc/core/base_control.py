"""Base-space control: the base z is directly actuated (z' = u).

``transition`` drives it to a target with one constant-control piece: the straight line
in Z, run at the largest admissible rate, reaches it exactly and stays within the (box)
base limits (RRT-Correct's Extend, the post-processor's base gap).  ``BaseTracker`` keeps
it on a reference closed loop while a plan is executed (tracking).
"""

from __future__ import annotations

import numpy as np

from .system import Limits


def base_grid(limits: Limits, per_axis: int, cap: int | None = None):
    """``per_axis`` base values per axis within the limits, all their combinations: shape
    (G, m); with ``cap``, fewer per axis (at least 2) when G would exceed it."""
    low, high = limits.base_bounds()
    m = len(low)
    if cap is not None:
        per_axis = max(2, min(per_axis, int(np.floor(cap ** (1.0 / m) + 1e-9))))
    axes = [np.linspace(low[k], high[k], per_axis) for k in range(m)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, m)


def transition(limits: Limits, base_from, base_to, min_duration=1e-3, rate=1.0):
    """(controls (..., m), durations (...,)) driving base ``base_from`` to ``base_to``.

    ``rate`` is the fraction of the control limits used: below 1 the piece can later be
    compressed by SPC (a stretch factor c needs |u| / c within the limits).  Batched over
    leading axes; zero gaps give zero controls for ``min_duration``.
    """
    gap = np.asarray(base_to, dtype=float) - np.asarray(base_from, dtype=float)
    low, high = limits.control_bounds()
    low, high = rate * low, rate * high
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(gap > 0, gap / high, np.where(gap < 0, gap / low, 0.0))
    duration = np.maximum(np.max(need, axis=-1), min_duration)
    return gap / duration[..., None], duration


class BaseTracker:
    """A PI loop on the base around the reference's own controls: the robot's
    speed and turn-rate loop (the Segway's built-in controller of paper section 7).  Gains
    ``(kp, ki)`` in 1/s and 1/s^2; the output is clipped to the control limits."""

    def __init__(self, limits: Limits, gains=(2.0, 0.5)):
        self.limits = limits
        self.kp, self.ki = gains
        self.integral = np.zeros(len(limits.base_names))

    def controls(self, reference_base, reference_controls, measured_base, dt):
        error = np.asarray(reference_base, float) - np.asarray(measured_base, float)
        self.integral += error * dt
        out = np.asarray(reference_controls, float) + self.kp * error + self.ki * self.integral
        return np.clip(out, *self.limits.control_bounds())


# --- the general form (SPEC section 6): z' = f(z, u), controls not the base's rates -------
REACH_PIECES = 3  # at most this many pieces in a transition of the general form
REACH_TRIES = 8  # initial guesses of a transition, refined side by side
REACH_STEPS = 25  # Gauss-Newton steps of a transition
REACH_TOLERANCE = 1e-9  # end base error of a transition that counts as reached
_DIFFERENCE = 1e-6  # step (scaled parameters) of the transition's finite differences
COARSE = 8  # the search integrates with 1/COARSE of the sub-steps, then polishes one
COARSE_TOLERANCE = 1e-2  # end base error of the coarse search worth polishing
POLISH_STEPS = 6  # Gauss-Newton steps with the sub-steps of the final pieces


def control_grid(limits: Limits, per_axis: int = 5):
    """Control values per axis, all their combinations (G, k): the extremes of each
    control's limits and values between (with 0 and the midpoints on either side of it
    when the limits contain 0, else evenly spaced)."""
    low, high = limits.control_bounds()
    axes = []
    for lo, hi in zip(low.tolist(), high.tolist(), strict=True):
        if lo < 0.0 < hi:
            values = [lo, 0.5 * lo, 0.0, 0.5 * hi, hi]
        else:
            values = np.linspace(lo, hi, max(2, per_axis - 2)).tolist()
        axes.append(np.unique(values))
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(low))


def moving_controls(system, controls, still=1e-9):
    """The rows of ``controls`` under which the robot moves at all from rest (at the
    base's rest state): a twist or a base rate that is not zero."""
    base = np.broadcast_to(system.limits.rest(), (len(controls), system.m))
    twist = system.twist(base, controls)
    rate = system.rate(base, controls)
    motion = np.max(np.abs(twist), axis=-1, initial=0.0) + np.max(np.abs(rate), axis=-1,
                                                                  initial=0.0)
    return controls[motion > still]


def twist_samples(system, base_per_axis=5, control_per_axis=5):
    """Body twists at a grid of base values (and of controls in the general form): what
    speed bounds of a system are sampled from."""
    bases = base_grid(system.limits, base_per_axis) if system.m else np.zeros((1, 0))
    if not system.general:
        return system.twist(bases)
    controls = control_grid(system.limits, control_per_axis)
    z = np.repeat(bases, len(controls), axis=0)
    u = np.tile(controls, (len(bases), 1))
    return system.twist(z, u)


def top_speed(system) -> float:
    """The largest speed of the body origin over ``twist_samples`` (0 for a robot that
    cannot move its origin)."""
    twist = twist_samples(system)
    return float(np.max(np.linalg.norm(twist[:, system.group.linear], axis=-1), initial=0.0))


def base_path_within(trajectory, slack=1e-9) -> bool:
    """True when the base stays within its limits along ``trajectory`` (at its knots in
    the paper's form, sampled in the general form)."""
    low, high = trajectory.system.limits.base_bounds()
    if not trajectory.system.m:
        return True
    if trajectory.system.m == 1:  # a 1-D autonomous ODE under constant controls is
        states = trajectory.base_knots  # monotone along each piece: its knots decide
    else:
        states = trajectory.base_checkpoints()[0]
    return bool(np.all(states >= low - slack) and np.all(states <= high + slack))


def reach_base(system, base_from, base_to, rng, unit_duration=1.0, pieces=None):
    """(controls (P, k), durations (P,)) of pieces that drive the base of a general-form
    system from ``base_from`` to ``base_to`` exactly (within ``REACH_TOLERANCE``), with
    the controls within their limits and the base within its limits along the way; None
    when none is found.  ``base_to`` may hold NaN for free components.

    The general form's counterpart of ``transition``: a shooting problem, m equations in
    P (k + 1) parameters (P the fewest pieces with at least as many parameters as
    equations, one more for a base with several variables), solved by Gauss-Newton steps
    of least norm (parameters scaled: controls by half their range, durations by
    ``unit_duration``) from ``REACH_TRIES`` guesses side by side; the shortest in time of
    those that reach is returned."""
    from .trajectory import Trajectory

    m, k = system.m, system.k
    base_from = np.asarray(base_from, dtype=float).reshape(m)
    base_to = np.asarray(base_to, dtype=float).reshape(m)
    fixed = ~np.isnan(base_to)
    if not m or not np.any(fixed):
        return np.zeros((0, k)), np.zeros(0)
    if np.all(np.abs(base_from - base_to)[fixed] <= REACH_TOLERANCE):
        return np.zeros((0, k)), np.zeros(0)
    if pieces is None:
        pieces = int(np.ceil(m / (k + 1))) + (1 if m > k + 1 else 0)
        pieces = min(pieces, REACH_PIECES)
    low, high = system.limits.control_bounds()
    half = np.where(high > low, 0.5 * (high - low), 1.0)
    width = pieces * (k + 1)
    scale = np.tile(np.append(half, unit_duration), pieces)
    lower = np.tile(np.append(low, 1e-3 * unit_duration), pieces)
    upper = np.tile(np.append(high, 2.0 * unit_duration), pieces)
    grid = moving_controls(system, control_grid(system.limits))
    guesses = np.empty((REACH_TRIES, width))
    for j in range(pieces):
        pick = grid[rng.integers(len(grid), size=REACH_TRIES)] if len(grid) else \
            rng.uniform(low, high, (REACH_TRIES, k))
        mix = rng.uniform(0.0, 1.0, (REACH_TRIES, 1))
        guesses[:, j * (k + 1):j * (k + 1) + k] = mix * pick + (1 - mix) * rng.uniform(
            low, high, (REACH_TRIES, k))
        guesses[:, j * (k + 1) + k] = rng.uniform(0.2, 1.0, REACH_TRIES) * unit_duration
    steps = None

    def ends(params):
        z = np.broadcast_to(base_from, (len(params), m)).copy()
        p = params.reshape(len(params), pieces, k + 1)
        for j in range(pieces):
            u, d = p[:, j, :k], np.maximum(p[:, j, k], 0.0)
            z = system.end_base(z, u, d, np.broadcast_to(steps[j], len(params)))
        return z

    starts = np.repeat(base_from[None], REACH_TRIES, 0)
    upper_steps = [int(system.substeps(starts, guesses[:, j * (k + 1):j * (k + 1) + k],
                                       np.full(REACH_TRIES, upper[j * (k + 1) + k])).max())
                   for j in range(pieces)]
    steps = [max(2, -(-n // COARSE)) for n in upper_steps]  # coarse: the search only
    bumps = _DIFFERENCE * np.eye(width) * scale
    q = _gauss_newton(ends, guesses, bumps, scale, lower, upper, fixed, base_to, REACH_STEPS)
    error = np.max(np.abs(np.where(fixed, ends(q) - base_to, 0.0)), axis=1)
    for i in np.argsort(q.reshape(len(q), pieces, k + 1)[:, :, k].sum(axis=1)):
        if not error[i] <= COARSE_TOLERANCE:
            continue
        p = q[i].reshape(pieces, k + 1)  # polished with the sub-steps a trajectory takes
        steps = [int(n) for n in system.base_knots(base_from, p[:, :k], p[:, k])[1]]
        found = _gauss_newton(ends, q[i:i + 1], bumps, scale, lower, upper, fixed, base_to,
                              POLISH_STEPS)[0].reshape(pieces, k + 1)
        trial = Trajectory.create(system, system.group.identity(), base_from, found[:, :k],
                                  found[:, k])
        if base_path_within(trial) and np.all(np.abs(trial.final_base - base_to)[fixed]
                                              <= 1e-6):
            return found[:, :k].copy(), found[:, k].copy()
    return None


def _gauss_newton(ends, q, bumps, scale, lower, upper, fixed, target, iterations):
    """Least-norm Gauss-Newton steps on rows of parameters ``q`` towards end bases
    ``target`` (its ``fixed`` components), within [lower, upper]."""
    width = q.shape[1]
    for _ in range(iterations):
        rows = np.concatenate([q[:, None, :], q[:, None, :] + bumps[None]], axis=1)
        z = ends(rows.reshape(-1, width)).reshape(len(q), width + 1, -1)
        error = np.where(fixed, z[:, 0] - target, 0.0)
        if np.all(np.max(np.abs(error), axis=1) <= REACH_TOLERANCE):
            break
        jac = np.swapaxes(np.where(fixed, z[:, 1:] - z[:, :1], 0.0), 1, 2) / _DIFFERENCE
        step = (np.linalg.pinv(jac) @ error[..., None])[..., 0]  # in scaled parameters
        q = np.clip(q - step * scale, lower, upper)
    return q
