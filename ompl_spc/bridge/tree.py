"""The tree of RRT-Correct (both planners, both directions): each node's path, its parent,
and arrays for nearest queries (grown by doubling): the position and orientation features
of the node's state, its direction of travel and its failed extensions.

A forward node's state is where its path from the root ends; a backward node's (the tree of
``RRTCorrectBi`` grown from the goal) where its path to the goal starts, and the direction
it is reached from is the reverse of its direction of travel.
"""

from __future__ import annotations

import numpy as np

from ..core.goal import Goal

ORIENTATION_WEIGHT = 0.5  # metres per unit of chordal orientation distance
HEADING_WEIGHT = 1.0  # metres added to a node's distance to a sample behind it
FAILURE_PENALTY = 0.5  # metres added to a node's distances per failed extension from it


class Tree:
    """Nodes (``paths``, ``parents``; -1 for a root) and their features (see the module)."""

    def __init__(self, backward=False):
        self.backward = backward
        self.paths, self.parents = [], []
        self._arrays = None

    def __len__(self):
        return len(self.paths)

    def add(self, path, parent, system):
        """Adds ``path`` (from the root, or to the goal for a backward tree) as a node."""
        self.paths.append(path)
        self.parents.append(parent)
        if self.backward:
            fibre, base = path.start_fibre, path.start_base
            control = path.controls[0] if path.n_pieces else None
        else:
            fibre, base = path.final_fibre, path.final_base
            control = path.controls[-1] if path.n_pieces else None
        position, orientation = fibre.features()
        values = (np.ravel(position), np.ravel(orientation),
                  direction_of_travel(system, fibre, base, control), 0.0)
        n = len(self.paths)
        if self._arrays is None or n > len(self._arrays[0]):
            grown = [np.zeros((max(64, 2 * n),) + np.shape(v)) for v in values]
            if self._arrays is not None:
                for new, old in zip(grown, self._arrays):
                    new[:n - 1] = old[:n - 1]
            self._arrays = grown
        for array, value in zip(self._arrays, values):
            array[n - 1] = value

    @property
    def positions(self):
        return self._arrays[0][:len(self)]

    @property
    def orientations(self):
        return self._arrays[1][:len(self)]

    @property
    def headings(self):
        return self._arrays[2][:len(self)]

    @property
    def failures(self):
        """Failed extensions per node (a view: ``tree.failures[i] += 1`` counts one)."""
        return self._arrays[3][:len(self)]

    def nearest(self, towards: Goal) -> int:
        """The node nearest a sample (``nearest_node``); a backward tree's nodes are reached
        against their direction of travel."""
        headings = -self.headings if self.backward else self.headings
        return nearest_node(self.positions, self.orientations, headings, self.failures,
                            towards)

    def near_goal(self, target: Goal, count, rng) -> int:
        """One of the ``count`` nodes nearest ``target`` by pose (failed extensions count
        against a node), at random."""
        distance = pose_distance(self.positions, self.orientations, target)
        distance = distance + FAILURE_PENALTY * self.failures
        k = min(count, len(self))
        return int(rng.choice(np.argpartition(distance, k - 1)[:k]))


def nearest_node(positions, orientations, headings, failures, towards: Goal) -> int:
    """Index of the node nearest a sample: by pose, or for a position sample by position
    plus ``HEADING_WEIGHT`` (1 - cos) / 2 of the angle between the node's direction of
    travel and the sample's direction (a car or needle reaches what is ahead of it), plus
    ``FAILURE_PENALTY`` per failed extension."""
    if towards.fixes_orientation:
        distance = pose_distance(positions, orientations, towards)
    else:
        offset = towards.position - positions
        length = np.linalg.norm(offset, axis=1)
        ahead = np.einsum("ij,ij->i", headings, offset) / np.maximum(length, 1e-9)
        distance = length + HEADING_WEIGHT * 0.5 * (1.0 - ahead)
    return int(np.argmin(distance + FAILURE_PENALTY * failures))


def pose_distance(positions, orientations, goal: Goal):
    """Distance of poses to a goal: position error plus ``ORIENTATION_WEIGHT`` times the
    chordal orientation error when the goal fixes the orientation (the group's
    ``features``: their Euclidean distance is the chordal distance of the poses)."""
    position, orientation = goal.fibre.features()
    out = np.linalg.norm(positions - position, axis=-1)
    if goal.fixes_orientation:
        out = out + ORIENTATION_WEIGHT * np.linalg.norm(orientations - orientation, axis=-1)
    return out


def direction_of_travel(system, fibre, base, control=None, still=0.05):
    """Unit vector of the robot's motion in the world (its body origin's velocity), zero
    when it stands (speed below ``still``).  The general form's twist needs the control:
    ``control`` (the piece the robot is in), zero when there is none."""
    if system.general:
        if control is None:
            return np.zeros(system.group.position_dim)
        twist = system.twist(base, control)
    else:
        twist = system.twist(base)
    velocity = np.real(np.ravel(fibre.world_velocity(twist)))
    speed = np.linalg.norm(velocity)
    return velocity / speed if speed >= still else np.zeros_like(velocity)
