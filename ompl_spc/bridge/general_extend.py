"""RRT-Correct's Extend primitives for systems of the general form (SPEC section 6).

Section 5's library (``rrt_correct.Library``) rests on z' = u: paths from a grid of initial
base values, joined to any node by a straight ramp of the base.  In the general form the
controls are not the base's rates, so:

- the library is a set of control sequences and durations (``GeneralLibrary``): per
  piece a combination of each control's extremes and interior values
  (``base_control.control_grid``, combinations under which the robot does not move at all
  left out), or a uniform draw within the limits (interior values give SPC's
  base-preserving deformation room: a control at its limit stays there);
- without a base (m = 0), or when the twist does not follow the base (a trailer: the
  fibre moves by exp(d xi(u)) whatever the hitch angle), every path's end transform is
  fixed and computed once; the base, if any, is integrated from the node's actual end
  base, all paths of the library side by side (``from_base``), and paths whose base
  leaves its limits are dropped;
- a backward piece that must end at (g, z) is found by integrating z' = -f(z, u) from z
  for its duration: its start base z0; the forward piece (z0, u, d) moves the fibre by T,
  so it starts at g T^-1 (``backward_from``).

Durations are set so that a piece covers about ``REACH`` metres at the system's top speed
(times ``piece_duration``), whatever the speed's units; in a world larger than the
dynobench-sized rooms the paths were tuned in, ``SCENE_SHARE`` of its diagonal
(``extent``): a kinematic car crossing a 40 m maze in 1 m pieces needs a hundred nodes, and
every node's correction costs with its path's length (``benchmarks/mesh_planning.py``,
the maze, rrt-correct-bi, 60 s CPU: seed 1 not exact with 1 m pieces, exact with 4 m and
8 m; with this rule's 5.7 m exact in seeds 2 and 3, not 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.base_control import control_grid, moving_controls, top_speed

REACH = 1.0  # m a library piece covers at the top speed (times piece_duration), at least
SCENE_SHARE = 0.1  # of the sampling region's diagonal a library piece covers, at least
GRID_SHARE = 0.6  # of the library's pieces whose controls come from the grid
SHORTEST = 0.3  # shortest piece, as a share of the unit duration
BASE_SLACK = 1e-9  # base limits, with this slack


def unit_duration(system, piece_duration=1.0, extent=None) -> float:
    """The duration of a library piece: ``REACH`` m, or ``SCENE_SHARE`` of ``extent`` (m,
    the sampling region's diagonal) when that is longer, at the top speed
    (``piece_duration`` s when the origin does not move), times ``piece_duration``."""
    speed = top_speed(system)
    reach = max(REACH, SCENE_SHARE * extent) if extent is not None else REACH
    return piece_duration * (reach / speed if speed > 1e-9 else 1.0)


@dataclass(frozen=True)
class GeneralLibrary:
    """Control sequences of the general form: ``controls`` (M, K, k), ``durations`` (M, K);
    ``ends`` (a batch of M, from the identity) when they do not depend on the start base,
    else None."""

    controls: np.ndarray
    durations: np.ndarray
    ends: object
    unit: float

    @classmethod
    def build(cls, system, rng, paths=96, pieces=2, piece_duration=1.0, extent=None):
        """``paths`` random paths of ``pieces`` pieces; ``extent`` (m, the diagonal of the
        region the planner samples, or None) sets their length with ``unit_duration``."""
        k = system.k
        unit = unit_duration(system, piece_duration, extent)
        grid = moving_controls(system, control_grid(system.limits))
        low, high = system.limits.control_bounds()
        controls = rng.uniform(low, high, (paths, pieces, k))
        if len(grid):
            from_grid = rng.random((paths, pieces)) < GRID_SHARE
            picks = grid[rng.integers(len(grid), size=(paths, pieces))]
            controls = np.where(from_grid[..., None], picks, controls)
        durations = rng.uniform(SHORTEST, 1.0, (paths, pieces)) * unit
        ends = None
        if not system.m or not system.twist_follows_base:
            rest = np.broadcast_to(system.limits.rest(), (paths, system.m))
            ends = _chain(system, rest, controls, durations)[0]
        return cls(controls, durations, ends, unit)

    @property
    def count(self) -> int:
        return self.controls.shape[0]

    def from_base(self, system, base):
        """(end transforms (batch of M), end bases (M, m), within (M,) bool) of every path
        run from ``base`` ((m,) or one per path (M, m)); ``within``: the base stays inside
        its limits at the knots (the path chosen is checked along the way too)."""
        m, count = system.m, self.count
        if not m:
            return self.ends, np.zeros((count, 0)), np.ones(count, bool)
        z = np.broadcast_to(np.asarray(base, dtype=float), (count, m)).copy()
        ends, knots = _chain(system, z, self.controls, self.durations,
                             fibre=self.ends is None)
        low, high = system.limits.base_bounds()
        within = np.all((knots >= low - BASE_SLACK) & (knots <= high + BASE_SLACK),
                        axis=(1, 2))
        return (self.ends if ends is None else ends), knots[:, -1], within

    def backward_from(self, system, base):
        """(start bases (M, m), within (M,)) of every path run backwards in time so that
        it ends at ``base``: z' = -f(z, u) integrated from ``base`` piece by piece, last
        piece first."""
        m, count = system.m, self.count
        if not m:
            return np.zeros((count, 0)), np.ones(count, bool)
        z = np.broadcast_to(np.asarray(base, dtype=float), (count, m)).copy()
        low, high = system.limits.base_bounds()
        within = np.ones(count, bool)
        for j in reversed(range(self.controls.shape[1])):
            u, d = self.controls[:, j], self.durations[:, j]
            steps = system.substeps(z, u, d)
            z = system.end_base(z, u, -d, steps)
            within &= np.all((z >= low - BASE_SLACK) & (z <= high + BASE_SLACK), axis=1)
        return z, within


def _chain(system, base, controls, durations, fibre=True):
    """(end transforms of paths from the identity (batch of M) or None, knots (M, K+1, m))
    of paths (M, K) from ``base`` (M, m), integrated piece after piece."""
    count, pieces = durations.shape
    knots = [np.asarray(base, dtype=float)]
    ends = None
    for j in range(pieces):
        z, u, d = knots[-1], controls[:, j], durations[:, j]
        steps = system.substeps(z, u, d)
        if fibre:
            moved = system.pieces(z, u, d, steps)[0]
            ends = moved if ends is None else ends.compose(moved)
        knots.append(system.end_base(z, u, d, steps) if system.m else z)
    return ends, np.stack(knots, axis=1)
