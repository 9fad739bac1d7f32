"""Tracking: the simulated disturbance of a tracking problem, and tracking results."""

from __future__ import annotations

import dataclasses

from ..core import checks
from ..core.errors import InputError
from ..core.simulation import Disturbance
from ..core.system import SymmetricSystem
from .states import errors_json, state_json
from .trajectories import trajectory_json

PER_CONTROL = ("control_noise", "control_bias")
MODEL = ("model_error", "model_noise")
FIELDS = tuple(f.name for f in dataclasses.fields(Disturbance))
MAX_STEP = 1.0  # s


def parse_disturbance(obj, system: SymmetricSystem, where="disturbance") -> Disturbance:
    """Any fields of ``Disturbance`` over the system's defaults: standard deviations >= 0;
    per control (or per base variable) one number for all or a list of one each;
    ``model_error`` and ``model_noise`` by model parameter; ``step`` in (0, 1] s."""
    checks.require_object(obj, where)
    checks.reject_unknown(obj, FIELDS, where)
    values = {}
    for key in obj:
        at = f"{where}.{key}"
        if key in PER_CONTROL or key == "base_noise":
            names = system.controls if key in PER_CONTROL else system.base
            values[key] = _per_name(obj[key], names, at)
        elif key in MODEL:
            checks.require_object(obj[key], at)
            checks.reject_unknown(obj[key], system.model, at)
            values[key] = {name: checks.number(obj[key], name, at, minimum=0)
                           for name in obj[key]}
        elif key == "pose_noise":
            values[key] = tuple(checks.finite(v, f"{at}[{i}]", minimum=0)
                                for i, v in enumerate(checks.vector(obj, key, 2, where)))
        elif key == "step":
            step = checks.number(obj, key, where, positive=True)
            if step > MAX_STEP:
                raise InputError(at, f"must be at most {MAX_STEP:g} s, got {step!r}")
            values[key] = step
        else:
            values[key] = checks.number(obj, key, where, minimum=0)
    return Disturbance.default(system, **values)


def _per_name(value, names, where):
    if checks.is_number(value):
        return (checks.finite(value, where, minimum=0),) * len(names)
    if not isinstance(value, list) or len(value) != len(names):
        raise InputError(where, f"must be a number or a list of {len(names)} "
                         f"({', '.join(names)}), got {value!r}")
    return tuple(checks.finite(v, f"{where}[{i}]", minimum=0) for i, v in enumerate(value))


def track_result_json(result, system: SymmetricSystem, seed=None) -> dict:
    """A ``TrackResult`` (docs/formats.md: tracking result)."""
    fibre, base = result.final
    return {"reached": result.reached, "open_loop": result.open_loop, "seed": seed,
            "final_state": state_json(system, fibre, base),
            "position_error": result.errors.position,
            "orientation_error": result.errors.orientation,
            "goal_errors": errors_json(system, result.errors),
            "collision_free": result.collision_free,
            "corrections": result.corrections, "cycles": len(result.cycles),
            "replans": result.replans, "replan_log": [_replan_json(r) for r in result.replan_log],
            "model": _model_json(result), "cycle_times_s": result.cycle_times,
            "cycle_cpu_times_s": result.cycle_cpu_times,
            "cycle_iterations": result.cycle_iterations,
            "duration_s": result.executed[-1][0],
            "misses": [[t, e] for t, e in result.misses],
            "executed": [state_json(system, f, b) for _, f, b in result.executed],
            "plan": trajectory_json(result.plan)}


def _replan_json(replan) -> dict:
    return {"time_s": replan.time, "reason": replan.reason, "outcome": replan.outcome,
            "remaining_s": replan.remaining, "bound_s": replan.bound,
            "duration_s": replan.duration}


def _model_json(result) -> dict:
    """The simulated truth's model parameters, the final estimate and its standard
    deviation (None when the run did not estimate), and the estimate after every window."""
    final = result.estimate
    return {"true": result.true_model,
            "estimate": None if final is None else final.values,
            "std": None if final is None else final.std,
            "estimates": [{"time_s": e.time, "values": e.values, "std": e.std}
                          for e in result.estimates]}
