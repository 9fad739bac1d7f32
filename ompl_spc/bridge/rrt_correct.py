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

from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import util as ou

from ..core.base_control import transition
from ..core.goal import Goal
from ..core.lie import SE2, SE3
from ..core.trajectory import Trajectory
from ..correction import (
    CorrectionOptions,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    correct,
)
from .space_information import system_of
from .spaces import state_to_fibre_base, trajectory_to_path

HEADING_WEIGHT = 0.5  # metres per unit of heading-vector difference in nearest neighbours


@dataclass(frozen=True)
class Library:
    """Paths from the identity for a grid of initial base values (Extend's primitives)."""

    starts: np.ndarray  # (G, 2) initial base values
    controls: np.ndarray  # (G, M, K, 2)
    durations: np.ndarray  # (G, M, K)
    ends: object  # group batch (G, M): end poses from the identity
    end_base: np.ndarray  # (G, M, 2)

    @classmethod
    def build(cls, system, rng, grid=5, paths=24, pieces=2, duration=1.0, control_scale=1.0):
        low_z, high_z = system.limits.base_bounds()
        low_u, high_u = system.limits.control_bounds()
        axes = [np.linspace(low_z[k], high_z[k], grid) for k in range(2)]
        starts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 2)
        g = starts.shape[0]
        controls = rng.uniform(control_scale * low_u, control_scale * high_u,
                               (g, paths, pieces, 2))
        durations = np.full((g, paths, pieces), duration)
        z = np.broadcast_to(starts[:, None], (g, paths, 2)).copy()
        for k in range(pieces):  # keep the base inside its limits: clip the reachable rate
            nz = np.clip(z + controls[:, :, k] * duration, low_z, high_z)
            controls[:, :, k] = (nz - z) / duration
            z = nz
        base0 = (starts[:, None, None] + np.concatenate(
            [np.zeros((g, paths, 1, 2)), np.cumsum(controls * duration, axis=2)[:, :, :-1]],
            axis=2)).reshape(-1, 2)
        flat_controls, flat_durations = controls.reshape(-1, 2), durations.reshape(-1)
        transforms = system.pieces(base0, flat_controls, flat_durations,
                                   system.substeps(base0, flat_controls, flat_durations))[0]
        first = np.arange(g * paths) * pieces
        ends = transforms[first]
        for k in range(1, pieces):
            ends = ends.compose(transforms[first + k])
        return cls(starts, controls, durations, ends, z)

    def nearest_start(self, base):
        return int(np.argmin(np.sum((self.starts - base) ** 2, axis=1)))


def pose_features(fibre):
    """(positions, heading vectors) of a batch: SE(2) (cos, sin); SE(3) the body z axis."""
    if isinstance(fibre, SE2):
        theta = fibre.params[..., 2]
        return fibre.params[..., :2], np.stack([np.cos(theta), np.sin(theta)], -1)
    return fibre.translation, fibre.rotation[..., :, 2]


def feature_distance(positions, headings, position, heading):
    return (np.linalg.norm(positions - position, axis=-1)
            + HEADING_WEIGHT * np.linalg.norm(headings - heading, axis=-1))


