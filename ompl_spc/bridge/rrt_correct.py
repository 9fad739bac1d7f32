"""RRT-Correct (paper section 6, Algorithms 4 and 5) as an OMPL planner.

Every node stores its whole path from the root (the "bouquet"): ExtendCorrect extends the
nearest node's path with a precomputed library path, then corrects the *whole* path
towards the sample with SPC with obstacles, as long as a correction makes progress, so a
new node reaches its sample exactly and need not pass through its parent any more.

The planner knows the space information (system, scene) and reads start and goal from
the problem definition, like OMPL's own planners; it runs in ``SimpleSetup`` and
``Benchmark``.  Tree statistics are attributes (``getPlannerData`` must not be overridden
from Python).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from ompl import base as ob
from ompl import util as ou

from ..core import checks
from ..core.base_control import base_grid, base_path_within, reach_base, transition
from ..core.errors import InputError
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from ..correction import (
    CorrectionOptions,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    correct,
    simplify,
)
from ..correction.cost import objective_of as cost_objective
from .general_extend import GeneralLibrary
from .objectives import problem_objective
from .sampling import Sampler
from .space_information import checked_system_of
from .spaces import path_to_trajectory, state_to_fibre_base, trajectory_to_path
from .tree import Tree, pose_distance

EXTENSION_TRIES = 8  # library paths tried, nearest first, until one does not collide
TRUNCATION_BACKOFF = 0.3  # s kept clear before the collision of a truncated extension
MIN_TRUNCATED = 0.3  # s, shortest truncated extension worth a node
SAMPLES_PER_PIECE = 8  # poses per library piece checked first, all candidates at once
MAX_LIBRARY_STARTS = 125  # initial base values of the Extend library, at most
PLANAR_LIBRARY_PATHS = 24  # library paths per initial base value, group of dim <= 3
SPATIAL_LIBRARY_PATHS = 64  # the same for a spatial group (SE(3): the needle)
# the planners' random streams (``RRTCorrect._generator``): one per use, so that changing
# one use leaves the others' numbers as they were
LIBRARY_STREAM, TREE_STREAM, ANYTIME_STREAM, REACH_STREAM, BACKWARD_STREAM = range(5)
GENERAL_PATHS = 4  # the general form's library: this many times ``library_paths`` paths
# (from one start, where section 5's has a grid of them)


class Nearest(NamedTuple):
    """The node nearest the goal, and its goal error."""

    node: int
    error: float


@dataclass(frozen=True)
class Library:
    """Paths from the identity for a grid of initial base values (Extend's primitives)."""

    starts: np.ndarray  # (G, m) initial base values
    controls: np.ndarray  # (G, M, K, m)
    durations: np.ndarray  # (G, M, K)
    ends: object  # group batch (G, M): end poses from the identity
    end_base: np.ndarray  # (G, M, m)
    samples: object  # group batch (G, M, S): poses along each path from the identity
    sample_base: np.ndarray  # (G, M, S, m): the base there

    @classmethod
    def build(cls, system, rng, grid=5, paths=24, pieces=2, duration=1.0, control_scale=1.0):
        """``grid`` values per base axis (fewer when grid^m would exceed
        ``MAX_LIBRARY_STARTS``), ``paths`` random paths of ``pieces`` pieces from each."""
        m = system.m
        low_z, high_z = system.limits.base_bounds()
        low_u, high_u = system.limits.control_bounds()
        starts = library_starts(system, grid)
        g = starts.shape[0]
        controls = rng.uniform(control_scale * low_u, control_scale * high_u,
                               (g, paths, pieces, m))
        durations = np.full((g, paths, pieces), duration)
        z = np.broadcast_to(starts[:, None], (g, paths, m)).copy()
        for k in range(pieces):  # keep the base inside its limits: clip the reachable rate
            nz = np.clip(z + controls[:, :, k] * duration, low_z, high_z)
            controls[:, :, k] = (nz - z) / duration
            z = nz
        ends = path_transforms(system, np.broadcast_to(starts[:, None], (g, paths, m)),
                               controls, durations)
        samples, sample_base = path_samples(system, starts, controls, durations)
        return cls(starts, controls, durations, ends, z, samples, sample_base)

    def sample_states(self, anchor, g, choices):
        """Poses (len(choices), S) and bases (len(choices), S, m) along library paths
        ``choices`` of start ``g`` moved to start at ``anchor``."""
        count, per = self.controls.shape[1], self.sample_base.shape[2]
        rows = ((g * count + np.asarray(choices))[:, None] * per + np.arange(per)).ravel()
        return anchor.compose(self.samples[rows]), self.sample_base[g, choices]

    def nearest_start(self, base):
        return int(np.argmin(np.sum((self.starts - base) ** 2, axis=1)))


def library_starts(system, grid):
    """The base values a library's paths start (or end) at: ``base_control.base_grid``,
    ``grid`` per axis, capped at ``MAX_LIBRARY_STARTS`` in all: shape (G, m)."""
    return base_grid(system.limits, grid, MAX_LIBRARY_STARTS)


def path_transforms(system, start_base, controls, durations):
    """End transforms from the identity of paths (G, M) of K pieces each: ``start_base``
    (G, M, m), ``controls`` (G, M, K, m), ``durations`` (G, M, K); a batch of G * M."""
    m = system.m
    g, paths, pieces = durations.shape
    base0 = (start_base[:, :, None] + np.concatenate(
        [np.zeros((g, paths, 1, m)), np.cumsum(controls * durations[..., None], axis=2)[:, :, :-1]],
        axis=2)).reshape(-1, m)
    flat_controls, flat_durations = controls.reshape(-1, m), durations.reshape(-1)
    transforms = system.pieces(base0, flat_controls, flat_durations,
                               system.substeps(base0, flat_controls, flat_durations))[0]
    first = np.arange(g * paths) * pieces
    ends = transforms[first]
    for k in range(1, pieces):
        ends = ends.compose(transforms[first + k])
    return ends


def library_paths_of(system) -> int:
    """Library paths per initial base value: ``PLANAR_LIBRARY_PATHS`` for a group of
    dimension 3 or less, ``SPATIAL_LIBRARY_PATHS`` above (more directions to cover)."""
    return PLANAR_LIBRARY_PATHS if system.group.dim <= 3 else SPATIAL_LIBRARY_PATHS


def path_samples(system, starts, controls, durations, per_piece=SAMPLES_PER_PIECE):
    """Poses from the identity (a batch of G * M * S, S = K * ``per_piece``) and bases (G,
    M, S, m) at ``per_piece`` evenly spaced times of every piece (its end included) of
    library paths from ``starts`` (G, m): each a path whose earlier pieces run whole, the
    sampled piece in part and the later ones not at all."""
    g, paths, pieces = durations.shape
    m = system.m
    fractions = np.arange(1, per_piece + 1) / per_piece
    share = np.zeros((pieces, per_piece, pieces))  # (sampled piece, fraction, piece)
    for k in range(pieces):
        share[k, :, :k] = 1.0
        share[k, :, k] = fractions
    share = share.reshape(-1, pieces)  # (S, K)
    run = durations[:, :, None, :] * share  # (G, M, S, K)
    count = run.shape[2]
    base = starts[:, None, None] + np.einsum("gmsk,gmkj->gmsj", run, controls)
    poses = path_transforms(system, np.broadcast_to(starts[:, None], (g, paths * count, m)),
                            np.repeat(controls, count, axis=1), run.reshape(g, -1, pieces))
    return poses, base


def _check_options(given):
    """RRT-Correct's options, each named when it is out of its range."""
    for key in ("goal_candidates", "library_grid", "library_pieces", "correction_iterations"):
        checks.integer(given[key], f"RRTCorrect.{key}", low=1)
    for key in ("library_paths", "max_iterations", "seed"):
        if given[key] is not None:
            checks.integer(given[key], f"RRTCorrect.{key}", low=1 if key != "seed" else 0)
    for key in ("piece_duration", "correction_time"):
        checks.positive(given[key], f"RRTCorrect.{key}")
    if given["max_duration"] is not None:
        checks.positive(given["max_duration"], "RRTCorrect.max_duration")
    if given["goal_tolerance"] is not None:
        checks.positive(given["goal_tolerance"], "RRTCorrect.goal_tolerance")
    checks.fraction(given["goal_bias"], "RRTCorrect.goal_bias")
    checks.fraction(given["progress"], "RRTCorrect.progress")
    checks.fraction(given["alpha"], "RRTCorrect.alpha", open_low=True)
    checks.flag(given["position_samples"], "RRTCorrect.position_samples")
    checks.fraction(given["sampler_share"], "RRTCorrect.sampler_share")


class RRTCorrect(ob.Planner):
    """RRT with path correction inside the tree (RRT-Correct).

    Each iteration either grows the tree towards a random sample or tries to connect it to
    the goal.  A sample is a position (``position_samples``, the default: the orientation is
    whatever the extension brings, like the paper's intermediate goals of Algorithm 2, and
    a position is cheap to reach exactly) or a full pose.  A goal attempt (probability
    ``goal_bias``) starts from one of the ``goal_candidates`` nodes nearest the goal, drawn
    at random, so that a node that fails once is not the only one tried.

    Options (keyword arguments and attributes): ``goal_bias`` (0.2); ``goal_candidates``
    (5); ``position_samples`` (True); ``library_grid`` (5) initial base values per base axis
    of the Extend library; ``library_paths`` (None: ``library_paths_of``, 24 planar, 64
    spatial) paths per initial base value; ``library_pieces`` (2) and ``piece_duration``
    (1.0 s) their shape; ``alpha`` (0.5) pull-back of intermediate goals in SPC with
    obstacles; ``progress`` (0.3) the progress a correction must make to be repeated;
    ``goal_tolerance`` (None: the goal's threshold) in metres, radians and base units;
    ``correction_iterations`` (150) Newton iterations one ExtendCorrect may spend, which
    keeps runs repeatable for an ``ompl.util.RNG`` seed on any machine; ``correction_time``
    (10 s) its wall-clock safety net, far above that work; ``max_iterations`` (None: until
    the termination condition) tree iterations of one ``solve``, a bound on the whole
    planner's work that does not depend on the machine's speed; ``seed`` (None: drawn from
    ``ompl.util.RNG``) the planner's own random numbers, for a caller that cannot seed
    OMPL's (which takes one seed per process); ``sampler`` ("uniform", the default,
    "gaussian" or "bridge": ``sampling.Sampler``) draws ``sampler_share`` (0.5) of the
    samples near obstacles, where narrow passages are; ``max_duration`` (None: no bound) s,
    a bound on the duration of every node's path from the root (a replan that must not last
    much longer than what was left of a plan): an extension beyond it fails.  ``solve``
    returns at the first exact path, unless the problem definition has an optimisation
    objective: then it searches on (``Anytime``) until the termination condition or
    ``max_iterations``, and returns the cheapest exact path.

    Statistics, kept after ``solve`` until ``clear``: ``nodes`` (each node's path from the
    root), ``parents``, ``iterations``, ``corrections`` (ExtendCorrect calls),
    ``exact_connections`` (corrections that reached their sample or the goal exactly),
    ``goal_attempts``, ``truncated_extensions`` and ``stage_times`` (seconds in extend,
    with its collision checks, and in correct); with an objective ``improvements``
    ((seconds into ``solve``, cost) of each) and ``first_exact`` (the first exact path).
    """

    def __init__(self, si, goal_bias=0.2, goal_candidates=5, position_samples=True,
                 library_grid=5, library_paths=None, library_pieces=2, piece_duration=1.0,
                 alpha=0.5, progress=0.3, goal_tolerance=None, correction_iterations=150,
                 correction_time=10.0, max_iterations=None, seed=None, sampler="uniform",
                 sampler_share=0.5, max_duration=None, name="RRTCorrect"):
        system = checked_system_of(si, "RRTCorrect.si")
        if not isinstance(name, str):
            raise InputError("RRTCorrect.name", f"must be a string, got {name!r}")
        _check_options(locals())
        samples = Sampler(sampler, system.group, si.sampling_bounds, si.scene, sampler_share,
                          "RRTCorrect.sampler")
        super().__init__(si, name)
        self.system = system
        self.scene = si.scene
        self.sampling_bounds = si.sampling_bounds
        # the diagonal of the sampled region (m): a general system's library pieces grow with it
        self.sampling_extent = float(np.linalg.norm(np.subtract(*si.sampling_bounds[::-1])))
        self.goal_bias = goal_bias
        self.goal_candidates = goal_candidates
        self.position_samples = position_samples
        self.library_grid = library_grid
        self.library_paths = (library_paths if library_paths is not None
                              else library_paths_of(self.system))
        self.library_pieces = library_pieces
        self.piece_duration = piece_duration
        self.alpha = alpha
        self.progress = progress
        self.goal_tolerance = goal_tolerance
        self.correction_iterations = correction_iterations
        self.correction_time = correction_time
        self.max_iterations = max_iterations
        self.seed = seed
        self.sampler = sampler
        self.sampler_share = sampler_share
        self._sampler = samples
        self.max_duration = max_duration
        self.library = None
        self.clear()

    simplify_iterations = 2000  # work of one simplification of the anytime search
    resimplify_every = 25  # nodes added between simplifications of its best path

    OPTIONS = ("goal_bias", "goal_candidates", "position_samples", "library_grid",
               "library_paths", "library_pieces", "piece_duration", "alpha", "progress",
               "goal_tolerance", "correction_iterations", "correction_time", "max_iterations",
               "seed", "sampler", "sampler_share", "max_duration")

    def settings(self) -> dict:
        """The options by name (the wheel's ``params()`` is not usable from Python)."""
        return {name: getattr(self, name) for name in self.OPTIONS}

    def statistics(self) -> dict:
        """The run's counters by name (what ``benchmark`` records; kept until ``clear``)."""
        return {"nodes": len(self.nodes), "iterations": self.iterations,
                "corrections": self.corrections, "exact_connections": self.exact_connections,
                "goal_attempts": self.goal_attempts,
                "truncated_extensions": self.truncated_extensions,
                "extend_s": self.stage_times["extend"], "correct_s": self.stage_times["correct"],
                "improvements": len(self.improvements)}

    # --- OMPL interface ------------------------------------------------------------------
    def clear(self):
        super().clear()
        self.tree = Tree()  # the nodes: each one's path from the root, parent, features
        self.iterations = 0
        self.corrections = 0
        self.exact_connections = 0
        self.goal_attempts = 0
        self.truncated_extensions = 0
        self.stage_times = {"extend": 0.0, "correct": 0.0}
        self.improvements = []  # (seconds into solve, best cost) of each one (anytime)
        self.first_exact = None  # the first exact path of the anytime search
        self._reach_generator = None  # reach_base's guesses: drawn at first use (_reach_rng)

    def setup(self):
        """Builds the Extend library once."""
        super().setup()
        if self.library is None:
            self.library = self._build_library(LIBRARY_STREAM, Library)

    def _build_library(self, stream, paper_form):
        """An Extend library drawn from ``stream``: the general form's, or ``paper_form``'s
        (``Library`` forward, ``BackwardLibrary`` backward) for section-5 systems."""
        rng = self._generator(stream)
        if self.system.general:
            return GeneralLibrary.build(self.system, rng, GENERAL_PATHS * self.library_paths,
                                        self.library_pieces, self.piece_duration,
                                        self.sampling_extent)
        return paper_form.build(self.system, rng, self.library_grid, self.library_paths,
                                self.library_pieces, self.piece_duration)

    def solve(self, ptc):
        system = self.system
        pdef = self.getProblemDefinition()
        goal = pdef.getGoal()
        start_state = self.getPlannerInputStates().nextStart()
        if start_state is None:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        start_fibre, start_base = state_to_fibre_base(system, start_state)
        target = _goal_of(system, goal, self.getSpaceInformation())
        tolerance = self.goal_tolerance if self.goal_tolerance is not None else goal.getThreshold()
        rng = self._generator(TREE_STREAM)
        if self.library is None:
            self.setup()
        if not self.nodes:
            root = Trajectory.create(system, start_fibre, start_base, np.zeros((0, system.k)),
                                     np.zeros(0))
            self._add(root, -1)
        best = self._best(target)
        towards_target = Goal(target.fibre, None, target.fixes_orientation)
        last = None if self.max_iterations is None else self.iterations + self.max_iterations
        anytime = self._anytime(pdef, target, tolerance)
        while (not ptc() and (best.error > tolerance or anytime is not None)
               and (last is None or self.iterations < last)):
            self.iterations += 1
            if rng.random() < self.goal_bias:
                self.goal_attempts += 1
                node, towards, end_goal = self._goal_candidate(target, rng), towards_target, target
            else:
                towards, end_goal = self._sample(rng), None
                node = self._nearest(towards)
            path = self._extend_correct(node, towards, end_goal, tolerance, rng, ptc)
            if path is None:
                self.tree.failures[node] += 1
            if path is None or ptc():  # an extension cut short by ptc is not repeatable
                continue
            self._add(path, node)
            err = _goal_error(target, path)
            if err < best.error:
                best = Nearest(len(self.nodes) - 1, err)
            if anytime is not None:
                anytime.step(path if err <= tolerance else None, ptc)
        index, err = best.node, best.error
        exact = err <= tolerance
        if anytime is not None and anytime.best is not None:
            anytime.finish()
            return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)
        path = trajectory_to_path(self.getSpaceInformation(), self.nodes[index])
        pdef.addSolutionPath(path, not exact, 0.0 if exact else float(err), self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION if exact
                                else ob.PlannerStatus.APPROXIMATE_SOLUTION)

    def _anytime(self, pdef, target, tolerance) -> Anytime | None:
        """The anytime search's state when the problem definition has an objective."""
        self.improvements = []
        objective = problem_objective(pdef, self.getSpaceInformation())
        if objective is None:
            return None
        return Anytime(self, pdef, objective, target, tolerance)

    @property
    def _reach_rng(self):
        """The random numbers of ``reach_base``'s guesses, made at their first use: without
        ``seed`` each generator draws from OMPL's RNG, so one made in ``clear`` (called by
        the constructor) would shift every later stream, the library's and the tree's."""
        if self._reach_generator is None:
            self._reach_generator = self._generator(REACH_STREAM)
        return self._reach_generator

    def _generator(self, stream):
        """A numpy Generator from ``seed`` (one stream per use) or from OMPL's RNG."""
        if self.seed is None:
            return np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 1))
        return np.random.default_rng([self.seed, stream])

    # --- the algorithm --------------------------------------------------------------------
    @property
    def nodes(self):
        """Each node's path from the root (the tree's)."""
        return self.tree.paths

    @property
    def parents(self):
        """The node each node was extended from (-1: the root)."""
        return self.tree.parents

    def _add(self, trajectory, parent):
        self.tree.add(trajectory, parent, self.system)

    def _best(self, target) -> Nearest:
        """The node nearest the goal."""
        errs = [_goal_error(target, t) for t in self.nodes]
        i = int(np.argmin(errs))
        return Nearest(i, errs[i])

    def _nearest(self, towards: Goal) -> int:
        """The node nearest the sample (``tree.nearest_node``: a car or needle reaches what
        is ahead of it; failed extensions count against a node)."""
        return self.tree.nearest(towards)

    def _goal_candidate(self, target: Goal, rng) -> int:
        """One of the ``goal_candidates`` nodes nearest the goal, at random."""
        return self.tree.near_goal(target, self.goal_candidates, rng)

    def _sample(self, rng) -> Goal:
        """A random position (with a random orientation unless ``position_samples``, or
        the group has no position), drawn by the ``sampler``."""
        group = self.system.group
        fibre = self._sampler.sample(rng)
        return Goal(fibre, None, orientation=not (self.position_samples and group.position_dim))

    def _extend(self, node, towards: Goal, end_goal) -> Extension | None:
        """The extended path from the root: the node's path, a transition piece from the
        node's base to the library's nearest initial base, then the library path that,
        moved to the node by the group action, ends nearest ``towards``, or the next
        nearest when it collides (``EXTENSION_TRIES`` in all); for the goal a last
        transition piece to the goal's base.  When every try collides, the nearest one up
        to ``TRUNCATION_BACKOFF`` before its collision (``truncated``), if that leaves at
        least ``MIN_TRUNCATED`` s; else None.  A system of the general form takes its
        library paths from the node's own end base (``general_extend``)."""
        if self.system.general:
            return self._extend_general(node, towards, end_goal)
        path = self.nodes[node]
        lib = self.library
        g = lib.nearest_start(path.final_base)
        ctrl, dur = transition(self.system.limits, path.final_base, lib.starts[g])
        lead = Trajectory.create(self.system, path.final_fibre, path.final_base, ctrl[None],
                                 dur[None])
        anchor = lead.final_fibre
        count = lib.controls.shape[1]
        ends = anchor.compose(lib.ends[g * count:(g + 1) * count])
        ranked = np.argsort(pose_distance(*ends.features(), towards))[:EXTENSION_TRIES]
        clear = np.ones(len(ranked), dtype=bool)
        if self.scene is not None:  # a library path through an obstacle at a sample collides
            fibre, base = lib.sample_states(anchor, g, ranked)
            clear = np.all(self.scene.margins(fibre, base).reshape(len(ranked), -1) > 0,
                           axis=1)
        nearest = None
        for choice, free in zip(ranked, clear):
            if not free and nearest is not None:
                continue
            new = lead.then(Trajectory.create(self.system, anchor, lib.starts[g],
                                              lib.controls[g, choice], lib.durations[g, choice]))
            if end_goal is not None and end_goal.fixes_base:
                ctrl, dur = transition(self.system.limits, new.final_base,
                                       end_goal.base_from(new.final_base))
                new = new.then(Trajectory.create(self.system, new.final_fibre, new.final_base,
                                                 ctrl[None], dur[None]))
            new = Trajectory.create(self.system, path.final_fibre, path.final_base,
                                    new.controls, new.durations)
            nearest = new if nearest is None else nearest
            if free and (self.scene is None or self.scene.trajectory_valid(new)):
                return Extension(_joined(path, new), False)
        hit = self.scene.first_collision(nearest)  # all collide: keep the nearest's free start
        keep = hit - min(TRUNCATION_BACKOFF, 0.5 * hit)
        if keep >= MIN_TRUNCATED:
            return Extension(_joined(path, nearest.prefix(keep)), True)
        return None

    def _extend_general(self, node, towards: Goal, end_goal) -> Extension | None:
        """``_extend`` for the general form: the library's control sequences run from the
        node's end state (base integrated, paths leaving the base limits dropped), ranked
        by how near ``towards`` they end; for the goal, pieces that bring the base to the
        goal's (``base_control.reach_base``)."""
        system, lib = self.system, self.library
        path = self.nodes[node]
        ends, _, within = lib.from_base(system, path.final_base)
        distance = pose_distance(*path.final_fibre.compose(ends).features(), towards)
        ranked = np.argsort(np.where(within, distance, np.inf))
        nearest = None
        for choice in ranked[:EXTENSION_TRIES]:
            if not within[choice]:
                break
            new = Trajectory.create(system, path.final_fibre, path.final_base,
                                    lib.controls[choice], lib.durations[choice])
            if end_goal is not None and end_goal.fixes_base and system.m:
                reach = reach_base(system, new.final_base, end_goal.base_from(new.final_base),
                                   self._reach_rng, lib.unit)
                if reach is None:
                    continue
                new = Trajectory.create(system, path.final_fibre, path.final_base,
                                        np.concatenate([new.controls, reach[0]]),
                                        np.concatenate([new.durations, reach[1]]))
            if not base_stays_within(new):
                continue
            nearest = new if nearest is None else nearest
            if self.scene is None or self.scene.trajectory_valid(new):
                return Extension(_joined(path, new), False)
        if nearest is None:
            return None
        hit = self.scene.first_collision(nearest)  # all collide: keep the nearest's free start
        keep = hit - min(TRUNCATION_BACKOFF, 0.5 * hit)
        if keep >= MIN_TRUNCATED:
            return Extension(_joined(path, nearest.prefix(keep)), True)
        return None

    def _extend_correct(self, node, towards: Goal, end_goal, tolerance, rng, stop=None):
        """Algorithm 5: extend, then SPC with obstacles towards ``towards`` (the extended path
        is the original plan).  Returns a collision-free path from the root within
        ``max_duration``, or None."""
        began = time.perf_counter()
        extension = self._extend(node, towards, end_goal)
        checked_at = time.perf_counter()
        self.stage_times["extend"] += checked_at - began
        if extension is None:
            return None
        if extension.truncated:  # RRT's own extend: as far as it goes free, uncorrected
            self.truncated_extensions += 1
            return self._bounded(extension.path)
        extended = extension.path
        self.corrections += 1
        options = CorrectionOptions(  # samples need not be reached: no restarts, no search
            SolverOptions(progress=self.progress, last_resort=False,
                          fallback=self.system.general
                          or (end_goal is not None and towards.fixes_orientation)),
            ObstacleOptions(alpha=self.alpha, restarts=0), SearchOptions(share=0.0),
            seed=int(rng.integers(2**31)))
        result = correct(extended, towards, tolerance, scene=self.scene, original=extended,
                         options=options, time_limit=self.correction_time,
                         max_iterations=self.correction_iterations, stop=stop,
                         known_free=self.nodes[node].duration)
        self.stage_times["correct"] += time.perf_counter() - checked_at
        if result.success:
            self.exact_connections += 1
            return self._bounded(result.trajectory)
        return self._bounded(result.closest if result.closest is not None else extended)

    def _bounded(self, path):
        """``path``, or None when it lasts longer than ``max_duration``."""
        too_long = self.max_duration is not None and path.duration > self.max_duration
        return None if too_long else path


