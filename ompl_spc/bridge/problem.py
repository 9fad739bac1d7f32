"""A planning (or tracking) problem and its ready ``SimpleSetup`` (SPEC section 4)::

    problem = ompl_spc.load_problem("problem.json")   # or a dict
    ss = problem.simple_setup()                         # fresh oc.SimpleSetup, setup() not called
    start, goal_state = problem.start_state(), problem.goal_state()
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ompl import control as oc

from ..core import checks
from ..core.errors import InputError
from ..core.geometry import Scene
from ..core.goal import Goal, GoalErrors
from ..core.simulation import Disturbance
from ..core.system import SymmetricSystem
from ..core.trajectory import Trajectory
from ..formats.problems import parse_planning_problem
from ..formats.records import one_record
from .goal_region import GoalRegion
from .space_information import SystemSpaceInformation
from .spaces import fibre_base_to_state

FREE_SPACE_MARGIN = 5.0  # m round start and goal sampled without a scene, at least


def free_space_bounds(start_position, goal_position):
    """Where positions are sampled without a scene: the box spanning start and goal, grown
    on every side by the larger of ``FREE_SPACE_MARGIN`` and half their distance."""
    start, goal = np.asarray(start_position, float), np.asarray(goal_position, float)
    margin = max(FREE_SPACE_MARGIN, 0.5 * float(np.linalg.norm(goal - start)))
    return np.minimum(start, goal) - margin, np.maximum(start, goal) + margin


@dataclass(frozen=True)
class PathCheck:
    """A path re-integrated and checked against a problem."""

    errors: GoalErrors
    collision_free: bool
    exact: bool  # the goal reached at the problem's tolerance, collision free


@dataclass(eq=False)
class Problem:
    """A planning problem: ``start`` is (fibre element, base (m,)), ``goal`` a
    ``Goal`` (its base the goal's, or free for a point goal).

    ``plan`` (a ``Trajectory``) and ``disturbance`` (a ``Disturbance``) are for tracking.
    """

    system: SymmetricSystem
    scene: object
    start: tuple
    goal: Goal
    tolerance: float
    plan: Trajectory | None = None
    disturbance: object = None
    _si: SystemSpaceInformation | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        """Every argument checked (``InputError`` naming the wrong one), before OMPL sees
        any; the start's base made a float array."""
        system = checks.instance(self.system, SymmetricSystem, "Problem.system",
                                 "a SymmetricSystem (ompl_spc.make_system(name))")
        checks.instance(self.scene, Scene, "Problem.scene", "a Scene or None", optional=True)
        if self.scene is not None and self.scene.dim != system.position_dim:
            raise InputError("Problem.scene", f"is {self.scene.dim}-D; the {system.name}'s "
                             f"positions are {system.position_dim}-D")
        if not isinstance(self.start, (tuple, list)) or len(self.start) != 2:
            raise InputError("Problem.start", "must be a pair (fibre element, base values)")
        fibre = checks.group_element(self.start[0], "Problem.start[0]", system.group)
        rest = system.limits.rest()
        try:
            base = np.array(self.start[1], dtype=float)
        except (TypeError, ValueError):
            base = None
        if base is None or base.shape != rest.shape or not np.all(np.isfinite(base)):
            raise InputError("Problem.start[1]", f"must be the base: {len(rest)} finite "
                             f"numbers, got {self.start[1]!r}")
        self.start = (fibre, base)
        goal = checks.instance(self.goal, Goal, "Problem.goal",
                               "a Goal (ompl_spc.Goal(fibre, base, orientation))")
        if goal.group is not system.group:
            raise InputError("Problem.goal", f"is a goal in {goal.group.name}; the "
                             f"{system.name} moves in {system.group.name}")
        if goal.base is not None and goal.base.shape != rest.shape:
            raise InputError("Problem.goal", f"fixes a base of {len(goal.base)} numbers; the "
                             f"{system.name}'s has {len(rest)}")
        checks.positive(self.tolerance, "Problem.tolerance")
        checks.instance(self.plan, Trajectory, "Problem.plan", "a Trajectory or None",
                        optional=True)
        if self.plan is not None and self.plan.system is not system:
            raise InputError("Problem.plan", "must be a trajectory of the problem's system")
        checks.instance(self.disturbance, Disturbance, "Problem.disturbance",
                        "a Disturbance or None", optional=True)

    @property
    def sampling_bounds(self):
        """Position bounds of sampling: the scene's, or ``free_space_bounds``."""
        if self.scene is not None:
            return self.scene.bounds_low, self.scene.bounds_high
        return free_space_bounds(self.start[0].translation, self.goal.position)

    def space_information(self) -> SystemSpaceInformation:
        """Space information of the latest ``simple_setup()`` (made on first use)."""
        if self._si is None:
            self._si = SystemSpaceInformation(self.system, self.scene, self.sampling_bounds)
        return self._si

    def simple_setup(self) -> oc.SimpleSetup:
        """A fresh ``oc.SimpleSetup`` with propagator, validity checker, start and goal region.

        ``setup()`` is left to the caller (or ``solve``), so any control planner can be set
        first.  C++ keeps the Python propagator, checker, projection and goal alive as long
        as the setup lives; ``ss.getSpaceInformation()`` is a ``SystemSpaceInformation``.
        """
        si = SystemSpaceInformation(self.system, self.scene, self.sampling_bounds)
        self._si = si
        ss = oc.SimpleSetup(si)
        ss.setStartState(fibre_base_to_state(self.system, *self.start, si.allocState()))
        ss.setGoal(GoalRegion(si, self.system, self.goal, self.tolerance))
        return ss

    def check(self, trajectory: Trajectory) -> PathCheck:
        """``trajectory`` re-integrated and checked against this problem (goal at the
        tolerance, collision free): how ``exact`` is decided, whatever the planner said."""
        fresh = trajectory.reintegrated()
        errors = self.goal.errors(fresh.final_fibre, fresh.final_base)
        free = self.scene is None or self.scene.trajectory_valid(fresh)
        return PathCheck(errors, free, bool(errors.within(self.tolerance) and free))

    def start_state(self):
        """The start as an OMPL state of ``space_information()``."""
        return fibre_base_to_state(self.system, *self.start, self.space_information().allocState())

    def goal_state(self):
        """The goal as an OMPL state of ``space_information()`` (a free orientation is the
        identity's, a free base component at rest)."""
        base = self.goal.base_from(self.system.limits.rest())
        return fibre_base_to_state(self.system, self.goal.fibre, base,
                                   self.space_information().allocState())


def load_problem(source) -> Problem:
    """A planning (or tracking) problem from a JSON file path or a dict (formats: planning
    problem); bad input raises ``InputError`` naming the field."""
    return parse_problem(one_record(source))


def parse_problem(obj) -> Problem:
    """A planning (or tracking) problem from its parsed JSON (a record of a problem file:
    anything but an object is refused)."""
    parts = parse_planning_problem(obj)
    return Problem(parts.system, parts.scene, parts.start, parts.goal, parts.tolerance,
                   parts.plan, parts.disturbance)
