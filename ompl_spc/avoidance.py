"""Symmetry Path Correction with obstacles (paper section 5, Algorithm 2).

The current plan v (from the robot's state) is corrected towards the goal in parts: at
the first collision it is split into v1 and v2; v1 is corrected (Algorithm 1) towards an
intermediate goal pulled from the colliding state back towards the corresponding state
of the original, collision-free plan u (on the line exp(s log d) in G, note 2, at
s = alpha^n, the first such point that is free); then the algorithm goes on with v2.
A correction that collides again is corrected again; one whose end collides is extended
backwards by the part pushed last on the stack.

Plans carry, per piece, where it sits on the original plan (``ref_start``, ``ref_rate``:
original time at the piece's start and original seconds per second), because times
differ once pieces are stretched; the base-space path is the same curve throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spc import Budget, GoalError, SPCOptions, stretch_towards
from .trajectory import Trajectory

MAX_PULLS = 12  # alpha^12 = 2.4e-4: closer than that to the original counts as on it
MAX_STEPS = 60  # bound on the iterations of Algorithm 2's loop


@dataclass(frozen=True)
class Plan:
    """A trajectory with, per piece, its place on the original plan."""

    trajectory: Trajectory
    ref_start: np.ndarray  # original-plan time at each piece's start
    ref_rate: np.ndarray  # original-plan seconds per second of this plan (1 / stretch)

    @classmethod
    def matching(cls, trajectory: Trajectory, original: Trajectory) -> Plan:
        """Place ``trajectory``'s pieces on ``original``: piece by piece when the controls are
        stretched copies of each other, otherwise by arc length along the base path."""
        starts = np.concatenate([[0.0], np.cumsum(original.durations)[:-1]])
        if trajectory.n_pieces == original.n_pieces:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(trajectory.durations > 0,
                                 original.durations / trajectory.durations, 1.0)
            if np.allclose(trajectory.controls, original.controls * ratio[:, None], atol=1e-9):
                return cls(trajectory, starts, ratio)
        s_orig = _arclength(original)
        s_plan = _arclength(trajectory)
        knots_time = np.concatenate([[0.0], np.cumsum(original.durations)])
        ref = np.interp(s_plan[:-1], s_orig, knots_time)
        return cls(trajectory, ref, np.ones(trajectory.n_pieces))

    @property
    def n_pieces(self):
        return self.trajectory.n_pieces

    def reference_time(self, t: float) -> float:
        """Original-plan time of time ``t`` on this plan."""
        ends = np.cumsum(self.trajectory.durations)
        i = int(min(np.searchsorted(ends, t, side="left"), self.n_pieces - 1))
        offset = t - (ends[i] - self.trajectory.durations[i])
        return float(self.ref_start[i] + offset * self.ref_rate[i])

    def split(self, t: float):
        """(head up to time t, tail after it); a piece is cut where t falls inside it."""
        traj = self.trajectory
        ends = np.cumsum(traj.durations)
        i = int(np.searchsorted(ends, t, side="left"))
        if i >= traj.n_pieces:
            return self, None
        begin = ends[i] - traj.durations[i]
        ref_start, ref_rate = self.ref_start, self.ref_rate
        if 1e-9 < t - begin < traj.durations[i] - 1e-9:
            traj = traj.split(i, t - begin)
            ref_start = np.insert(ref_start, i + 1, ref_start[i] + (t - begin) * ref_rate[i])
            ref_rate = np.insert(ref_rate, i, ref_rate[i])
            cut = i + 1
        else:
            cut = i + 1 if t - begin >= traj.durations[i] - 1e-9 else i
        if cut == 0:
            return None, Plan(traj, ref_start, ref_rate)
        head = Plan(traj.slice(0, cut), ref_start[:cut], ref_rate[:cut])
        if cut >= traj.n_pieces:
            return head, None
        tail = Plan(traj.slice(cut, traj.n_pieces), ref_start[cut:], ref_rate[cut:])
        return head, tail

    def then(self, other: Plan | None) -> Plan:
        if other is None:
            return self
        return Plan(self.trajectory.then(other.trajectory),
                    np.concatenate([self.ref_start, other.ref_start]),
                    np.concatenate([self.ref_rate, other.ref_rate]))

    def starting_at(self, fibre) -> Plan:
        return Plan(self.trajectory.with_start(fibre), self.ref_start, self.ref_rate)

    def corrected(self, goal, tolerance, options, rng, budget, final) -> Plan:
        """Algorithm 1 on this plan towards ``goal`` (best effort, unverified).

        Towards an intermediate goal (not ``final``) the position counts most and the
        cheaper solvers suffice: the point is to pull the path off the obstacle.
        """
        refined, owner = self.trajectory.refined(options.max_segment)
        offsets = _offsets_in_source(refined, owner) * self.ref_rate[owner]
        state = stretch_towards(refined, goal, tolerance, options, rng, budget,
                                thorough=final, position_only=not final)
        return Plan(state.trajectory, self.ref_start[owner] + offsets,
                    self.ref_rate[owner] / state.factors).merged()

    def merged(self) -> Plan:
        """Neighbouring pieces that continue each other (same control, same place) joined."""
        traj = self.trajectory
        if traj.n_pieces < 2:
            return self
        ends = self.ref_start[:-1] + traj.durations[:-1] * self.ref_rate[:-1]
        joins = (np.all(traj.controls[1:] == traj.controls[:-1], axis=1)
                 & np.isclose(ends, self.ref_start[1:], rtol=0, atol=1e-12))
        owner = np.concatenate([[0], np.cumsum(~joins)])
        merged, first = traj.merged(owner)
        return Plan(merged, self.ref_start[first], self.ref_rate[first])


def _arclength(trajectory: Trajectory):
    steps = np.linalg.norm(np.diff(trajectory.base_knots, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _offsets_in_source(refined: Trajectory, owner):
    """Time of each refined piece's start inside its source piece."""
    start = np.concatenate([[0.0], np.cumsum(refined.durations)[:-1]])
    first = np.concatenate([[True], owner[1:] != owner[:-1]])
    group_start = np.maximum.accumulate(np.where(first, start, -np.inf))
    return start - group_start