class RRTCorrect(ob.Planner):
    """RRT with path correction inside the tree (RRT-Correct).

    Options (keyword arguments and attributes):
    ``goal_bias`` (0.2) probability of sampling the goal; ``library_grid`` (5) initial
    base values per base axis of the Extend library; ``library_paths`` (24) paths per
    initial base value; ``library_pieces`` (2) and ``piece_duration`` (1.0 s) their shape;
    ``alpha`` (0.5) pull-back of intermediate goals in SPC with obstacles; ``progress``
    (0.3) the progress a correction must make to be repeated; ``goal_tolerance`` (None:
    the goal's threshold) in metres, radians and base units; ``correction_iterations``
    (150) Newton iterations one ExtendCorrect may spend, which keeps runs repeatable for an
    ``ompl.util.RNG`` seed; ``correction_time`` (0.4 s) its wall-clock cap, a safety net that
    bounds how late ``solve`` returns after its termination condition.
    """

    def __init__(self, si, goal_bias=0.2, library_grid=5, library_paths=24, library_pieces=2,
                 piece_duration=1.0, alpha=0.5, progress=0.3, goal_tolerance=None,
                 correction_iterations=150, correction_time=0.4, name="RRTCorrect"):
        super().__init__(si, name)
        self.system = system_of(si)
        self.scene = si.scene
        self.sampling_bounds = si.sampling_bounds
        self.goal_bias = goal_bias
        self.library_grid = library_grid
        self.library_paths = library_paths
        self.library_pieces = library_pieces
        self.piece_duration = piece_duration
        self.alpha = alpha
        self.progress = progress
        self.goal_tolerance = goal_tolerance
        self.correction_iterations = correction_iterations
        self.correction_time = correction_time
        self.library = None
        self.clear()

    OPTIONS = ("goal_bias", "library_grid", "library_paths", "library_pieces", "piece_duration",
               "alpha", "progress", "goal_tolerance", "correction_iterations", "correction_time")

    def settings(self) -> dict:
        """The options by name (the wheel's ``params()`` is not usable from Python)."""
        return {name: getattr(self, name) for name in self.OPTIONS}

    # --- OMPL interface ------------------------------------------------------------------
    def clear(self):
        super().clear()
        self.nodes = []  # Trajectory from the root, per node
        self.parents = []  # index of the node each node was extended from (-1: root)
        self.iterations = 0
        self.corrections = 0
        self.exact_connections = 0

    def setup(self):
        """Builds the Extend library once (seeded from ``ompl.util.RNG``)."""
        super().setup()
        if getattr(self, "library", None) is None:
            rng = np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 1))
            self.library = Library.build(self.system, rng, self.library_grid, self.library_paths,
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
        rng = np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 1))
        if getattr(self, "library", None) is None:
            self.setup()
        if not self.nodes:
            root = Trajectory.create(system, start_fibre, start_base, np.zeros((0, 2)),
                                     np.zeros(0))
            self._add(root, -1)
        best = self._best(target)
        while not ptc() and best[1] > tolerance:
            self.iterations += 1
            towards_goal = rng.random() < self.goal_bias
            sample = target.fibre if towards_goal else self._sample(rng)
            node = self._nearest(sample)
            path = self._extend_correct(node, sample, target if towards_goal else None,
                                        tolerance, rng, ptc)
            if path is None or ptc():  # an extension cut short by ptc is not repeatable
                continue
            self._add(path, node)
            err = _goal_error(target, path)
            if err < best[1]:
                best = (len(self.nodes) - 1, err)
        index, err = best
        exact = err <= tolerance
        path = trajectory_to_path(self.getSpaceInformation(), self.nodes[index])
        pdef.addSolutionPath(path, not exact, 0.0 if exact else float(err), self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION if exact
                                else ob.PlannerStatus.APPROXIMATE_SOLUTION)

    # --- the algorithm --------------------------------------------------------------------
    def _add(self, trajectory, parent):
        self.nodes.append(trajectory)
        self.parents.append(parent)
        pos, head = pose_features(trajectory.final_fibre)
        pos, head = np.reshape(pos, (1, -1)), np.reshape(head, (1, -1))
        if len(self.nodes) == 1:
            self._positions, self._headings = pos, head
        else:
            self._positions = np.concatenate([self._positions, pos])
            self._headings = np.concatenate([self._headings, head])

    def _best(self, target):
        errs = [_goal_error(target, t) for t in self.nodes]
        i = int(np.argmin(errs))
        return i, errs[i]

    def _sample(self, rng):
        position = rng.uniform(*self.sampling_bounds)
        if self.system.group is SE2:
            return SE2(np.array([*position, rng.uniform(-np.pi, np.pi)]))
        q = rng.normal(size=4)
        return SE3.from_quaternion(q / np.linalg.norm(q), position)

    def _nearest(self, sample):
        pos, head = pose_features(sample)
        return int(np.argmin(feature_distance(self._positions, self._headings, pos, head)))

    def _extend(self, node, sample, end_goal):
        """Library path that, moved to the node by the group action, ends nearest the sample.

        A transition piece first drives the node's base to the path's initial base (and, for
        the goal, a last one to the goal's base); returns the extended path from the root.
        """
        path = self.nodes[node]
        lib = self.library
        g = lib.nearest_start(path.final_base)
        ctrl, dur = transition(self.system.limits, path.final_base, lib.starts[g])
        lead = Trajectory.create(self.system, path.final_fibre, path.final_base, ctrl[None],
                                 dur[None])
        anchor = lead.final_fibre
        ends = anchor.compose(lib.ends[g * lib.controls.shape[1]:(g + 1) * lib.controls.shape[1]])
        pos, head = pose_features(ends)
        spos, shead = pose_features(sample)
        choice = int(np.argmin(feature_distance(pos, head, spos, shead)))
        pieces = Trajectory.create(self.system, anchor, lib.starts[g], lib.controls[g, choice],
                                   lib.durations[g, choice])
        extended = path.then(lead).then(pieces)
        if end_goal is not None and end_goal.fixes_base:
            end_base = end_goal.base_from(pieces.final_base)
            ctrl, dur = transition(self.system.limits, pieces.final_base, end_base)
            extended = extended.then(Trajectory.create(self.system, pieces.final_fibre,
                                                       pieces.final_base, ctrl[None],
                                                       dur[None]))
        return Trajectory.create(self.system, extended.start_fibre, extended.start_base,
                                 extended.controls, extended.durations)

    def _extend_correct(self, node, sample, end_goal, tolerance, rng, stop=None):
        """Algorithm 5: extend, then SPC with obstacles towards the sample (the extended path
        is the original plan).  Returns a collision-free path from the root, or None."""
        extended = self._extend(node, sample, end_goal)
        new_part = extended.slice(self.nodes[node].n_pieces, extended.n_pieces)
        if self.scene is not None and not self.scene.trajectory_valid(new_part):
            return None
        self.corrections += 1
        options = CorrectionOptions(  # samples need not be reached: no restarts, no search
            SolverOptions(progress=self.progress, last_resort=False),
            ObstacleOptions(alpha=self.alpha, restarts=0), SearchOptions(share=0.0),
            seed=int(rng.integers(2**31)))
        towards = Goal(sample) if end_goal is None else Goal(end_goal.fibre, None,
                                                             end_goal.fixes_orientation)
        result = correct(extended, towards, tolerance, scene=self.scene, original=extended,
                         options=options, time_limit=self.correction_time,
                         max_iterations=self.correction_iterations, stop=stop)
        if result.success:
            self.exact_connections += 1
            return result.trajectory
        return result.closest if result.closest is not None else extended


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
