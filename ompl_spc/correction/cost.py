"""What a path costs, for the simplifier: its duration (s) or its length (m, the distance
the body origin travels: the integral of |linear velocity|, from the twist), or any
function of a ``Trajectory``.

Duration and length are sums over pieces, and a piece's share is linear in its stretch
factor: stretched by c (controls / c, duration x c) a piece runs through the same base
states c times as long, so it lasts c times as long and travels c times as far.  Their
gradient in the stretch factors is therefore the pieces' own costs, and a cut or a joined
path costs the sum of its parts.  A function given by the caller is neither: its gradient
is taken by finite differences.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.trajectory import Trajectory

NAMES = ("duration", "length")
LENGTH_STEP = 0.02  # s: longest quadrature interval of a piece's length (3 Gauss nodes each)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(3)
DIFFERENCE_STEP = 1e-6  # relative stretch of a finite-difference gradient


class Objective:
    """A path's cost: ``cost(trajectory)``; ``pieces(system, base0, controls, durations)``
    per piece for the additive objectives (duration, length), None for a function."""

    def __init__(self, name: str, function=None):
        self.name = name
        self.function = function

    def __repr__(self):
        return f"Objective({self.name!r})"

    @property
    def additive(self) -> bool:
        return self.function is None

    def pieces(self, system, base0, controls, durations, step=LENGTH_STEP) -> np.ndarray:
        """Cost of each piece (constant ``controls`` for ``durations`` from ``base0``);
        a length by quadrature intervals of at most ``step`` s."""
        durations = np.asarray(durations, dtype=float)
        if self.name == "duration":
            return durations.copy()
        return piece_lengths(system, base0, controls, durations, step)

    def piece_costs(self, trajectory: Trajectory) -> np.ndarray:
        return self.pieces(trajectory.system, trajectory.base_knots[:-1], trajectory.controls,
                           trajectory.durations)

    def cost(self, trajectory: Trajectory) -> float:
        if self.function is not None:
            return float(self.function(trajectory))
        return float(np.sum(self.piece_costs(trajectory)))

    def gradient(self, trajectory: Trajectory) -> np.ndarray:
        """d cost / d (stretch factor of each piece) at c = 1."""
        every = np.arange(trajectory.n_pieces)
        if self.function is None and trajectory.system.general:  # windows change alone
            starts, window = trajectory.window_starts(), trajectory.system.window
            bumped = trajectory.stretched(starts, np.full(len(starts), 1.0 + DIFFERENCE_STEP))
            change = (self.piece_costs(bumped) - self.piece_costs(trajectory)) / DIFFERENCE_STEP
            out = np.zeros(trajectory.n_pieces)
            out[starts] = change[starts[:, None] + np.arange(window)].sum(axis=1)
            return out
        if self.function is None:
            return self.piece_costs(trajectory)
        here = self.cost(trajectory)
        out = np.empty(trajectory.n_pieces)
        for i in every:
            bumped = trajectory.stretched([i], [1.0 + DIFFERENCE_STEP])
            out[i] = (self.cost(bumped) - here) / DIFFERENCE_STEP
        return out


def piece_lengths(system, base0, controls, durations, step=LENGTH_STEP) -> np.ndarray:
    """Distance the body origin travels in each piece: composite 3-point Gauss-Legendre on
    intervals of at most ``step`` s (the speed |linear velocity| is smooth but for kinks
    where it passes 0: at ``LENGTH_STEP`` an interval's error there is below 1e-4 m)."""
    durations = np.asarray(durations, dtype=float).reshape(-1)
    base0 = np.asarray(base0, dtype=float).reshape(durations.size, system.m)
    controls = np.asarray(controls, dtype=float).reshape(durations.size, system.k)
    if not durations.size:
        return np.zeros(0)
    group = system.group
    if system.general:  # Simpson's rule on the twist sampled along the integrated base
        xi, spacing = system.probes(base0, controls, durations)
        speed = np.linalg.norm(xi[..., group.linear], axis=-1)
        weights = np.ones(speed.shape[-1])
        weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
        return spacing / 3.0 * (speed @ weights)
    counts = np.maximum(1, np.ceil(durations / step - 1e-9)).astype(np.int64)
    piece = np.repeat(np.arange(durations.size), counts)
    index = np.arange(piece.size) - np.repeat(np.cumsum(counts) - counts, counts)
    width = (durations / counts)[piece]
    times = (index[:, None] + 0.5 * (1.0 + _NODES)) * width[:, None]  # (intervals, 3)
    z = base0[piece][:, None, :] + controls[piece][:, None, :] * times[..., None]
    speed = np.linalg.norm(system.twist(z)[..., group.linear], axis=-1)
    return np.bincount(piece, 0.5 * width * (speed @ _WEIGHTS), minlength=durations.size)


def objective_of(objective, system, where="objective") -> Objective:
    """``objective`` ("duration", "length", a function of a ``Trajectory`` or an
    ``Objective``) as an ``Objective``; ``InputError`` naming ``where`` otherwise, and for
    a length of a group without a position."""
    if isinstance(objective, Objective):
        made = objective
    elif callable(objective):
        return Objective(getattr(objective, "__name__", "custom"), objective)
    elif isinstance(objective, str) and objective in NAMES:
        made = Objective(objective)
    else:
        raise InputError(where, f"must be one of {', '.join(NAMES)} or a function of a "
                         f"trajectory, got {objective!r}")
    if made.name == "length" and made.additive and not system.group.position_dim:
        raise InputError(where, f"'length' needs a position and {system.group.name} has "
                         "none: use 'duration'")
    return made