def intermediate_goals(scene, original: Trajectory, colliding, reference_time, alpha):
    """Free points on the line in G from the original plan's state at ``reference_time`` to
    the colliding state (paper note 2): first the paper's s(alpha^n) with the smallest free
    n >= 1, then a weaker and a stronger pull to retry with when that one fails."""
    group = original.group
    anchor, _ = original.state_at(reference_time)
    gap = anchor.inverse().compose(colliding).log()

    def point(s):
        return anchor.compose(group.exp(gap * s))

    first = next((alpha**n for n in range(1, MAX_PULLS + 1)
                  if bool(np.all(scene.valid(point(alpha**n))))), 0.0)
    goals = []
    for s in (first, min(1.0, first / np.sqrt(alpha)), first * alpha):
        candidate = point(s)
        if (s < 1.0 and bool(np.all(scene.valid(candidate)))
                and all(s != t for t, _ in goals)):
            goals.append((s, candidate))
    return [g for _, g in goals]


def correct_with_obstacles(trajectory: Trajectory, goal, tolerance, options: SPCOptions, rng,
                           budget: Budget, scene, original: Trajectory):
    """Algorithm 2, repeated while a round cuts the distance to the goal by ``progress``.

    Returns (output trajectory, rounds, message); the caller checks that the start is free
    and verifies the output.
    """
    error = GoalError(trajectory.group, goal)
    start = Plan.matching(trajectory, original)
    best, best_dist, rounds, message = None, np.inf, 0, ""
    plan, restarts = start, 0
    while rounds < options.max_passes and not budget.exhausted():
        result, message = _algorithm2(plan, goal, tolerance, options, rng, budget, scene,
                                      original)
        if result is None:
            if best is not None or restarts >= options.restarts:
                break
            plan, restarts = start, restarts + 1  # the next run draws other selections
            continue
        rounds += 1
        r = error.residual(result.trajectory.final_fibre.matrix())
        dist = float(np.linalg.norm(r))
        improved = dist < best_dist * (1.0 - options.progress)
        if dist < best_dist:
            best, best_dist = result, dist
        pos, ori = error.errors(r)
        if (pos <= tolerance and ori <= tolerance) or not improved:
            break
        plan = result
    if best is None:
        return trajectory, rounds, message or "no collision-free correction found"
    return best.trajectory, rounds, message


def _algorithm2(plan: Plan, goal, tolerance, options, rng, budget, scene, original):
    """One run of Algorithm 2 from ``plan``'s start; (collision-free plan, "") or (None, why)."""
    stack = []
    for _ in range(MAX_STEPS):
        if budget.exhausted():
            return None, "work or time budget exhausted"
        hit = scene.first_collision(plan.trajectory)
        if hit is None:
            head, tail = plan, None
        else:
            head, tail = plan.split(hit)
            if head is None:
                return None, "the robot is in collision at its current state"
            colliding = head.trajectory.final_fibre
            targets = intermediate_goals(scene, original, colliding,
                                         head.reference_time(head.trajectory.duration),
                                         options.alpha)
            if not targets:
                return None, "no free intermediate goal between the path and the original"
        if tail is None:
            targets = [goal]
        fixed = None
        for target in targets:  # the paper's goal first; others only when its end collides
            fixed = head.corrected(target, tolerance, options, rng, budget, final=tail is None)
            fixed_hit = scene.first_collision(fixed.trajectory)
            if fixed_hit is None or bool(np.all(scene.valid(fixed.trajectory.final_fibre))):
                break
        if fixed_hit is None:
            stack.append(fixed)
            if tail is None:
                break
            plan = tail.starting_at(fixed.trajectory.final_fibre)
        elif bool(np.all(scene.valid(fixed.trajectory.final_fibre))):
            plan = fixed.then(tail)  # the correction made a new collision: correct again
        elif stack:
            plan = stack.pop().then(fixed).then(tail)  # extend backwards and retry
        else:
            return None, "too close to an obstacle to correct (its end collides)"
    else:
        return None, f"no collision-free correction in {MAX_STEPS} steps"
    out = stack[0]
    for part in stack[1:]:
        out = out.then(part)
    return out, ""
