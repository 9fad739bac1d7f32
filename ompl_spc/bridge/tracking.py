"""SPC as a feedback controller (paper section 7, Fig. 11): closed-loop tracking.

The base (v, omega) follows the plan closed loop (``BaseTracker``); the pose follows open
loop.  A system of the general form (SPEC section 6: the unicycle, the kinematic car, a
trailer) is driven by the plan's own controls (they are not the base's rates, so there is
no ramp of the base to follow), and SPC's corrections are its whole feedback.

Every ``period`` the rest of the plan is corrected from the measured pose by SPC with
obstacles, with the original plan kept as the reference path of Algorithm 2 (its pieces
followed exactly across corrections: ``CorrectionResult.sources``), so errors do not add
up and obstacles stay avoided; corrected paths keep ``clearance`` from obstacles for the
drift between cycles. Corrections integrate the model the tracker estimates online from
the measured motion (``core.estimation``: the curvature a needle really has, a car's
slip), so they do not bend the same wrong way cycle after cycle. A correction that fails
towards the goal's pose is tried towards its position alone (``position_horizon``); one
that fails leaves the plan as it is until the next period; ``replan_after`` failures in
a row replan from the measured state, and so does one failure when the plan, from where
the robot is, collides. A replan respects what was left of the plan: first SPC with
obstacles on the rest of the reference from the measured pose, with more work than a
cycle; then RRT-Correct, its tree bounded to paths no longer than ``REPLAN_GROWTH``
times the rest (plus ``REPLAN_SLACK``).

``Tracker`` is the controller alone, for a robot or simulator of one's own: measurements
in, controls out.  ``track`` closes the loop with ``core.simulation``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..core import checks
from ..core.base_control import BaseTracker
from ..core.errors import InputError
from ..core.estimation import EstimatorSettings, ModelEstimate, ModelEstimator
from ..core.goal import Goal, GoalErrors
from ..core.lie import stack
from ..core.simulation import Disturbance, Simulation
from ..core.trajectory import Trajectory
from ..correction import CorrectionOptions, SearchOptions, Status, correct
from .planners import plan as plan_with
from .problem import Problem

REPLAN_HORIZON = 2.0  # s: closer to the plan's end than this, failures only wait
OBSTRUCTED = (Status.BLOCKED, Status.START_IN_COLLISION)  # retried without the clearance
MODEST_GROWTH, MODEST_SLACK = 2.0, (1.0, 10)  # a correction at most doubles the rest (+ s, pieces)
REPLAN_ITERATIONS = 100  # RRT-Correct tree iterations of a replan: its successful replans
# took 3-56 (benchmarks/tracking.py problems), about what 2 s gave it on an idle machine
PLAN_ITERATIONS = 1000  # of an initial plan from scratch (first exact paths took 3-500)
REPLAN_GROWTH, REPLAN_SLACK = 2.0, 3.0  # a replan lasts at most 2x the rest of the plan + 3 s
REPLAN_WORK = 4  # a replan's correction of the reference: this many cycles' iterations
BLOCKED_WORK = 4  # a replan of a plan that would collide: this many replans' tree iterations
# (among spheres tangent to 20-40-piece needle plans, 100 iterations failed for seconds
# on end while the needle drove on into a sphere: benchmarks/tracking.py --harder)


@dataclass(frozen=True)
class TrackingOptions:
    """Budgets are counted work (solver iterations of a correction, tree iterations of a
    replan), so that a run repeats exactly for a seed on any machine; the times are
    safety nets far above that work."""

    period: float = 0.5  # s between corrections
    replan_after: int = 3  # failed corrections in a row before replanning
    replan_iterations: int = REPLAN_ITERATIONS  # RRT-Correct tree iterations of a replan
    replan_time: float = 60.0  # s, a replan's safety net
    correction_time: float = 10.0  # s, one correction's safety net
    correction_iterations: int | None = None  # solver iterations one correction may spend;
    # None: ``planar_iterations`` for groups of dimension <= 3, else ``spatial_iterations``
    planar_iterations: int = 150  # the car, the segway
    spatial_iterations: int = 60  # the needle: its final errors were no better with more
    # (benchmarks/tracking.py) while its cycles took three times as long
    escalation: int = 5  # after n failed cycles in a row a cycle may spend (1 + n) times
    # the iterations, up to this many times (among obstacles close beside a needle plan the
    # last corrections need more work: benchmarks/tracking.py --harder)
    open_loop: bool = False  # execute the plan without corrections
    gains: tuple = (2.0, 0.5)  # the base loop's (kp, ki)
    margin: float = 0.25  # corrections aim within this fraction of the problem's tolerance
    clearance: float = 0.1  # m corrected paths keep from obstacles, for what comes between
    position_fallback: bool = True  # the position alone when the pose fails
    position_horizon: float = math.inf  # s before the plan's end from when it may (inf:
    # anywhere; among obstacles 0.15-0.3 m beside 20-40-piece needle plans pose corrections
    # fail for seconds on end where the position's three segments still succeed.
    # benchmarks/tracking.py, 2 s against inf: needle 92 -> 100 % of the runs within 5 cm,
    # car 96 -> 100 %, --harder 79 -> 88 %; the needle's median final orientation error
    # 0.079 -> 0.098 rad, the car's 0.007 -> 0.008 rad)
    position_after: int | None = None  # anywhere on the plan after this many failed
    # cycles in a row (None: only within ``position_horizon``)
    estimate: bool = True  # estimate the model online; corrections integrate the estimate
    estimator: EstimatorSettings | None = None  # its noise settings; None: the defaults,
    # with ``track`` the simulated localisation's noise (what a sensor's datasheet says)

    def __post_init__(self):
        checks.positive(self.period, "period")
        checks.integer(self.replan_after, "replan_after", low=1)
        checks.integer(self.replan_iterations, "replan_iterations", low=1)
        checks.positive(self.replan_time, "replan_time")
        checks.positive(self.correction_time, "correction_time")
        for name in ("correction_iterations", "planar_iterations", "spatial_iterations",
                     "escalation", "position_after"):
            if getattr(self, name) is not None:
                checks.integer(getattr(self, name), name, low=1)
        horizon = self.position_horizon
        if not (checks.is_number(horizon) or horizon == math.inf) or not horizon > 0:
            raise InputError("position_horizon", f"must be > 0 s (inf: the whole plan), got "
                             f"{self.position_horizon!r}")
        checks.flag(self.estimate, "estimate")
        checks.instance(self.estimator, EstimatorSettings, "estimator", "EstimatorSettings",
                        optional=True)


@dataclass
class Cycle:
    """One correction cycle: when, from where, and what it made of the rest of the plan."""

    time: float
    measured: object  # fibre element
    projected: Trajectory  # the rest of the plan from the measured pose, uncorrected
    corrected: Trajectory | None  # its correction, None when it failed
    seconds: float  # compute time (wall clock)
    cpu_seconds: float = 0.0  # of it, this process's processor time (what a busy machine
    # does not inflate)
    iterations: int = 0  # the work: solver iterations of its corrections


@dataclass(frozen=True)
class Candidate:
    """A verified path a cycle may adopt: where it ends (its distance to the goal's
    position), the path, and the correction that made it."""

    miss: float
    path: Trajectory
    result: object


@dataclass(frozen=True)
class Replan:
    """One replan: when (s), why (``"blocked"``: the plan from the measured pose would
    collide; ``"failures"``: ``replan_after`` failed corrections in a row), what came of it
    (``"spc"``: the rest of the reference corrected from the measured pose; ``"rrt-correct"``:
    a new plan; ``"none"``: neither within the bound, the plan kept), the duration of the
    rest of the plan it replaced, the bound on the replan's and the adopted plan's (None)."""

    time: float
    reason: str
    outcome: str
    remaining: float
    bound: float
    duration: float | None


class Tracker:
    """SPC feedback for one problem and plan.  Each control period call
    ``controls(measured_fibre, measured_base, dt)``: it returns the (a, rho) to apply for
    ``dt`` and, every ``options.period``, corrects the rest of the plan first.  ``seed``
    seeds the replans (the corrections' work is counted, so a run repeats)."""

    def __init__(self, problem: Problem, plan: Trajectory, options: TrackingOptions = None,
                 stop=None, seed: int = 0):
        self.problem = problem
        self.stop = stop  # a callable that ends a replan early (Ctrl-C)
        self.seed = seed
        self.options = options or TrackingOptions()
        self.goal = Goal(problem.goal.fibre, None, problem.goal.fixes_orientation)
        self.tolerance = problem.tolerance * self.options.margin  # what happens after a cycle
        scene = problem.scene
        self.cautious = (scene.with_margin(self.options.clearance)
                         if scene is not None and self.options.clearance > 0 else None)
        options = self.options
        self.iterations = options.correction_iterations or (
            options.planar_iterations if problem.system.group.dim <= 3
            else options.spatial_iterations)
        self.base_loop = BaseTracker(problem.system.limits, self.options.gains)
        estimating = self.options.estimate and not self.options.open_loop
        self.estimator = (ModelEstimator(problem.system, self.options.estimator)
                          if estimating else None)  # (None: the estimator's defaults)
        self.cycles: list[Cycle] = []
        self.replan_log: list[Replan] = []
        self.time = 0.0
        self._adopt(plan)

    def _adopt(self, plan: Trajectory):
        """A new reference plan (the start, or a replan)."""
        self.reference = plan
        self.plan = plan
        self.reference_knots = plan.knot_times  # reference time at each knot of the plan
        self.plan_time = 0.0
        self.failures = 0
        self.since_cycle = 0.0
        self.deadline = self.time + 3 * plan.duration + 5.0  # to end a run that drags on

    @property
    def corrections(self) -> int:
        return sum(c.corrected is not None for c in self.cycles)

    @property
    def system(self):
        """The system the corrections integrate: with the estimated model when estimating."""
        return self.problem.system if self.estimator is None else self.estimator.system

    @property
    def estimates(self) -> list[ModelEstimate]:
        """The model estimate after every window (the prior first); empty when not
        estimating."""
        return [] if self.estimator is None else list(self.estimator.history)

    @property
    def remaining(self) -> float:
        """Seconds left of the plan."""
        return max(0.0, self.plan.duration - self.plan_time)

    @property
    def done(self) -> bool:
        return self.remaining <= 1e-9

    @property
    def period(self) -> float:
        """The correction period; halved in the plan's last ``REPLAN_HORIZON`` s, where
        errors have little path left to be corrected on and are best caught early."""
        late = self.remaining <= REPLAN_HORIZON
        return self.options.period / 2 if late else self.options.period

    def controls(self, measured_fibre, measured_base, dt):
        began = time.perf_counter(), time.process_time()
        due = not self.options.open_loop and self.since_cycle >= self.period - 1e-9
        if self.estimator is not None and (due or not self.estimator.started):
            self.estimator.measured(measured_fibre, self.time)  # a window ends with the cycle
        if due:
            self._cycle(measured_fibre, began)
        plan = self.plan
        index = min(int(np.searchsorted(plan.knot_times[1:], self.plan_time, side="right")),
                    plan.n_pieces - 1)
        if self.problem.system.general:  # the controls are not the base's rates: the plan's
            out = plan.controls[index].copy()  # own, the pose's feedback SPC's alone
        else:
            base = plan.base_knots[index] + plan.controls[index] * (self.plan_time
                                                                    - plan.knot_times[index])
            out = self.base_loop.controls(base, plan.controls[index], measured_base, dt)
        if self.estimator is not None:
            self.estimator.moved(measured_base, out, dt)
        self.plan_time += dt
        self.since_cycle += dt
        self.time += dt
        return out

    def _cycle(self, measured_fibre, began):
        """Correct the rest of the plan from the measured pose towards the goal's pose,
        and in the plan's last ``position_horizon`` s (or after ``position_after`` failed
        cycles), when that fails (obstacles close by, little left to stretch), towards
        its position alone.
        The verified path (a success, or a failed correction's closest) that ends
        nearest the goal's position is adopted if nearer than the plan would end.
        ``began``: when the cycle's work (the estimate's update included) began: wall
        clock and processor time."""
        self.since_cycle = 0.0
        rest = replace(self.plan.suffix(self.plan_time), system=self.system)
        if rest.n_pieces == 0:
            return
        projected = rest.with_start(measured_fibre)
        reference_times = np.interp(self.plan_time + rest.knot_times, self.plan.knot_times,
                                    self.reference_knots)
        options = self.options
        late = options.position_fallback and (
            rest.duration <= options.position_horizon
            or (options.position_after is not None and self.failures >= options.position_after))
        candidates, work = self._corrections(projected, reference_times, late)
        miss = self.goal.errors(projected.final_fibre).position
        best = min(candidates, key=lambda c: c.miss, default=None)
        adopted = best if best is not None and best.miss < miss else None
        self.cycles.append(Cycle(self.time, measured_fibre, projected,
                                 None if adopted is None else adopted.path,
                                 time.perf_counter() - began[0],
                                 time.process_time() - began[1], work))
        if adopted is None:
            self.failures += 1
            check = self.problem.scene  # (within the clearance only: a failure like others)
            blocked = check is not None and not check.trajectory_valid(projected)
            if blocked or (self.failures >= self.options.replan_after
                           and rest.duration > REPLAN_HORIZON):
                self._replan(measured_fibre, "blocked" if blocked else "failures", rest)
            return
        self._follow(adopted, rest.knot_times, reference_times)
        self.failures = 0 if adopted.result.success else self.failures + 1

    @property
    def replans(self) -> int:
        """Replans that found a path (``replan_log`` holds every attempt)."""
        return sum(r.outcome != "none" for r in self.replan_log)

    def _corrections(self, projected, reference_times, late=False, work=1):
        """Verified paths from correcting ``projected`` (whose knots are at
        ``reference_times`` on the reference) with ``work`` times a cycle's iterations
        (and safety net): towards the goal's pose, keeping the clearance where the start
        allows it, and with ``late`` also towards its position alone when the pose fails.
        Returns them and the solver iterations spent."""
        point = Goal(self.goal.fibre, None, orientation=False)
        goals = [self.goal] + ([point] if late and self.goal.fixes_orientation else [])
        candidates, spent = [], 0
        cautious = self.cautious is not None and bool(np.all(self.cautious.valid(
            projected.start_fibre)))
        share = (work * self.iterations * min(1 + self.failures, self.options.escalation)
                 // len(goals))
        for goal in goals:
            for scene in ([self.cautious] if cautious else []) + [self.problem.scene]:
                result = correct(projected, goal, self.tolerance, scene=scene,
                                 original=self.reference, original_times=reference_times,
                                 options=self._correction_options,
                                 time_limit=work * self.options.correction_time,
                                 max_iterations=share)
                spent += result.iterations
                path = result.trajectory if result.success else result.closest
                if path is not None and _modest(path, projected):
                    candidates.append(Candidate(self.goal.errors(path.final_fibre).position,
                                                path, result))
                if result.success or result.status not in OBSTRUCTED:
                    break  # the clearance was not what stood in the way
            if result.success and goal is self.goal:
                break
        return candidates, spent

    @property
    def _correction_options(self) -> CorrectionOptions:
        """A cycle's correction options."""
        return CorrectionOptions(search=SearchOptions(share=0.5))

    def _follow(self, candidate: Candidate, input_knots, reference_times):
        """Adopt a corrected path; its knots' reference times follow from where each of
        its pieces came from on the correction's input (knots at ``input_knots``, at
        ``reference_times`` on the reference)."""
        starts, rates = candidate.result.sources.T
        ends = starts + candidate.path.durations * rates
        self.reference_knots = np.interp(np.append(starts, ends[-1]), input_knots,
                                         reference_times)
        self.plan, self.plan_time = candidate.path, 0.0

    def _replan(self, measured_fibre, reason, rest):
        """A plan from the measured pose no longer than ``REPLAN_GROWTH`` times the rest of
        the plan (plus ``REPLAN_SLACK``): first the rest of the reference, from where the
        reference is now, corrected with ``REPLAN_WORK`` cycles' work; else RRT-Correct
        from the measured pose (the base where the plan has it now), its tree bounded to
        such paths, with ``BLOCKED_WORK`` times the iterations when the plan would collide.
        ``rest``: what is left of the plan."""
        bound = REPLAN_GROWTH * rest.duration + REPLAN_SLACK
        self.failures = 0
        now = float(np.interp(self.plan_time, self.plan.knot_times, self.reference_knots))
        remainder = self.reference.suffix(now)
        outcome, duration = "none", None
        if remainder.n_pieces:
            from_here = replace(remainder, system=self.system).with_start(measured_fibre)
            times = now + from_here.knot_times
            candidates = self._corrections(from_here, times, work=REPLAN_WORK)[0]
            exact = [c for c in candidates if c.result.success and c.path.duration <= bound]
            if exact:
                chosen = min(exact, key=lambda c: c.path.duration)
                self._follow(chosen, from_here.knot_times, times)
                outcome, duration = "spc", chosen.path.duration
        if outcome == "none":
            start = (measured_fibre, np.clip(rest.start_base, *self.problem.system.limits
                                             .base_bounds()))
            problem = Problem(self.system, self.problem.scene, start, self.problem.goal,
                              self.problem.tolerance)  # planned with the estimated model
            result = plan_with(problem, "rrt-correct", self.options.replan_time,
                               stop=self.stop,
                               seed=(self.seed * 1000 + len(self.replan_log) + 1) % 2**31,
                               max_iterations=self.options.replan_iterations
                               * (BLOCKED_WORK if reason == "blocked" else 1),
                               max_duration=bound)
            if result.exact and result.trajectory.n_pieces:
                self._adopt(result.trajectory)
                outcome, duration = "rrt-correct", result.trajectory.duration
        self.replan_log.append(Replan(self.time, reason, outcome, rest.duration, bound,
                                      duration))


def _modest(path: Trajectory, rest: Trajectory) -> bool:
    """A correction, not a new plan: at most about twice the rest's duration and pieces
    (a last-resort correction stretches every part differently; adopted cycle after
    cycle, such paths would grow without bound)."""
    return (path.duration <= MODEST_GROWTH * rest.duration + MODEST_SLACK[0]
            and path.n_pieces <= MODEST_GROWTH * rest.n_pieces + MODEST_SLACK[1])


@dataclass
class TrackResult:
    """A closed- (or open-) loop run: what was executed and how it ended."""

    reached: bool  # the true final pose within the problem's tolerance of the goal
    errors: GoalErrors  # of the true final state
    final: tuple  # (fibre, base), true
    executed: list  # (time, fibre, base), true, every step
    cycles: list[Cycle]
    misses: list  # (time, where the rest of the current plan would end from the true state:
    # its distance to the goal's position), every period: the error feedback removes
    replans: int  # replans adopted
    collision_free: bool  # every executed state valid
    open_loop: bool
    plan: Trajectory  # the initial plan (the reference)
    replan_log: list[Replan] = field(default_factory=list)  # every replan, why, what came
    estimates: list[ModelEstimate] = field(default_factory=list)  # after every window
    true_model: dict | None = None  # the simulated truth's model parameters

    @property
    def estimate(self) -> ModelEstimate | None:
        """The final model estimate (None when the run did not estimate)."""
        return self.estimates[-1] if self.estimates else None

    @property
    def corrections(self) -> int:
        return sum(c.corrected is not None for c in self.cycles)

    @property
    def cycle_times(self) -> list[float]:
        return [c.seconds for c in self.cycles]

    @property
    def cycle_cpu_times(self) -> list[float]:
        return [c.cpu_seconds for c in self.cycles]

    @property
    def cycle_iterations(self) -> list[int]:
        return [c.iterations for c in self.cycles]


def track(problem: Problem, plan: Trajectory | None = None, seed: int = 0,
          options: TrackingOptions | None = None, disturbance: Disturbance | None = None,
          stop=None, plan_time: float = 300.0,
          plan_iterations: int = PLAN_ITERATIONS) -> TrackResult:
    """Execute ``plan`` (the problem's, or the first exact path RRT-Correct finds, seeded by
    ``seed``, in ``plan_iterations`` tree iterations; ``plan_time`` s is its safety net) on
    a simulated robot under ``disturbance`` (seeded by ``seed``) with SPC feedback, until
    the plan ends (or ``Tracker.deadline``, or ``stop()``)."""
    options = options or TrackingOptions()
    disturbance = disturbance or Disturbance.default(problem.system)
    if options.estimator is None:  # the localisation's accuracy is known; the model is not
        position_noise, angle_noise = disturbance.pose_noise
        options = replace(options, estimator=EstimatorSettings(
            position_noise=position_noise, angle_noise=angle_noise))
    if plan is None:
        plan = problem.plan
    if plan is None:
        result = plan_with(problem, "rrt-correct", plan_time, stop=stop, seed=seed,
                              max_iterations=plan_iterations)
        if not result.exact:
            raise RuntimeError(f"RRT-Correct found no exact plan in {plan_iterations} "
                               "iterations")
        plan = result.trajectory
    rng = np.random.default_rng(seed)
    robot = Simulation(problem.system, problem.start[0], problem.start[1], disturbance, rng)
    tracker = Tracker(problem, plan, options, stop, seed)
    truth = problem.system.with_model(**robot.true_model)
    executed = [(0.0, robot.fibre, robot.base.copy())]
    misses = []
    while not tracker.done and robot.time < tracker.deadline and not (stop is not None
                                                                       and stop()):
        if robot.time >= len(misses) * options.period - 1e-9:  # before the cycle runs
            rest = replace(tracker.plan.suffix(tracker.plan_time), system=truth) \
                .with_start(robot.fibre)
            misses.append((robot.time, problem.goal.errors(rest.final_fibre,
                                                           rest.final_base).position))
        fibre, base = robot.measure()
        dt = min(disturbance.step, tracker.remaining)  # the last step ends with the plan
        robot.step(tracker.controls(fibre, base, dt), dt)
        executed.append((robot.time, robot.fibre, robot.base.copy()))
    errors = problem.goal.errors(robot.fibre, robot.base)
    fibre_errors = GoalErrors(errors.position, errors.orientation)
    free = True
    if problem.scene is not None:
        fibres = stack(problem.system.group, [f for _, f, _ in executed])
        free = bool(np.all(problem.scene.valid(fibres)))
    misses.append((robot.time, errors.position))
    return TrackResult(fibre_errors.within(problem.tolerance), errors, (robot.fibre, robot.base),
                       executed, tracker.cycles, misses, tracker.replans, free,
                       options.open_loop, plan, tracker.replan_log, tracker.estimates,
                       dict(robot.true_model))
