"""Planning problems (SPEC sections 2 and 4): ``load_problem`` and a ready ``SimpleSetup``.

::

    problem = ompl_spc.load_problem("problem.json")   # or a dict
    ss = problem.simple_setup()                         # fresh oc.SimpleSetup, setup() not called
    start, goal_state = problem.start_state(), problem.goal_state()
"""

from __future__ import annotations

from dataclasses import dataclass, field
from os import PathLike

import numpy as np
from ompl import control as oc

from .errors import InputError
from .io import parse_number, parse_state, parse_trajectory, read_json_records
from .ompl_adapters import GoalRegion, SystemSpaceInformation, fibre_base_to_state
from .systems import System, make_system
from .trajectory import Trajectory

DEFAULT_TOLERANCE = 0.01
FIELDS = ("system", "params", "scene", "start", "goal", "tolerance", "plan", "disturbance")
BOUNDS_SLACK = 1e-9  # JSON rounding of states that sit exactly on a limit


@dataclass(eq=False)
class Problem:
    """A parsed planning (or tracking) problem; states are (fibre element, base (v, omega)).

    ``plan`` (a ``Trajectory``) and ``disturbance`` (raw object) come from tracking problems.
    """

    system: System
    scene: object
    start: tuple
    goal: tuple
    tolerance: float
    raw: dict
    plan: Trajectory | None = None
    disturbance: dict | None = None
    _si: SystemSpaceInformation | None = field(default=None, init=False, repr=False)

    def space_information(self) -> SystemSpaceInformation:
        """Space information of the latest ``simple_setup()`` (made on first use)."""
        if self._si is None:
            self._si = SystemSpaceInformation(self.system, self.scene)
        return self._si

    def simple_setup(self) -> oc.SimpleSetup:
        """A fresh ``oc.SimpleSetup`` with propagator, validity checker, start and goal region.

        ``setup()`` is left to the caller (or ``solve``), so any control planner can be set
        first.  C++ keeps the Python propagator, checker, projection and goal alive as long
        as the setup lives; ``ss.getSpaceInformation()`` is a ``SystemSpaceInformation``.
        """
        si = SystemSpaceInformation(self.system, self.scene)
        self._si = si
        ss = oc.SimpleSetup(si)
        ss.setStartState(fibre_base_to_state(self.system, *self.start, si.allocState()))
        ss.setGoal(GoalRegion(si, self.system, *self.goal, self.tolerance))
        return ss

    def start_state(self):
        """The start as an OMPL state of ``space_information()``."""
        return fibre_base_to_state(self.system, *self.start, self.space_information().allocState())

    def goal_state(self):
        """The goal as an OMPL state of ``space_information()``."""
        return fibre_base_to_state(self.system, *self.goal, self.space_information().allocState())


def load_problem(source) -> Problem:
    """Parse a planning problem from a JSON file path or a dict; ``InputError`` names the field.

    ``start`` needs ``v`` and ``omega``; the goal's default to 0 (or the limit nearest to 0:
    the needle's v); ``tolerance`` defaults to
    ``DEFAULT_TOLERANCE``; ``scene`` is optional (then only default position bounds apply).
    """
    if isinstance(source, (str, PathLike)):
        records, _ = read_json_records(source)
        if len(records) != 1:
            raise InputError("", f"{source}: expected one problem, found {len(records)}")
        source = records[0]
    if not isinstance(source, dict):
        raise InputError("", "a planning problem must be a JSON object")
    obj = source
    unknown = sorted(set(obj) - set(FIELDS))
    if unknown:
        raise InputError(unknown[0], f"unknown field; expected {', '.join(FIELDS)}")
    if "system" not in obj:
        raise InputError("system", "missing")
    system = make_system(obj["system"], obj.get("params"))
    scene = None
    if obj.get("scene") is not None:
        from .scene import Scene  # scene.py needs python-fcl: imported only when used

        scene = Scene.from_json(obj["scene"], system, where="scene")
    for key in ("start", "goal"):
        if key not in obj:
            raise InputError(key, "missing")
    start = parse_state(system, obj["start"], "start")
    rest = tuple(np.clip(0.0, *system.limits.base_bounds()).tolist())  # 0, or the nearest limit
    goal = parse_state(system, obj["goal"], "goal", base_default=rest)
    for where, state in (("start", start), ("goal", goal)):
        _check_state(system, scene, *state, where)
    tolerance = parse_number(obj, "tolerance", "", default=DEFAULT_TOLERANCE)
    if not tolerance > 0:
        raise InputError("tolerance", f"must be positive, got {tolerance!r}")
    plan = None
    if obj.get("plan") is not None:
        plan = parse_trajectory(obj["plan"], "plan")
        if plan.system != system:
            raise InputError("plan.system", "must match the problem's system and params")
    disturbance = obj.get("disturbance")
    if disturbance is not None and not isinstance(disturbance, dict):
        raise InputError("disturbance", "must be a JSON object")
    return Problem(system, scene, start, goal, tolerance, obj, plan, disturbance)


def _check_state(system, scene, fibre, base, where):
    """Base inside the v/omega limits and position inside the scene bounds."""
    low, high = system.limits.base_bounds()
    for k, name in enumerate(("v", "omega")):
        if not low[k] - BOUNDS_SLACK <= base[k] <= high[k] + BOUNDS_SLACK:
            raise InputError(f"{where}.{name}", f"{base[k]} outside the limits "
                             f"[{low[k]}, {high[k]}]")
    if scene is None:
        return
    position = np.reshape(system.positions(fibre), -1)
    names = ("x", "y") if position.shape[0] == 2 else ("position",) * 3
    for k, name in enumerate(names):
        if not scene.bounds_low[k] - BOUNDS_SLACK <= position[k] <= \
                scene.bounds_high[k] + BOUNDS_SLACK:
            raise InputError(f"{where}.{name}", f"position {position.tolist()} outside the "
                             f"scene bounds")
