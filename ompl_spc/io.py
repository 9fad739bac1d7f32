"""JSON in and out (SPEC section 2): states, trajectories, correction problems.

Every parser raises ``InputError`` naming the dotted field that is wrong, so the command
line can print one clear line instead of a traceback.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .systems import System, make_system
from .trajectory import Trajectory

LIMIT_SLACK = 1e-9  # controls may sit this far outside their limits (rounding in JSON)
MIN_TOLERANCE = 1e-9  # below this an answer would only agree with our own integrator
MAX_SUBSTEPS = 2_000_000  # integration sub-steps of one trajectory (memory, not accuracy)


def read_json_records(path):
    """Problems from a JSON file, or one per line from a ``.jsonl`` file: (records, is_lines).

    In JSON Lines a line that is not JSON becomes an ``InputError`` in its place, so the
    other lines still get their results in order.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise InputError("", f"cannot read {path}: {err.strerror}") from None
    if path.suffix == ".jsonl":
        records = []
        for line in text.splitlines():
            if line.strip():
                try:
                    records.append(_loads(line, ""))
                except InputError as err:
                    records.append(err)
        return records, True
    return [_loads(text, "")], False


def _loads(text, where):
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(where, f"invalid JSON ({err.msg} at column {err.colno})") from None


def write_json_records(records, is_lines, out=None):
    """Write results as JSON (one record) or JSON Lines; ``out`` is a path or None (stdout)."""
    if is_lines:
        text = "".join(json.dumps(r) + "\n" for r in records)
    else:
        text = json.dumps(records[0], indent=1) + "\n"
    if out is None:
        import sys

        sys.stdout.write(text)
    else:
        Path(out).write_text(text)


def _require_object(obj, where):
    if not isinstance(obj, dict):
        raise InputError(where, "must be a JSON object")
    return obj


def _prefixed(where, key):
    return f"{where}.{key}" if where else key


def parse_number(obj, key, where, default=None, minimum=None):
    """A finite number ``obj[key]`` (``default`` when absent and not None)."""
    if key not in obj:
        if default is None:
            raise InputError(_prefixed(where, key), "missing")
        return float(default)
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise InputError(_prefixed(where, key), f"must be a finite number, got {value!r}")
    if minimum is not None and value < minimum:
        raise InputError(_prefixed(where, key), f"must be >= {minimum}, got {value!r}")
    return float(value)


def parse_state(system: System, obj, where, base_default=None):
    """(fibre element, base array (v, omega)); base fields default to ``base_default``."""
    _require_object(obj, where)
    fibre = system.fibre_from_json(obj, where)
    defaults = (None, None) if base_default is None else base_default
    base = np.array([parse_number(obj, "v", where, defaults[0]),
                     parse_number(obj, "omega", where, defaults[1])])
    return fibre, base


def parse_trajectory(obj, where="trajectory") -> Trajectory:
    _require_object(obj, where)
    if "system" not in obj:
        raise InputError(_prefixed(where, "system"), "missing")
    system = make_system(obj["system"], obj.get("params"), where)
    fibre, base = parse_state(system, obj.get("start"), _prefixed(where, "start"))
    controls = obj.get("controls")
    durations = obj.get("durations")
    if not isinstance(controls, list):
        raise InputError(_prefixed(where, "controls"), "must be a list of [a, rho] pairs")
    if not isinstance(durations, list):
        raise InputError(_prefixed(where, "durations"), "must be a list of numbers")
    if len(controls) != len(durations):
        raise InputError(_prefixed(where, "durations"),
                         f"has {len(durations)} entries for {len(controls)} controls")
    for i, u in enumerate(controls):
        if (not isinstance(u, list) or len(u) != 2
                or not all(isinstance(t, (int, float)) and not isinstance(t, bool) for t in u)
                or not np.all(np.isfinite(u))):
            raise InputError(f"{_prefixed(where, 'controls')}[{i}]",
                             "must be a pair of finite numbers [a, rho]")
    for i, d in enumerate(durations):
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not np.isfinite(d) or d < 0:
            raise InputError(f"{_prefixed(where, 'durations')}[{i}]",
                             f"must be a finite number >= 0, got {d!r}")
    trajectory = Trajectory.create(system, fibre, base,
                                   np.array(controls, dtype=float).reshape(-1, 2),
                                   np.array(durations, dtype=float))
    if trajectory.substeps.sum() > MAX_SUBSTEPS:
        i = int(np.argmax(trajectory.substeps))
        raise InputError(f"{_prefixed(where, 'durations')}[{i}]",
                         f"too long to integrate: {int(trajectory.substeps.sum())} sub-steps "
                         f"in all (at most {MAX_SUBSTEPS})")
    return trajectory


