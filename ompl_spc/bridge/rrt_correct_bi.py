"""RRT-Correct in two trees (the paper's named next step, "growing multiple trees (e.g.
Bi-RRT)"): a forward tree from the start, grown as ``RRTCorrect`` grows it, and a
backward tree from the goal, joined exactly by SPC with obstacles.

A node of the backward tree stores its path *to* the goal, forward in time.  A backward
piece is a forward piece run from its end: the dynamics are a group action, so a path
whose controls move the fibre by T (from the identity) and that must end at (g1, z1)
starts at g0 = g1 T^-1, z0 = z1 - sum u d.  A backward extension takes, from a library of
paths that end at a grid of base values (``BackwardLibrary``), the path whose start so
placed is nearest the sample, with a transition piece from the library's end base to the
node's; the new node reaches the goal by construction, so it needs no correction.

A connection takes a forward node and a backward node: the forward path is extended
towards the backward node's state (a last transition piece makes the base equal) and
corrected by SPC with obstacles to end at that state, fibre and base, within a tolerance
tight enough for what follows; then the backward node's path is appended and the joined
path, integrated afresh from the start, must reach the goal at the tolerance and be
collision free before it is reported.  Each node carries its whole path, so a join costs
one correction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from ompl import base as ob

from ..core import checks
from ..core.base_control import transition
from ..core.goal import Goal
from ..core.trajectory import Trajectory
from ..correction.budget import DEFAULT_ITERATIONS
from .rrt_correct import (
    BACKWARD_STREAM,
    EXTENSION_TRIES,
    TREE_STREAM,
    RRTCorrect,
    _goal_of,
    _joined,
    base_stays_within,
    library_starts,
    path_transforms,
)
from .spaces import state_to_fibre_base, trajectory_to_path
from .tree import FAILURE_PENALTY, HEADING_WEIGHT, ORIENTATION_WEIGHT, Tree, pose_distance

CONNECT_SHARE = 0.5  # of the goal tolerance left for the error a join carries to the goal
GOAL_ROOTS = 4  # backward roots sampled in a goal region that is not one state
ROOT_DRAWS = 100  # draws for those roots before giving up on a free one
SAMPLER = "bridge"  # the default sampler, measured (README, Benchmarks: narrow passages)


class Pair(NamedTuple):
    """A forward and a backward node that may be connected, and their distance."""

    distance: float
    nodes: tuple  # (forward node, backward node)


@dataclass(frozen=True)
class BackwardLibrary:
    """Paths that end at a grid of base values (``anchors``): the backward tree's Extend
    primitives.  ``transforms`` (a batch of G * M) move the fibre from a path's start to
    its end; ``start_base`` (G, M, m) is where each path's base starts."""

    anchors: np.ndarray  # (G, m)
    controls: np.ndarray  # (G, M, K, m)
    durations: np.ndarray  # (G, M, K)
    transforms: object
    start_base: np.ndarray  # (G, M, m)

    @classmethod
    def build(cls, system, rng, grid=5, paths=24, pieces=2, duration=1.0):
        """Random controls run backwards from every anchor (the base kept inside its
        limits: the reachable rate clipped), like ``Library.build`` forwards."""
        m = system.m
        low_z, high_z = system.limits.base_bounds()
        low_u, high_u = system.limits.control_bounds()
        anchors = library_starts(system, grid)
        g = anchors.shape[0]
        controls = rng.uniform(low_u, high_u, (g, paths, pieces, m))
        durations = np.full((g, paths, pieces), duration)
        z = np.broadcast_to(anchors[:, None], (g, paths, m)).copy()
        for k in reversed(range(pieces)):
            earlier = np.clip(z - controls[:, :, k] * duration, low_z, high_z)
            controls[:, :, k] = (z - earlier) / duration
            z = earlier
        return cls(anchors, controls, durations,
                   path_transforms(system, z, controls, durations), z)

    def nearest_anchor(self, base):
        return int(np.argmin(np.sum((self.anchors - base) ** 2, axis=1)))


