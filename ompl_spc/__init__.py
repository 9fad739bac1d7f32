"""ompl-spc: Symmetry Path Correction (Seiler et al., IJRR 2012) for OMPL.

The OMPL-facing entry points::

    problem = ompl_spc.load_problem("problem.json")
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation()))
    corrector = ompl_spc.SymmetryPathCorrector(ss.getSpaceInformation(), tolerance=0.01)

and the plain-array core: ``correct`` on ``Trajectory`` objects, towards a ``Goal``, and
``simplify``, which makes an exact path cheaper.

The public names are imported when first used (PEP 562), so that ``import ompl_spc.core``
or ``ompl_spc.correction`` does not load OMPL and the command line starts quickly.
"""

from __future__ import annotations

import importlib

_MODULES = {  # public name -> module that defines it
    "load_correction_problem": "formats", "load_problem": "bridge.problem",
    "PlannerThenSPC": "bridge.corrector", "SymmetryPathCorrector": "bridge.corrector",
    "Problem": "bridge.problem", "RRTCorrect": "bridge.rrt_correct",
    "RRTCorrectBi": "bridge.rrt_correct_bi",
    "SystemSpaceInformation": "bridge.space_information",
    "path_to_trajectory": "bridge.spaces", "trajectory_to_path": "bridge.spaces",
    "CorrectionFailed": "core.errors", "InputError": "core.errors",
    "Goal": "core.goal", "GoalErrors": "core.goal", "Scene": "core.geometry",
    "Shape": "core.geometry", "SymmetricSystem": "core.system", "Trajectory": "core.trajectory",
    "make_system": "core.registry", "register_system": "core.registry",
    **{name: "core.lie" for name in ("SE2", "SE3", "SO3", "R2", "R3")},
    **{name: "correction" for name in ("CorrectionOptions", "CorrectionResult",
                                       "ObstacleOptions", "SearchOptions", "SimplifyOptions",
                                       "SimplifyResult", "SolverOptions", "Status", "correct",
                                       "simplify")},
    **{name: "bridge.objectives" for name in ("DurationObjective", "make_objective")},
}

__all__ = sorted(_MODULES)


def __getattr__(name):
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f"module 'ompl_spc' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