def check_limits(trajectory: Trajectory, where="trajectory"):
    """Raise if a control leaves the a/rho limits or the base leaves the v/omega limits
    (a symmetry correction keeps both, so it could not repair them)."""
    limits = trajectory.system.limits
    low, high = limits.control_bounds()
    bad = np.nonzero(np.any((trajectory.controls < low - LIMIT_SLACK)
                            | (trajectory.controls > high + LIMIT_SLACK), axis=1))[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"{where}.controls[{i}]",
                         f"{trajectory.controls[i].tolist()} outside the limits a in "
                         f"{list(limits.a)}, rho in {list(limits.rho)}")
    low, high = limits.base_bounds()
    knots = trajectory.base_knots  # the base is linear inside a piece: its ends suffice
    bad = np.nonzero(np.any((knots < low - LIMIT_SLACK) | (knots > high + LIMIT_SLACK), axis=1))[0]
    if bad.size:
        i = int(bad[0])
        field = f"{where}.start" if i == 0 else f"{where}.controls[{i - 1}]"
        raise InputError(field, f"takes (v, omega) to {knots[i].tolist()}, outside the limits "
                         f"v in {list(limits.v)}, omega in {list(limits.omega)}")


def trajectory_json(trajectory: Trajectory) -> dict:
    system = trajectory.system
    return {"system": system.name, "params": system.params_json(),
            "start": system.state_json(trajectory.start_fibre, trajectory.start_base),
            "controls": trajectory.controls.tolist(),
            "durations": trajectory.durations.tolist()}


def knot_states_json(trajectory: Trajectory) -> list:
    """States at the start and after every piece."""
    system = trajectory.system
    return [system.state_json(trajectory.knots[i], trajectory.base_knots[i])
            for i in range(trajectory.n_pieces + 1)]


@dataclass
class CorrectionProblem:
    """A parsed correction problem (SPEC section 2)."""

    trajectory: Trajectory
    goal_fibre: object
    tolerance: float
    scene: object = None
    original: Trajectory | None = None


def parse_correction_problem(obj) -> CorrectionProblem:
    _require_object(obj, "")
    if "trajectory" not in obj:
        raise InputError("trajectory", "missing")
    trajectory = parse_trajectory(obj["trajectory"], "trajectory")
    check_limits(trajectory)
    system = trajectory.system
    final_base = trajectory.final_base
    goal_fibre, goal_base = parse_state(system, obj.get("goal"), "goal",
                                        base_default=tuple(final_base))
    tolerance = parse_number(obj, "tolerance", "", default=1e-3)
    if not tolerance >= MIN_TOLERANCE:
        raise InputError("tolerance", f"must be at least {MIN_TOLERANCE} (the integration's "
                         f"accuracy), got {tolerance!r}")
    mismatch = np.abs(goal_base - final_base)
    slack = max(tolerance, 1e-6)
    for k, name in enumerate(("v", "omega")):
        if mismatch[k] > slack:
            raise InputError(f"goal.{name}", f"{goal_base[k]} differs from the trajectory's final "
                             f"{name} {final_base[k]:.9g}: symmetry correction keeps the base "
                             "state (plan the base first)")
    original = None
    if obj.get("original") is not None:
        original = parse_trajectory(obj["original"], "original")
        if original.system != system:
            raise InputError("original.system", "must match trajectory's system and params")
    scene = None
    if obj.get("scene") is not None:
        from .scene import Scene

        scene = Scene.from_json(obj["scene"], system, "scene")
    return CorrectionProblem(trajectory, goal_fibre, tolerance, scene, original)
