"""ompl-spc: Symmetry Path Correction (Seiler et al., IJRR 2012) for OMPL.

The OMPL-facing entry points::

    problem = ompl_spc.load_problem("problem.json")
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation()))
    corrector = ompl_spc.SymmetryPathCorrector(ss.getSpaceInformation(), tolerance=0.01)

and the plain-array core: ``correct`` on ``Trajectory`` objects, towards a ``Goal``.
"""

from .app.formats import load_correction_problem, load_problem
from .bridge.corrector import PlannerThenSPC, SymmetryPathCorrector
from .bridge.problem import Problem
from .bridge.rrt_correct import RRTCorrect
from .bridge.space_information import SystemSpaceInformation
from .bridge.spaces import path_to_trajectory, trajectory_to_path
from .core.errors import CorrectionFailed, InputError
from .core.goal import Goal, GoalErrors
from .core.lie import SE2, SE3
from .core.scene import Scene, Shape
from .core.systems import make_system
from .core.trajectory import Trajectory
from .correction import (
    CorrectionOptions,
    CorrectionResult,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    Status,
    correct,
)

__all__ = [
    "SE2", "SE3", "CorrectionFailed", "CorrectionOptions", "CorrectionResult", "Goal",
    "GoalErrors", "InputError", "ObstacleOptions", "PlannerThenSPC", "Problem", "RRTCorrect",
    "Scene", "SearchOptions", "Shape", "SolverOptions", "Status", "SymmetryPathCorrector",
    "SystemSpaceInformation", "Trajectory", "correct", "load_correction_problem", "load_problem",
    "make_system",
    "path_to_trajectory", "trajectory_to_path",
]
