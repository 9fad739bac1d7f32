"""SPC as the post-processor OMPL's control planners lack (they stop at approximate
solutions): close the base gap with a transition piece, then the fibre gap with SPC with
obstacles, verify, and hand back a ``PathControl`` that reaches the goal exactly.

``PlannerThenSPC`` wraps any OMPL control planner the same way, so that ``Benchmark``
can compare "planner then SPC" (``rrt+spc``, ``kpiece+spc``) with the planners alone.
"""

from __future__ import annotations

import numpy as np
from ompl import base as ob

from .base_control import transition
from .errors import CorrectionFailed
from .ompl_adapters import (
    GoalRegion,
    path_to_trajectory,
    state_to_fibre_base,
    system_of,
    trajectory_to_path,
)
from .spc import SPCOptions, correct
from .trajectory import Trajectory

TRANSITION_RATE = 0.4  # of the control limits: leaves SPC room to shorten the added piece


class SymmetryPathCorrector:
    """Corrects an ``oc.PathControl`` of any OMPL control planner to reach a goal state.

    ``tolerance`` bounds the position (m), orientation (rad) and |dv|, |domega| errors of
    the result; ``options`` tune SPC (``SPCOptions``).  ``correct`` raises
    ``CorrectionFailed`` with the reason when it cannot reach the goal.
    """

    def __init__(self, si, tolerance=0.01, options: SPCOptions | None = None):
        self.si = si
        self.system = system_of(si)
        self.scene = getattr(si, "scene", None)
        self.tolerance = float(tolerance)
        self.options = options or SPCOptions()
        self.last_trajectory = None

    def correct(self, path, goal_state):
        goal_fibre, goal_base = state_to_fibre_base(self.system, goal_state)
        trajectory = self.correct_trajectory(path_to_trajectory(self.system, path), goal_fibre,
                                             goal_base)
        return trajectory_to_path(self.si, trajectory)

    def correct_trajectory(self, trajectory: Trajectory, goal_fibre, goal_base) -> Trajectory:
        """The same on a ``Trajectory``; returns the verified corrected trajectory."""
        if np.any(np.abs(trajectory.final_base - goal_base) > 0.0):
            controls, durations = transition(self.system.limits, trajectory.final_base,
                                             goal_base, rate=TRANSITION_RATE)
            trajectory = Trajectory.create(
                self.system, trajectory.start_fibre, trajectory.start_base,
                np.concatenate([trajectory.controls, controls[None]]),
                np.concatenate([trajectory.durations, durations[None]]))
        result = correct(trajectory, goal_fibre, self.tolerance, self.options, scene=self.scene)
        if not result.success:
            raise CorrectionFailed(result.message, result)
        if np.any(np.abs(result.trajectory.final_base - goal_base) > self.tolerance):
            raise CorrectionFailed("misses the goal's base state", result)
        self.last_trajectory = result.trajectory
        return result.trajectory


class PlannerThenSPC(ob.Planner):
    """An OMPL control planner run towards a coarse goal, its path then corrected by SPC.

    ``inner`` is a planner factory ``si -> planner`` (e.g. ``oc.RRT``); ``coarse`` is the
    threshold of the goal the inner planner plans to (the goal's state distance).
    """

    def __init__(self, si, inner, coarse=1.0, tolerance=None, name=None,
                 options: SPCOptions | None = None):
        self.inner = inner(si)
        super().__init__(si, name or f"{self.inner.getName()}+SPC")
        self.coarse = coarse
        self.tolerance = tolerance
        self.options = options or SPCOptions()
        self.corrected = False

    def clear(self):
        super().clear()
        self.inner.clear()
        self.corrected = False

    def solve(self, ptc):
        si = self.getSpaceInformation()
        pdef = self.getProblemDefinition()
        goal = pdef.getGoal()
        system = system_of(si)
        goal_fibre, goal_base = goal.fibre, goal.base
        tolerance = self.tolerance if self.tolerance is not None else goal.getThreshold()
        coarse = ob.ProblemDefinition(si)
        coarse.addStartState(self.getPlannerInputStates().nextStart())
        coarse.setGoal(GoalRegion(si, system, goal_fibre, goal_base, self.coarse))
        self.inner.setProblemDefinition(coarse)
        self.inner.setup()
        self.inner.solve(ptc)
        if not coarse.hasSolution():
            return ob.PlannerStatus(ob.PlannerStatus.TIMEOUT)
        path = coarse.getSolutionPath()
        corrector = SymmetryPathCorrector(si, tolerance, self.options)
        try:
            fixed = corrector.correct_trajectory(path_to_trajectory(system, path), goal_fibre,
                                                 goal_base)
        except CorrectionFailed:
            raw = path_to_trajectory(system, path)
            pdef.addSolutionPath(trajectory_to_path(si, raw), True,
                                 float(goal.distanceGoal(path.getState(path.getStateCount() - 1))),
                                 self.getName())
            return ob.PlannerStatus(ob.PlannerStatus.APPROXIMATE_SOLUTION)
        self.corrected = True
        pdef.addSolutionPath(trajectory_to_path(si, fixed), False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)