class Anytime:
    """RRT-Correct with an optimisation objective: after the first exact path the tree
    keeps growing; every exact path it makes, and after every ``resimplify_every`` nodes
    it adds the best path so far, is simplified (``correction.simplify``,
    ``simplify_iterations`` of work, a seed of its own each time: attributes of the
    planner), and the cheapest exact path is kept.  Each improvement goes to OMPL
    (``addSolutionPath``; the problem definition's intermediate solution callback too
    where the bindings let one be read) and to the planner's ``improvements``, which the
    benchmark writes as OMPL's progress rows."""

    def __init__(self, planner: RRTCorrect, pdef, objective, target: Goal, tolerance):
        self.planner, self.pdef, self.objective = planner, pdef, objective
        self.measure = cost_objective(objective, planner.system)
        self.target, self.tolerance = target, tolerance
        self.began = time.perf_counter()
        self.best = None
        self.cost = np.inf
        self.rng = None
        self.since = 0  # nodes added since the last simplification

    def step(self, exact_path, ptc):
        """After a tree iteration: simplify its new exact path, if any, or now and then
        the best one again."""
        self.since += 1
        if exact_path is not None:
            if self.best is None:
                self.planner.first_exact = exact_path
                self.rng = self.planner._generator(ANYTIME_STREAM)
                self._offer(exact_path, None)
            self._simplify(exact_path, ptc)
        elif self.best is not None and self.since >= self.planner.resimplify_every:
            self._simplify(self.best, ptc)

    def _simplify(self, trajectory, ptc):
        self.since = 0
        result = simplify(trajectory, self.target, self.tolerance, scene=self.planner.scene,
                          objective=self.objective,
                          max_iterations=self.planner.simplify_iterations,
                          seed=int(self.rng.integers(2**31)), stop=ptc)
        if result.success:
            self._offer(result.trajectory, result.cost_after)

    def _offer(self, trajectory, cost):
        """Keep ``trajectory`` if it is the cheapest so far; hand it to OMPL."""
        cost = self.measure.cost(trajectory) if cost is None else cost
        if cost >= self.cost:
            return
        self.best, self.cost = trajectory, cost
        self.planner.improvements.append((time.perf_counter() - self.began, float(cost)))
        planner = self.planner
        path = trajectory_to_path(planner.getSpaceInformation(), trajectory)
        self.pdef.addSolutionPath(path, False, 0.0, planner.getName())
        callback = _intermediate_callback(self.pdef)
        if callback is not None:
            callback(planner, [path.getState(i) for i in range(path.getStateCount())],
                     ob.Cost(float(cost)))

    def finish(self):
        """Make the cheapest path the problem definition's solution (OMPL ranks paths
        added without a cost by their duration, which is not every objective)."""
        best = path_to_trajectory(self.planner.system, self.pdef.getSolutionPath())
        if not np.array_equal(best.durations, self.best.durations):
            self.pdef.clearSolutionPaths()
            self.pdef.addSolutionPath(trajectory_to_path(self.planner.getSpaceInformation(),
                                                         self.best), False, 0.0,
                                      self.planner.getName())


