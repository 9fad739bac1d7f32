"""Planning a problem with RRT-Correct or an OMPL control planner, by name, with a result
verified independently of the planner: the returned controls are re-integrated and checked
against the goal and the scene (OMPL's ``PathControl.check()`` re-propagates in whole
steps, so it rejects stretched paths that are exact)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass

from ompl import base as ob
from ompl import control as oc

from ..core.errors import InputError
from ..core.trajectory import Trajectory
from .corrector import PlannerThenSPC
from .objectives import make_objective
from .problem import PathCheck, Problem
from .rrt_correct import RRTCorrect
from .rrt_correct_bi import RRTCorrectBi
from .spaces import path_to_trajectory

PLANNERS = {
    "rrt-correct": RRTCorrect,
    "rrt-correct-bi": RRTCorrectBi,
    "rrt": oc.RRT,
    "kpiece": oc.KPIECE1,
    "est": oc.EST,
    "rrt+spc": lambda si: PlannerThenSPC(si, oc.RRT),
    "kpiece+spc": lambda si: PlannerThenSPC(si, oc.KPIECE1),
    "est+spc": lambda si: PlannerThenSPC(si, oc.EST),
}
UNUSABLE = {"sst": "oc.SST has no constructor in the ompl 2.0.1 Python bindings",
            "pdst": "oc.PDST has no constructor in the ompl 2.0.1 Python bindings"}


SETTABLE = {"rrt-correct": RRTCorrect, "rrt-correct-bi": RRTCorrectBi}  # take options
# plan's default: the two trees were exact as often as the single tree or more on every
# shipped suite, same seeds (benchmarks/trees.py; docs/benchmarks.md)
DEFAULT_PLANNER = "rrt-correct-bi"


def make_planner(name, si, **settings):
    """Planner ``name`` on ``si``; ``settings`` are RRT-Correct's options.  ``name`` may
    carry settings of its own (``planner_spec``), which ``settings`` override; such a
    planner is named after its settings in OMPL's logs, apart from the plain one."""
    base, given = planner_spec(name)
    if given:
        label = name.split(":", 1)[1]
        settings = {**given, "name": f"{SETTABLE[base].__name__}({label})", **settings}
    return PLANNERS[base](si, **settings)


def planner_spec(text, option="--planner"):
    """(planner name, settings) of ``NAME`` or ``NAME:key=value[:key=value...]`` (only
    RRT-Correct's planners take settings: their options, values as in JSON or bare
    words, e.g. ``rrt-correct-bi:sampler=uniform``); ``InputError`` naming ``option`` when
    the name, a key or a value is wrong."""
    name, *items = str(text).split(":")
    check_planner_name(name, option)
    if items and name not in SETTABLE:
        raise InputError(option, f"{text}: only {', '.join(SETTABLE)} take settings")
    settings = {}
    for item in items:
        key, equals, value = item.partition("=")
        if not equals or key not in SETTABLE[name].OPTIONS:
            raise InputError(option, f"{text}: {item!r} is not OPTION=VALUE with one of "
                             f"{', '.join(SETTABLE[name].OPTIONS)}")
        try:
            settings[key] = json.loads(value)
        except ValueError:
            settings[key] = value
    return name, settings


def check_planner_name(name, option="--planner"):
    """``InputError`` naming ``option`` unless ``name`` (with any settings) is a usable
    planner; settings are checked by making the planner on a small problem."""
    base = str(name).split(":")[0]
    if base in UNUSABLE:
        raise InputError(option, f"{base}: {UNUSABLE[base]}")
    if base not in PLANNERS:
        raise InputError(option, f"unknown planner {base!r}; expected one of "
                         f"{', '.join(PLANNERS)}")
    if base != name:
        settings = planner_spec(name, option)[1]
        try:
            PLANNERS[base](_probe_space_information(), **settings)
        except InputError as err:
            raise InputError(option, f"{name}: {err}") from None


def takes_iterations(name) -> bool:
    """True when planner ``name`` counts its work in tree iterations (``max_iterations``)."""
    return str(name).split(":")[0] in SETTABLE


def _probe_space_information():
    from ..core.registry import make_system
    from .space_information import SystemSpaceInformation

    return SystemSpaceInformation(make_system("car"), None, ([0.0, 0.0], [1.0, 1.0]))


@dataclass
class PlanResult:
    """``solved`` and ``approximate`` are OMPL's: an exact solution by OMPL's goal test, or
    the approximate path a planner returned; ``check`` (None without a path) is ours:
    ``exact`` only when the re-integrated path reaches the goal at the tolerance and is
    collision free (docs/formats.md, "Results: one vocabulary")."""

    planner: str
    solved: bool
    time_s: float
    trajectory: Trajectory | None = None
    check: PathCheck | None = None
    objective: str | None = None  # what the planner was asked to minimise
    improvements: tuple = ()  # (seconds into the solve, cost) of each better exact path

    @property
    def has_path(self) -> bool:
        return self.trajectory is not None

    @property
    def approximate(self) -> bool:
        return self.has_path and not self.solved

    @property
    def exact(self) -> bool:
        return self.check is not None and self.check.exact


def plan(problem: Problem, planner_name=DEFAULT_PLANNER, time_limit=10.0, stop=None,
         objective=None, **settings):
    """Solve ``problem`` within ``time_limit`` s, or until ``stop()`` (a callable) is True:
    a ``PlanResult``.  ``objective`` ("duration", "length" or None) is set on the setup
    as an OMPL optimisation objective: RRT-Correct then searches on and simplifies until
    the time or its ``max_iterations``, the ``+spc`` planners simplify their corrected
    path.  ``settings``: the planner's options (RRT-Correct's ``max_iterations`` bounds
    its work by tree iterations: with it, and the time as a safety net, a run is the same
    on any machine)."""
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    if objective is not None:
        ss.setOptimizationObjective(make_objective(si, objective))
    planner = make_planner(planner_name, si, **settings)
    ss.setPlanner(planner)
    ptc = ob.timedPlannerTerminationCondition(float(time_limit))
    if stop is not None:
        ptc = ob.plannerOrTerminationCondition(ptc, ob.PlannerTerminationCondition(stop))
    start = time.perf_counter()
    ss.solve(ptc)
    elapsed = time.perf_counter() - start
    if not ss.haveSolutionPath():
        return PlanResult(planner_name, False, elapsed, objective=objective)
    solved = bool(ss.haveExactSolutionPath())  # what OMPL's Benchmark records as "solved"
    trajectory = path_to_trajectory(problem.system, ss.getSolutionPath())
    return PlanResult(planner_name, solved, elapsed, trajectory,
                      problem.check(trajectory), objective,
                      tuple(getattr(planner, "improvements", ())))