class RRTCorrectBi(RRTCorrect):
    """RRT-Correct with a forward and a backward tree (see the module).

    Each iteration either tries a connection (probability ``goal_bias``) or grows one tree
    (the backward one with probability ``backward_share``) towards a sample, and then
    tries to connect the new node at once when a node of the other tree is within
    ``connect_distance`` (m, pose distance).  The forward tree
    grows as ``RRTCorrect``'s (ExtendCorrect towards the sample); the backward tree from
    the goal state (for a point goal or a free base, ``GOAL_ROOTS`` states of the goal
    region drawn as its sampler draws them), by uncorrected library paths.  Every new node
    adds its ``connect_candidates`` (3) nearest nodes of the other tree as candidate pairs;
    a connection attempt takes one of the ``goal_candidates`` nearest untried pairs (failed
    extensions count against a node), at random.  A pair with a backward root is a goal
    attempt of ``RRTCorrect``.  A connection that fails adds nothing (its pair is not tried
    again, and the failure counts against both nodes).

    Options: those of ``RRTCorrect`` (but ``sampler`` "bridge" by default) and ``step``
    (3.0: a position sample farther from the nearest node is moved to this distance of it,
    as RRT steps), ``connect_distance`` (2.0), ``connect_candidates`` (3),
    ``backward_share`` (0.8: the growths that grow the backward tree, whose growth costs
    no correction).  Statistics besides ``RRTCorrect``'s (whose ``nodes`` and ``parents``
    are the forward tree's; ``corrections`` counts connections too): ``backward_nodes``
    (each node's path to the goal), ``backward_parents``, ``connections`` (attempts),
    ``joins`` (joined paths verified exact: 1 after a solve without an objective) and
    ``rejected_joins`` (joined paths that failed that check).

    With an optimisation objective on the problem definition the search goes on after the
    first joined path, both trees growing, until the termination condition or
    ``max_iterations`` (``Anytime``, as in ``RRTCorrect``): every joined path, and now and
    then the best so far, is simplified (``simplify_iterations`` of work), and the cheapest
    exact path is returned, with ``first_exact`` and ``improvements``.
    """

    simplify_iterations = DEFAULT_ITERATIONS  # one simplification of a long joined path

    OPTIONS = RRTCorrect.OPTIONS + ("step", "connect_distance", "connect_candidates",
                                    "backward_share")

    def __init__(self, si, step=3.0, connect_distance=2.0, connect_candidates=3,
                 backward_share=0.8, sampler=SAMPLER, name="RRTCorrectBi", **options):
        checks.positive(step, "RRTCorrectBi.step")
        checks.positive(connect_distance, "RRTCorrectBi.connect_distance")
        checks.integer(connect_candidates, "RRTCorrectBi.connect_candidates", low=1)
        checks.fraction(backward_share, "RRTCorrectBi.backward_share")
        super().__init__(si, sampler=sampler, name=name, **options)
        self.step = step
        self.connect_distance = connect_distance
        self.connect_candidates = connect_candidates
        self.backward_share = backward_share
        self.backward_library = None

    def clear(self):
        super().clear()
        self._backward = Tree(backward=True)
        self._pairs = {}  # (forward node, backward node) -> distance, untried pairs
        self.connections = 0
        self.joins = 0
        self.rejected_joins = 0

    def statistics(self) -> dict:
        """``RRTCorrect.statistics`` and the backward tree's and the connections' counters."""
        return {**super().statistics(), "backward_nodes": len(self._backward),
                "connections": self.connections, "joins": self.joins,
                "rejected_joins": self.rejected_joins}

    @property
    def backward_nodes(self):
        return self._backward.paths

    @property
    def backward_parents(self):
        return self._backward.parents

    def setup(self):
        """Builds both Extend libraries once."""
        super().setup()
        if self.backward_library is None:
            self.backward_library = self._build_library(BACKWARD_STREAM, BackwardLibrary)

    def solve(self, ptc):
        system = self.system
        pdef = self.getProblemDefinition()
        start_state = self.getPlannerInputStates().nextStart()
        if start_state is None:
            return ob.PlannerStatus(ob.PlannerStatus.INVALID_START)
        start_fibre, start_base = state_to_fibre_base(system, start_state)
        target = _goal_of(system, pdef.getGoal(), self.getSpaceInformation())
        tolerance = self.goal_tolerance if self.goal_tolerance is not None else \
            pdef.getGoal().getThreshold()
        rng = self._generator(TREE_STREAM)
        if self.backward_library is None:
            self.setup()
        if not self.nodes:
            self._add_forward(Trajectory.create(system, start_fibre, start_base,
                                                np.zeros((0, system.k)), np.zeros(0)), -1)
        if not len(self._backward):
            for fibre, base in self._roots(target, rng):
                self._add_backward(Trajectory.create(system, fibre, base, np.zeros((0, system.k)),
                                                     np.zeros(0)), -1)
        anytime = self._anytime(pdef, target, tolerance)
        solution = None
        last = None if self.max_iterations is None else self.iterations + self.max_iterations
        while ((solution is None or anytime is not None) and not ptc() and len(self._backward)
               and (last is None or self.iterations < last)):
            self.iterations += 1
            if self._pairs and rng.random() < self.goal_bias:
                pair = self._pick_pair(rng)
            else:
                pair = self._grow(rng.random() >= self.backward_share, tolerance, rng, ptc)
            joined = None
            if pair is not None and not ptc():
                joined = self._connect(*pair, target, tolerance, rng, ptc)
                solution = joined if solution is None else solution
            if anytime is not None and solution is not None:  # both trees grow on
                anytime.step(joined, ptc)
        if solution is None:
            best, error = self._best(target)
            path = trajectory_to_path(self.getSpaceInformation(), self.nodes[best])
            pdef.addSolutionPath(path, True, float(error), self.getName())
            return ob.PlannerStatus(ob.PlannerStatus.APPROXIMATE_SOLUTION)
        if anytime is not None:  # an objective: the cheapest joined or simplified path
            anytime.finish()
            return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)
        pdef.addSolutionPath(trajectory_to_path(self.getSpaceInformation(), solution), False,
                             0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    # --- the trees ----------------------------------------------------------------------
    def _roots(self, target: Goal, rng):
        """The backward tree's roots: the goal state, or states of the goal region (a random
        orientation at a point goal, random free base components) that are free."""
        whole = ((target.fixes_orientation or not target.group.rotation_dim)
                 and target.fixes_base and not np.any(np.isnan(target.base)))
        if whole:
            return [(target.fibre, target.base)]
        roots = []
        limits = self.system.limits.base_bounds()
        for _ in range(ROOT_DRAWS):
            fibre = target.fibre
            if not target.fixes_orientation:
                fibre = target.group.random(rng, target.position, target.position)
            base = target.base_from(rng.uniform(*limits))
            if self.scene is None or self.scene.valid(fibre):
                roots.append((fibre, base))
            if len(roots) == GOAL_ROOTS:
                break
        return roots

    def _add_forward(self, path, parent):
        """Adds a node and its candidate pairs; returns the nearest (distance, pair)."""
        self._add(path, parent)
        return self._new_pairs(len(self.nodes) - 1, None)

    def _add_backward(self, path, parent):
        self._backward.add(path, parent, self.system)
        return self._new_pairs(None, len(self._backward) - 1)

    def _grow(self, forward, tolerance, rng, ptc):
        """One tree grown towards a sample; the new node's nearest pair when it is within
        ``connect_distance``, else None."""
        towards = self._sample(rng)
        if forward:
            node = self._nearest(towards)
            towards = self._within_step(towards, self.tree.positions[node], rng)
            path = self._extend_correct(node, towards, None, tolerance, rng, ptc)
            if path is None:
                self.tree.failures[node] += 1
                return None
            if ptc():  # an extension cut short by ptc is not repeatable
                return None
            nearest = self._add_forward(path, node)
        else:
            tree = self._backward
            node = tree.nearest(towards)
            towards = self._within_step(towards, tree.positions[node], rng)
            path = self._extend_backward(node, towards)
            if path is None:
                tree.failures[node] += 1
                return None
            nearest = self._add_backward(path, node)
        if nearest is None or nearest.distance > self.connect_distance:
            return None
        self._pairs.pop(nearest.nodes, None)
        return nearest.nodes

    def _within_step(self, towards: Goal, position, rng) -> Goal:
        """A position sample moved to within ``step`` m of a node's ``position`` (on the
        line to it), as RRT steps; other samples as they are."""
        offset = towards.position - position
        length = np.linalg.norm(offset)
        if towards.fixes_orientation or length <= self.step:
            return towards
        moved = position + offset * (self.step / length)
        return Goal(self.system.group.random(rng, moved, moved), None, orientation=False)

    def _extend_backward(self, node, towards: Goal):
        """A path to the goal from a new state near ``towards``: a library path that ends at
        the anchor nearest the node's base, a transition piece to that base, then the node's
        path, placed so that it ends at the node's state.  The library paths are tried
        nearest first (their starts to ``towards``) until one is free (``EXTENSION_TRIES``
        in all); None when all collide.  A system of the general form runs its library
        backwards from the node's start base (``_extend_backward_general``)."""
        if self.system.general:
            return self._extend_backward_general(node, towards)
        system, lib = self.system, self.backward_library
        after = self._backward.paths[node]
        a = lib.nearest_anchor(after.start_base)
        ctrl, dur = transition(system.limits, lib.anchors[a], after.start_base)
        tail = Trajectory.create(system, system.group.identity(), lib.anchors[a], ctrl[None],
                                 dur[None])
        count = lib.controls.shape[1]
        before = after.start_fibre.compose(tail.final_fibre.inverse())
        starts = before.compose(lib.transforms[a * count:(a + 1) * count].inverse())
        ranked = np.argsort(pose_distance(*starts.features(), towards))
        for choice in ranked[:EXTENSION_TRIES]:
            new = Trajectory.create(system, starts[choice], lib.start_base[a, choice],
                                    np.concatenate([lib.controls[a, choice], ctrl[None]]),
                                    np.concatenate([lib.durations[a, choice], dur[None]]))
            if self.scene is None or self.scene.trajectory_valid(new):
                return _joined(new, after)
        return None

    def _extend_backward_general(self, node, towards: Goal):
        """``_extend_backward`` for the general form: each library path is run backwards in
        time from the node's start base (its start base z0), forwards from z0 for its
        transform T, and placed to start at g T^-1 (g the node's start fibre); tried
        nearest first, those whose base leaves the limits skipped."""
        system, lib = self.system, self.backward_library
        after = self._backward.paths[node]
        start_base, within = lib.backward_from(system, after.start_base)
        transforms, _, forward_within = lib.from_base(system, start_base)
        within &= forward_within
        starts = after.start_fibre.compose(transforms.inverse())
        distance = pose_distance(*starts.features(), towards)
        ranked = np.argsort(np.where(within, distance, np.inf))
        for choice in ranked[:EXTENSION_TRIES]:
            if not within[choice]:
                break
            new = Trajectory.create(system, starts[choice], start_base[choice],
                                    lib.controls[choice], lib.durations[choice])
            if not base_stays_within(new):
                continue
            if self.scene is None or self.scene.trajectory_valid(new):
                return _joined(new, after)
        return None

    # --- connections --------------------------------------------------------------------
    def _new_pairs(self, forward, backward):
        """Candidate pairs of a new node (``forward`` or ``backward`` index, the other None):
        of its 3 ``connect_candidates`` nearest nodes in the other tree, the
        ``connect_candidates`` nearest whose straight line no obstacle blocks.  Returns the
        nearest ``Pair``, None when there is none."""
        tree = self._backward
        if not len(tree) or not self.nodes:
            return None
        n = len(self.nodes)
        if forward is not None:
            position, orientation = (np.ravel(f) for f in
                                     self.nodes[forward].final_fibre.features())
            others, other_positions = [(forward, b) for b in range(len(tree))], tree.positions
            offset = other_positions - position
            chord = np.linalg.norm(tree.orientations - orientation, axis=1)
            distance = _pair_distance(offset, chord, self.tree.headings[forward][None])
        else:
            position, orientation = (np.ravel(f) for f in
                                     tree.paths[backward].start_fibre.features())
            others, other_positions = [(f, backward) for f in range(n)], self.tree.positions
            offset = position - other_positions
            chord = np.linalg.norm(self.tree.orientations - orientation, axis=1)
            distance = _pair_distance(offset, chord, self.tree.headings)
        k = min(3 * self.connect_candidates, len(distance))
        near = np.argpartition(distance, k - 1)[:k]
        near = [i for i in near[np.argsort(distance[near], kind="stable")]
                if self._in_sight(position, other_positions[i])][:self.connect_candidates]
        for i in near:
            self._pairs[others[i]] = float(distance[i])
        return Pair(float(distance[near[0]]), others[near[0]]) if near else None

    def _in_sight(self, a, b) -> bool:
        """True when no obstacle touches the straight line between positions ``a`` and
        ``b`` (``Scene.segment_free``), or there is no scene."""
        return self.scene is None or not len(a) or self.scene.segment_free(a, b)

    def _pick_pair(self, rng):
        """One of the ``goal_candidates`` nearest untried pairs, at random (failed
        extensions of either node count against it); removed from the candidates."""
        pairs = list(self._pairs)
        forward, backward = (np.array(side) for side in zip(*pairs))
        score = np.array([self._pairs[p] for p in pairs]) + FAILURE_PENALTY * (
            self.tree.failures[forward] + self._backward.failures[backward])
        k = min(self.goal_candidates, len(pairs))
        pair = pairs[int(rng.choice(np.argpartition(score, k - 1)[:k]))]
        del self._pairs[pair]
        return pair

    def _connect(self, forward, backward, target: Goal, tolerance, rng, ptc):
        """The joined path from the start to the goal through the pair, verified, or None.
        A backward root is the goal itself (an ``RRTCorrect`` goal attempt)."""
        self.connections += 1
        tree = self._backward
        after = tree.paths[backward]
        if tree.parents[backward] < 0:
            towards, end_goal, reach = Goal(target.fibre, None, target.fixes_orientation), \
                target, tolerance
        else:
            towards = Goal(after.start_fibre, None)
            end_goal = Goal(after.start_fibre, after.start_base)
            lever = np.linalg.norm(np.ravel(after.final_fibre.features()[0])
                                   - np.ravel(after.start_fibre.features()[0]))
            reach = CONNECT_SHARE * tolerance / (1.0 + lever)
        path = self._extend_correct(forward, towards, end_goal, reach, rng, ptc)
        if (path is None or ptc()
                or end_goal.errors(path.final_fibre, path.final_base).worst > reach):
            self.tree.failures[forward] += 1
            tree.failures[backward] += 1
            return None
        joined = _joined(path, after) if after.n_pieces else path
        if self._verified(joined, target, tolerance):
            self.joins += 1
            return joined
        self.rejected_joins += 1
        return None

    def _verified(self, path, target: Goal, tolerance) -> bool:
        """The path integrated afresh from the start reaches the goal at ``tolerance`` and
        is collision free (and inside the bounds)."""
        fresh = path.reintegrated()
        if not target.errors(fresh.final_fibre, fresh.final_base).within(tolerance):
            return False
        return self.scene is None or self.scene.trajectory_valid(fresh)


def _pair_distance(offset, chord, heading):
    """Distance of connection pairs: position distance plus ``ORIENTATION_WEIGHT`` times
    the chordal orientation distance, plus ``HEADING_WEIGHT`` (1 - cos) / 2 of the angle
    between the forward node's direction of travel and the way to the backward node."""
    length = np.linalg.norm(offset, axis=1)
    ahead = np.einsum("ij,ij->i", np.broadcast_to(heading, offset.shape), offset) / \
        np.maximum(length, 1e-9)
    return length + ORIENTATION_WEIGHT * chord + HEADING_WEIGHT * 0.5 * (1.0 - ahead)
