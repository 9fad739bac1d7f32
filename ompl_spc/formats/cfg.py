"""OMPL.app problem configurations (``.cfg``, SPEC section 7) as planning problems.

``[problem]`` names the ``world`` and ``robot`` meshes (relative to the .cfg), ``start.*``,
``goal.*``, ``volume.*`` and the ``control`` (``kinematic_car`` or ``dynamic_car``, the
built-ins of OMPL.app's bounds); ``threshold`` is the goal tolerance (OMPL.app's 1e-6 when
absent).  ``[benchmark]`` gives ``time_limit`` and ``run_count``, ``[planner]`` the OMPL
planners to run.  Sections may repeat keys (``configparser`` with ``strict=False``: the last
wins).

OMPL.app reads meshes through assimp, which turns a COLLADA file's ``Z_UP`` into ``Y_UP`` and
then plans in that frame's (x, y): in file coordinates (x, y, z) -> (x, z, -y), a quarter
turn about x, which trimesh (keeping the file's axes) does not make, so each mesh gets it as
its pose.  The robot's origin is the mean of its vertices with the height zeroed (OMPL.app's
``getRobotCenter``): ``"origin": "mean"``.  A dynamic car starts and ends at rest.
"""

from __future__ import annotations

import configparser
import os
from pathlib import Path

from ..core.errors import InputError
from ..core.geometry.meshes import collada_up_axis, load_mesh

CONTROLS = ("kinematic_car", "dynamic_car")
DEFAULT_THRESHOLD = 1e-6  # OMPL.app's goal threshold
Z_UP_TO_Y_UP = [0.7071067811865476, -0.7071067811865476, 0.0, 0.0]  # (x, y, z) -> (x, z, -y)
IDENTITY = [1.0, 0.0, 0.0, 0.0]


def read_cfg(path) -> configparser.ConfigParser:
    """The parsed file; an unreadable or malformed one is ``InputError``."""
    config = configparser.ConfigParser(strict=False, interpolation=None)
    try:
        with open(path) as handle:
            config.read_file(handle)
    except (OSError, UnicodeDecodeError) as err:
        raise InputError("", f"cannot read {path}: {getattr(err, 'strerror', None) or err}") \
            from None
    except configparser.Error as err:
        raise InputError("", f"not an OMPL.app problem file ({err.message.splitlines()[0]})") \
            from None
    return config


def cfg_problem(path, relative_to=None) -> dict:
    """The planning problem of an OMPL.app .cfg, as its JSON (SPEC section 2).  Mesh paths
    are absolute, or relative to ``relative_to`` (a folder: where the JSON will be)."""
    path = Path(path)
    config = read_cfg(path)
    problem = _section(config, "problem")
    control = _get(problem, "control")
    if control not in CONTROLS:
        raise InputError("[problem] control", f"must be one of {', '.join(CONTROLS)} (the "
                         f"systems ompl-spc plans for), got {control!r}")

    def mesh(key):
        file = path.parent / _get(problem, key)
        load_mesh(file, 1.0, f"[problem] {key}")  # bad meshes named by the .cfg's field
        up = collada_up_axis(file, f"[problem] {key}") if file.suffix.lower() == ".dae" else "Y_UP"
        shown = os.path.relpath(file, relative_to) if relative_to is not None \
            else str(file.resolve())
        return {"type": "mesh", "file": shown,
                "pose": {"position": [0.0, 0.0, 0.0],
                         "orientation": Z_UP_TO_Y_UP if up == "Z_UP" else IDENTITY}}

    def state(prefix):
        out = {k: _number(problem, f"{prefix}.{k}") for k in ("x", "y", "theta")}
        return {**out, "v": 0.0, "phi": 0.0} if control == "dynamic_car" else out

    low = [_number(problem, f"volume.min.{k}") for k in ("x", "y")]
    high = [_number(problem, f"volume.max.{k}") for k in ("x", "y")]
    threshold = _number(problem, "threshold", DEFAULT_THRESHOLD)
    if not threshold > 0:
        raise InputError("[problem] threshold", f"must be > 0, got {threshold}")
    robot = {**mesh("robot"), "origin": "mean"}
    return {"system": control,
            "scene": {"bounds": {"low": low, "high": high}, "robot": robot,
                      "obstacles": [mesh("world")]},
            "start": state("start"), "goal": state("goal"), "tolerance": threshold}


def cfg_benchmark(path) -> dict:
    """``[benchmark]`` and ``[planner]``: ``time`` (s) and ``runs`` (None when absent), and
    the ``planners`` named (lower case, in order)."""
    config = read_cfg(path)
    bench = config["benchmark"] if config.has_section("benchmark") else {}
    time = _number(bench, "time_limit", None, "benchmark")
    runs = _number(bench, "run_count", None, "benchmark")
    if runs is not None and (runs != int(runs) or runs < 1):
        raise InputError("[benchmark] run_count", f"must be an integer >= 1, got {runs:g}")
    if time is not None and not time > 0:
        raise InputError("[benchmark] time_limit", f"must be > 0, got {time:g}")
    planners = [name.lower() for name in config["planner"]] if config.has_section("planner") \
        else []
    return {"time": time, "runs": None if runs is None else int(runs), "planners": planners}


def _section(config, name):
    if not config.has_section(name):
        raise InputError(f"[{name}]", "missing")
    return config[name]


def _get(section, key):
    value = section.get(key, "").strip()
    if not value:
        raise InputError(f"[{section.name}] {key}", "missing")
    return value


def _number(section, key, default=..., name=None):
    if key not in section or not section[key].strip():
        if default is ...:
            raise InputError(f"[{name or section.name}] {key}", "missing")
        return default
    try:
        value = float(section[key])
    except ValueError:
        value = float("nan")
    if value != value or value in (float("inf"), float("-inf")):
        raise InputError(f"[{name or section.name}] {key}", f"must be a finite number, got "
                         f"{section[key]!r}")
    return value
