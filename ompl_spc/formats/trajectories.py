"""Trajectories: ``{"system", "params", "start", "controls", "durations"}``, one control
row (one value per control) and one duration per piece."""

from __future__ import annotations

import numpy as np

from ..core import checks
from ..core.errors import InputError
from ..core.trajectory import Trajectory
from .states import LIMIT_SLACK, parse_state, state_json
from .systems import parse_system, system_json

TRAJECTORY_FIELDS = ("system", "params", "start", "controls", "durations")
MAX_SUBSTEPS = 2_000_000  # integration sub-steps of one trajectory (memory, not accuracy)


def parse_trajectory(obj, where: str = "trajectory") -> Trajectory:
    checks.require_object(obj, where)
    checks.reject_unknown(obj, TRAJECTORY_FIELDS, where)
    system = parse_system(obj, where)
    k = system.k
    fibre, base = parse_state(system, obj.get("start"), checks.field(where, "start"))
    controls = obj.get("controls")
    durations = obj.get("durations")
    at_controls, at_durations = checks.field(where, "controls"), checks.field(where, "durations")
    names = ", ".join(system.controls)
    if not isinstance(controls, list):
        raise InputError(at_controls, f"must be a list of [{names}] rows")
    if not isinstance(durations, list):
        raise InputError(at_durations, "must be a list of numbers")
    if len(controls) != len(durations):
        raise InputError(at_durations, f"has {len(durations)} entries for {len(controls)} "
                         "controls")
    for i, u in enumerate(controls):
        if not isinstance(u, list) or len(u) != k or not all(map(checks.is_number, u)):
            raise InputError(f"{at_controls}[{i}]", f"must be {k} finite numbers [{names}]")
    for i, d in enumerate(durations):
        checks.finite(d, f"{at_durations}[{i}]", minimum=0)
    controls = np.array(controls, dtype=float).reshape(len(durations), k)
    durations = np.array(durations, dtype=float)
    if not system.general:  # a long piece must not overflow the base (before integrating)
        with np.errstate(over="ignore", invalid="ignore"):
            base_knots = base + np.cumsum(controls * durations[:, None], axis=0)
        if not np.all(np.isfinite(base_knots)):
            i = int(np.argmin(np.all(np.isfinite(base_knots), axis=1)))
            raise InputError(f"{at_durations}[{i}]", "the base overflows on this piece")
    elif system.m and durations.sum() * _fastest(system) > MAX_SUBSTEPS * 0.1:
        raise InputError(at_durations, f"too long to integrate: {durations.sum():.6g} s")
    with np.errstate(over="ignore", invalid="ignore"):
        trajectory = Trajectory.create(system, fibre, base, controls, durations)
    if not np.all(np.isfinite(trajectory.base_knots)):
        i = int(np.argmin(np.all(np.isfinite(trajectory.base_knots[1:]), axis=1)))
        raise InputError(f"{at_durations}[{i}]", "the base overflows on this piece")
    if trajectory.substeps.sum() > MAX_SUBSTEPS:
        i = int(np.argmax(trajectory.substeps))
        raise InputError(f"{at_durations}[{i}]",
                         f"too long to integrate: {int(trajectory.substeps.sum())} sub-steps "
                         f"in all (at most {MAX_SUBSTEPS})")
    return trajectory


def _fastest(system):
    """A rough bound on a general system's sub-steps per second (from its limits' corners)."""
    from ..core.general import STEP_AMOUNT

    low, high = system.limits.control_bounds()
    zlow, zhigh = system.limits.base_bounds()
    u = np.stack([np.clip(low, -1e3, 1e3), np.clip(high, -1e3, 1e3)])
    z = np.stack([np.clip(zlow, -1e3, 1e3), np.clip(zhigh, -1e3, 1e3)])
    return float(np.abs(system.rate(z, u)).sum(-1).max()) / STEP_AMOUNT + 1.0


def check_limits(trajectory: Trajectory, where="trajectory"):
    """Raise if a control or the base leaves its limits (a symmetry correction keeps both,
    so it could not repair them)."""
    system = trajectory.system
    limits = system.limits
    low, high = limits.control_bounds()
    bad = np.nonzero(np.any((trajectory.controls < low - LIMIT_SLACK)
                            | (trajectory.controls > high + LIMIT_SLACK), axis=1))[0]
    if bad.size:
        i = int(bad[0])
        ranges = ", ".join(f"{n} in {list(limits[n])}" for n in system.controls)
        raise InputError(f"{where}.controls[{i}]",
                         f"{trajectory.controls[i].tolist()} outside the limits {ranges}")
    low, high = limits.base_bounds()
    knots, piece = trajectory.base_checkpoints()
    bad = np.nonzero(np.any((knots < low - LIMIT_SLACK) | (knots > high + LIMIT_SLACK), axis=1))[0]
    if bad.size:
        i = int(piece[bad[0]])
        field = f"{where}.start" if i == 0 else f"{where}.controls[{i - 1}]"
        ranges = ", ".join(f"{n} in {list(limits[n])}" for n in system.base)
        raise InputError(field, f"takes the base ({', '.join(system.base)}) to "
                         f"{knots[i].tolist()}, outside the limits {ranges}")


def trajectory_json(trajectory: Trajectory) -> dict:
    system = trajectory.system
    return {**system_json(system),
            "start": state_json(system, trajectory.start_fibre, trajectory.start_base),
            "controls": trajectory.controls.tolist(),
            "durations": trajectory.durations.tolist()}


def knot_states_json(trajectory: Trajectory) -> list:
    """States at the start and after every piece."""
    system = trajectory.system
    return [state_json(system, trajectory.knots[i], trajectory.base_knots[i])
            for i in range(trajectory.n_pieces + 1)]
