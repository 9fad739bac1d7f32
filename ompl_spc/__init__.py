"""ompl-spc: Symmetry Path Correction (Seiler et al., IJRR 2012) for OMPL.

The OMPL-facing entry points (SPEC section 4)::

    problem = ompl_spc.load_problem("problem.json")
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation()))
    corrector = ompl_spc.SymmetryPathCorrector(ss.getSpaceInformation(), tolerance=0.01)

and the plain-array core: ``correct`` (Algorithms 1 and 2) on ``Trajectory`` objects.
"""

from .corrector import PlannerThenSPC, SymmetryPathCorrector
from .errors import CorrectionFailed, InputError
from .lie import SE2, SE3
from .planner import RRTCorrect
from .problem import Problem, load_problem
from .spc import CorrectionResult, SPCOptions, correct
from .systems import make_system
from .trajectory import Trajectory

__all__ = [
    "SE2", "SE3", "CorrectionFailed", "CorrectionResult", "InputError", "PlannerThenSPC",
    "Problem", "RRTCorrect", "SPCOptions", "SymmetryPathCorrector", "Trajectory", "correct",
    "load_problem", "make_system",
]
