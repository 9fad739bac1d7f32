"""Base-space control: driving (v, omega) to a target with one constant-control piece.

The base is directly actuated (v' = a, omega' = rho), so the straight line in Z from the
current base state to the target, run at the largest admissible rate, reaches it exactly
in one piece and stays within the (box) base limits.  It is the base-space tracking
controller of RRT-Correct's Extend and of the post-processor's base gap.
"""

from __future__ import annotations

import numpy as np

from .systems import Limits


def transition(limits: Limits, base_from, base_to, min_duration=1e-3, rate=1.0):
    """(controls (n, 2), durations (n,)) driving base ``base_from`` to ``base_to``.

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