def _intermediate_callback(pdef):
    """The problem definition's intermediate solution callback, or None: the ompl 2.0.1
    wheel binds neither setting nor reading one from Python (TypeError), so from Python
    improvements are seen through ``getSolutionPath`` and the planner's
    ``improvements``."""
    try:
        callback = pdef.getIntermediateSolutionCallback()
    except TypeError:
        return None
    return callback if callable(callback) else None


@dataclass(frozen=True)
class Extension:
    path: Trajectory  # from the root
    truncated: bool  # cut short of a collision, not to be corrected


def _joined(path, new):
    """``path`` then ``new`` as one trajectory (sub-steps of a fresh integration).  In the
    general form with a base, ``new`` starting at ``path``'s end state, the pieces and base
    knots both already have are those a fresh integration gives (each piece's sub-steps are
    set from the base it starts at): they are kept, not integrated again."""
    joined = path.then(new)
    system = joined.system
    if system.general and system.m:
        joined.__dict__["base_knots"] = np.concatenate([path.base_knots, new.base_knots[1:]])
        return joined
    return Trajectory.create(system, joined.start_fibre, joined.start_base,
                             joined.controls, joined.durations)


def base_stays_within(trajectory) -> bool:
    """The base within its limits along ``trajectory`` (``base_control.base_path_within``)."""
    return base_path_within(trajectory)


def _goal_of(system, goal, si) -> Goal:
    """The ``Goal`` of our ``GoalRegion``, or of any sampleable goal (a full state)."""
    if hasattr(goal, "goal"):
        return goal.goal
    state = si.allocState()
    goal.sampleGoal(state)
    return Goal(*state_to_fibre_base(system, state))


def _goal_error(target: Goal, trajectory) -> float:
    return target.errors(trajectory.final_fibre,
                         trajectory.final_base if target.fixes_base else None).worst
