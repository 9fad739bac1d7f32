"""SPC as the post-processor OMPL's control planners lack (they stop at approximate
solutions): close the base gap with a transition piece, then the fibre gap with SPC with
obstacles, verify, and hand back a ``PathControl`` that reaches the goal exactly; and SPC
as the simplifier they lack (``simplify``: shorter exact paths from exact ones).

``PlannerThenSPC`` wraps any OMPL control planner the same way, so that ``Benchmark``
can compare "planner then SPC" (``rrt+spc``, ``kpiece+spc``) with the planners alone; it
simplifies its exact path when the problem definition has an optimisation objective.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from ompl import base as ob

from ..core import checks
from ..core.base_control import reach_base, transition
from ..core.errors import CorrectionFailed, InputError
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from ..correction import (
    DEFAULT_ITERATIONS,
    SAFETY_SECONDS,
    CorrectionOptions,
    SimplifyResult,
    Status,
    correct,
    simplify,
)
from .general_extend import unit_duration
from .goal_region import GoalRegion
from .objectives import problem_objective, simplify_objective
from .space_information import checked_system_of, system_of
from .spaces import path_to_trajectory, state_to_fibre_base, trajectory_to_path

TRANSITION_RATE = 0.4  # of the control limits: leaves SPC room to shorten the added piece
RETRYABLE = (Status.BUDGET_EXHAUSTED, Status.NO_PROGRESS, Status.BLOCKED, Status.NOT_VERIFIED)


class SymmetryPathCorrector:
    """Corrects a path of any OMPL control planner so that it reaches a goal state exactly.

    Made with the space information of ``Problem.simple_setup()`` (it knows the system and
    the scene).  ``correct(path, goal_state)`` takes an ``oc.PathControl`` and an OMPL goal
    state and returns a new ``oc.PathControl`` from the same start that reaches the goal's
    pose and base (v, omega) within ``tolerance`` (metres, radians, base units) and is
    collision free, checked by re-integrating its controls.  The path is first given one
    transition piece that brings its base to the goal's, then corrected by SPC with a work
    budget of ``max_iterations`` solver iterations (so that the answer is the same on any
    machine; ``time_limit`` s is only a safety net, and the budget when ``max_iterations``
    is None).  A failed attempt that more work could fix (budget, progress, obstacles) is
    tried again, up to ``attempts`` times, with twice the work and another seed each time;
    when none succeeds it raises ``CorrectionFailed`` (``reason``, and ``result`` with the
    errors reached).  ``simplify(path, goal_state, time_limit)`` takes an exact path and
    returns a cheaper exact one (``correction.simplify``, ``max_iterations`` of work).
    """

    def __init__(self, si, tolerance=0.01, options: CorrectionOptions | None = None,
                 time_limit=SAFETY_SECONDS, attempts=3, max_iterations=DEFAULT_ITERATIONS):
        name = type(self).__name__
        self.si = si
        self.system = checked_system_of(si, f"{name}.si")
        self.scene = getattr(si, "scene", None)
        self.tolerance = checks.positive(tolerance, f"{name}.tolerance")
        self.options = _options(options, name)
        self.time_limit = checks.positive(time_limit, f"{name}.time_limit")
        self.attempts = checks.integer(attempts, f"{name}.attempts", low=1)
        self.max_iterations = _iterations(max_iterations, name)

    def correct(self, path, goal_state):
        goal = Goal(*state_to_fibre_base(self.system, goal_state))
        trajectory = self.correct_trajectory(path_to_trajectory(self.system, path), goal)
        return trajectory_to_path(self.si, trajectory)

    def correct_trajectory(self, trajectory: Trajectory, goal: Goal, stop=None) -> Trajectory:
        """The same on a ``Trajectory`` and a ``Goal``; returns the verified trajectory.
        ``stop`` (a callable such as an OMPL termination condition) ends the work early."""
        end_base = goal.base_from(trajectory.final_base)
        if np.any(trajectory.final_base != end_base):
            if self.system.general:  # no ramp: pieces that reach the base (shooting)
                found = reach_base(self.system, trajectory.final_base, end_base,
                                   np.random.default_rng(self.options.seed),
                                   unit_duration(self.system))
                if found is None:
                    raise CorrectionFailed("no pieces found that bring the base to the "
                                           "goal's", None)
                controls, durations = found
            else:
                controls, durations = transition(self.system.limits, trajectory.final_base,
                                                 end_base, rate=TRANSITION_RATE)
                controls, durations = controls[None], durations[None]
            trajectory = Trajectory.create(
                self.system, trajectory.start_fibre, trajectory.start_base,
                np.concatenate([trajectory.controls, controls]),
                np.concatenate([trajectory.durations, durations]))
        for attempt in range(self.attempts):
            options = replace(self.options, seed=self.options.seed + attempt)
            more = 2**attempt  # of the work (of the time when the work is not counted)
            work = None if self.max_iterations is None else self.max_iterations * more
            seconds = self.time_limit * (more if work is None else 1)
            result = correct(trajectory, goal, self.tolerance, scene=self.scene,
                             options=options, time_limit=seconds, max_iterations=work,
                             stop=stop)
            if (result.success or result.status not in RETRYABLE
                    or (stop is not None and stop())):
                break
        if not result.success:
            raise CorrectionFailed(result.message, result)
        return result.trajectory

    def simplify(self, path, goal_state, time_limit=None, objective="duration"):
        """A cheaper ``oc.PathControl`` from the same start that reaches the goal state as
        exactly (within ``tolerance``, collision free): shortcuts and stretch optimisation
        (``correction.simplify``) within ``max_iterations`` of work, ``time_limit`` s
        (default: the corrector's) as the safety net.  ``objective``: "duration",
        "length", an OMPL objective (``bridge.objectives``) or a function of a
        ``Trajectory``.  ``path`` must reach the goal: else ``CorrectionFailed``."""
        goal = Goal(*state_to_fibre_base(self.system, goal_state))
        result = self.simplify_trajectory(path_to_trajectory(self.system, path), goal,
                                          objective, time_limit=time_limit)
        return trajectory_to_path(self.si, result.trajectory)

    def simplify_trajectory(self, trajectory: Trajectory, goal: Goal, objective="duration",
                            stop=None, time_limit=None) -> SimplifyResult:
        """The same on a ``Trajectory`` and a ``Goal``; returns the ``SimplifyResult``."""
        seconds = self.time_limit if time_limit is None else checks.positive(
            time_limit, f"{type(self).__name__}.simplify.time_limit")
        result = simplify(trajectory, goal, self.tolerance, scene=self.scene,
                          objective=simplify_objective(objective, self.si),
                          max_iterations=self.max_iterations, time_limit=seconds,
                          seed=self.options.seed, stop=stop)
        if not result.success:
            raise CorrectionFailed(result.message, result)
        return result


def _iterations(value, owner):
    """A work budget: iterations >= 1, or None (time alone decides)."""
    return None if value is None else checks.integer(value, f"{owner}.max_iterations", low=1)


def _options(options, owner) -> CorrectionOptions:
    return checks.instance(options, CorrectionOptions, f"{owner}.options",
                           "CorrectionOptions or None", optional=True) or CorrectionOptions()


class PlannerThenSPC(ob.Planner):
    """An OMPL control planner run towards a coarse goal, its path then corrected by SPC.

    ``inner`` is a planner factory ``si -> planner`` (e.g. ``oc.RRT``); ``coarse`` is the
    threshold of the goal the inner planner plans to (the goal's distance).  The correction
    spends at most ``max_iterations`` solver iterations (and stops with the termination
    condition).  Reports an exact solution only for a verified correction, else the inner
    planner's path as an approximate one.  With an optimisation objective on the problem
    definition the corrected path is simplified (``max_iterations`` of work more) and
    ``improvements`` holds (seconds into ``solve``, cost) of the corrected and the simplified
    path, ``simplified`` the ``SimplifyResult``.
    """

    def __init__(self, si, inner, coarse=1.0, tolerance=None, name=None,
                 options: CorrectionOptions | None = None, max_iterations=DEFAULT_ITERATIONS):
        checked_system_of(si, "PlannerThenSPC.si")
        if not callable(inner):
            raise InputError("PlannerThenSPC.inner", "must be a planner factory si -> planner "
                             f"(such as ompl.control.RRT), got {type(inner).__name__}")
        self.inner = inner(si)
        if not isinstance(self.inner, ob.Planner):
            raise InputError("PlannerThenSPC.inner", "must make an OMPL planner, got "
                             f"{type(self.inner).__name__}")
        if name is not None and not isinstance(name, str):
            raise InputError("PlannerThenSPC.name", f"must be a string, got {name!r}")
        super().__init__(si, name or f"{self.inner.getName()}+SPC")
        self.coarse = checks.positive(coarse, "PlannerThenSPC.coarse")
        self.tolerance = (None if tolerance is None
                          else checks.positive(tolerance, "PlannerThenSPC.tolerance"))
        self.options = _options(options, "PlannerThenSPC")
        self.max_iterations = _iterations(max_iterations, "PlannerThenSPC")
        self.corrected = False
        self.spc_calls = 0
        self.improvements = []
        self.simplified = None

    def settings(self) -> dict:
        """The options by name (the wheel's ``params()`` is not usable from Python)."""
        return {"inner": self.inner.getName(), "coarse": self.coarse,
                "tolerance": self.tolerance, "spc_method": self.options.solver.method,
                "spc_iterations": self.max_iterations}

    def statistics(self) -> dict:
        """The run's counters by name (what ``benchmark`` records; kept until ``clear``):
        the inner planner's vertices, the corrections, whether one was verified."""
        data = ob.PlannerData(self.getSpaceInformation())
        self.inner.getPlannerData(data)
        return {"nodes": data.numVertices(), "corrections": self.spc_calls,
                "corrected": self.corrected, "improvements": len(self.improvements)}

    @property
    def first_exact(self) -> Trajectory | None:
        """No anytime search of its own: the exact path is the first (None: see the
        solution path)."""
        return None

    def clear(self):
        super().clear()
        self.inner.clear()
        self.corrected = False
        self.spc_calls = 0
        self.improvements = []
        self.simplified = None

    def solve(self, ptc):
        began = time.perf_counter()
        si = self.getSpaceInformation()
        pdef = self.getProblemDefinition()
        region = pdef.getGoal()
        system = system_of(si)
        tolerance = self.tolerance if self.tolerance is not None else region.getThreshold()
        coarse = ob.ProblemDefinition(si)
        coarse.addStartState(self.getPlannerInputStates().nextStart())
        coarse.setGoal(GoalRegion(si, system, region.goal, self.coarse))
        self.inner.setProblemDefinition(coarse)
        self.inner.setup()
        self.inner.solve(ptc)
        if not coarse.hasSolution():
            return ob.PlannerStatus(ob.PlannerStatus.TIMEOUT)
        path = coarse.getSolutionPath()
        raw = path_to_trajectory(system, path)
        corrector = SymmetryPathCorrector(si, tolerance, self.options, attempts=1,
                                          max_iterations=self.max_iterations)
        self.spc_calls += 1
        try:
            fixed = corrector.correct_trajectory(raw, region.goal, stop=ptc)
        except CorrectionFailed:
            pdef.addSolutionPath(trajectory_to_path(si, raw), True,
                                 float(region.distanceGoal(path.getState(path.getStateCount()
                                                                          - 1))),
                                 self.getName())
            return ob.PlannerStatus(ob.PlannerStatus.APPROXIMATE_SOLUTION)
        self.corrected = True
        objective = problem_objective(pdef, si)
        if objective is not None:
            fixed = self._simplified(corrector, fixed, region.goal, objective, ptc, began)
        pdef.addSolutionPath(trajectory_to_path(si, fixed), False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    def _simplified(self, corrector, trajectory, goal, objective, ptc, began):
        """``trajectory`` simplified (itself when that fails), its costs in ``improvements``."""
        try:
            result = corrector.simplify_trajectory(trajectory, goal, objective, stop=ptc)
        except CorrectionFailed as failure:  # cannot happen to a verified correction
            self.simplified = failure.result
            return trajectory
        self.simplified = result
        now = time.perf_counter() - began
        self.improvements = [(now - result.time_s, result.cost_before), (now, result.cost_after)]
        return result.trajectory
