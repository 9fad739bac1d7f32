"""SPC as a path simplifier: shorter exact paths from exact ones.

Two states of a nonholonomic robot cannot be joined exactly by a local planner, which is
why OMPL's control planners have no ``PathSimplifier``.  SPC can: a change that moves the
end off the goal is followed by a correction that brings it back exactly.  Two moves, in
cycles (shortcut rounds until ``stall`` in a row gain nothing, then the stretch
optimisation; done after ``STALLED_CYCLES`` cycles without a gain), each kept only when
its output is verified and cheaper:

- **shortcuts**: the part of the path between two times t1 < t2 is replaced by a
  connection from the state at t1 (transition pieces to a base value, a piece holding it,
  a transition to the base at t2: the base-space tracking controller's straight lines at
  the control limits); the rest of the path is moved by the group element that keeps it
  attached (the dynamics are invariant, so its controls are unchanged), and ``correct``
  restores the exact goal (free SPC, whose answer is kept when it is collision free; else
  Algorithm 2 on the best such candidate of a round, the path before the shortcut as its
  reference).  Candidates are seeded random pairs of times, each with every connection
  of a grid of base values and hold times, ranked by what they save less what their end
  error will cost to correct (a price that rises after a failed shortcut and falls after
  a kept one); the best few, collision free ones first, are corrected.
- **stretch optimisation**: with more pieces than the goal fixes coordinates the stretch
  factors have free directions.  Duration and length are linear in them (``cost``), so
  each step goes down the cost's gradient projected on the null space of the goal
  Jacobian, within [the control limits' smallest stretch, ``max_stretch``], and Newton's
  minimum-norm steps (``solvers.solve_newton``) bring the end back onto the goal.

A shortcut changes the base-space path, so the output is verified here rather than by
``verify.verify``: re-integrated from its controls it starts where the input starts,
reaches the goal at the tolerance, keeps its controls and base within their limits, is
collision free when there is a scene, and costs no more than the input.  The work is
counted (``max_iterations``: Newton iterations of the corrections and of the stretch
optimisation, one per optimisation step, and ``ROUND_WORK`` per round of shortcut
candidates and ``CHECK_WORK`` per collision check of a whole path, in the ratio of what
they take), every random choice follows ``seed``, and ``time_limit`` is a safety net.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..core import checks
from ..core.base_control import base_grid, transition
from ..core.errors import InputError
from ..core.goal import Goal, GoalErrors
from ..core.trajectory import StretchModel, Trajectory
from .budget import DEFAULT_ITERATIONS, SAFETY_SECONDS, Budget
from .correct import correct
from .cost import Objective, objective_of
from .options import CorrectionOptions, ObstacleOptions, SearchOptions, SolverOptions
from .residual import GoalResidual
from .selection import candidate_columns
from .solvers import solve_newton
from .verify import verify_path

ORIENTATION_WEIGHT = 0.5  # metres per radian in a shortcut's end error
MIN_DURATION = 1e-3  # s: the shortest a piece is stretched down to
TRUST = 0.5  # largest change of a stretch factor in one optimisation step
STEP_WINDOW = 5  # stretch steps that together must gain ``min_gain`` to go on
STALLED_CYCLES = 2  # cycles (shortcut rounds, then stretches) in a row without a gain: done
HALVINGS = 5  # of an optimisation step that misses the goal, collides or costs more
RESTORE_ITERATIONS = 10  # Newton iterations that bring a step back onto the goal
ACTIVE_SET_PASSES = 4  # bound constraints added to the projection, at most
COST_SLACK = 1e-9  # relative: an output may cost this much more than its input (rounding)
SHORTCUT_TOLERANCE = 0.1  # of the tolerance: a shortcut's correction aims closer, so that
# the goal error does not creep towards the tolerance shortcut after shortcut
ROUND_WORK = 50  # work of drawing and ranking a round's shortcut candidates, in iterations
CHECK_WORK = 10  # work of a whole path's collision check, in iterations
RANKING_STEP = 0.25  # s: quadrature intervals of the lengths that rank shortcut candidates
MAX_CONNECTION_BASES = 64  # grid base values of the shortcuts' connections, at most
PRICE_STEP = 1.5  # a failed shortcut raises the price of end errors by this, a kept one lowers it
MIN_PRICE = 1.0
SCREENED = 4  # candidates collision-checked per shortcut tried


@dataclass(frozen=True)
class SimplifyOptions:
    """Tuning of ``simplify``; the defaults are what ``benchmarks/simplify.py`` measures."""

    pairs: int = 160  # shortcut candidates (t1, t2) drawn per round (0: no shortcuts)
    grid: int = 3  # connection base values per base axis (and the bases at t1 and t2)
    holds: int = 10  # hold durations tried per connection
    tries: int = 3  # best candidates of a round that are corrected
    correction_iterations: int = 300  # work of one shortcut's free correction
    obstacle_iterations: int = 150  # of a round's Algorithm 2 (0: none)
    stall: int = 3  # rounds without a gain before the shortcuts give way
    min_gain: float = 1e-3  # relative cost a kept change must save
    max_segment: float = 0.5  # s: pieces cut into parts this long for the stretch optimisation
    max_stretch: float = 10.0
    correction: CorrectionOptions = field(default_factory=lambda: CorrectionOptions(
        SolverOptions(last_resort=False), ObstacleOptions(restarts=1), SearchOptions(share=0.0)))

    def __post_init__(self):
        for name in ("grid", "holds", "tries", "correction_iterations", "stall"):
            checks.integer(getattr(self, name), name, low=1)
        for name in ("pairs", "obstacle_iterations"):
            checks.integer(getattr(self, name), name, low=0)
        checks.fraction(self.min_gain, "min_gain")
        checks.positive(self.max_segment, "max_segment")
        if not checks.is_number(self.max_stretch) or not self.max_stretch > 1:
            raise InputError("max_stretch", f"must be > 1, got {self.max_stretch!r}")
        checks.instance(self.correction, CorrectionOptions, "correction", "CorrectionOptions")


@dataclass
class SimplifyResult:
    """Outcome of ``simplify``.  ``trajectory`` is the verified simplified path (the input
    when nothing cheaper was found, or on failure); ``success`` says the input reached its
    goal and the output is verified.  ``gains`` is the cost each move removed
    (``"shortcut"``, ``"stretch"``), ``shortcuts`` the shortcuts kept of ``attempts``
    corrected, ``iterations`` the work spent."""

    success: bool
    trajectory: Trajectory
    objective: str
    cost_before: float
    cost_after: float
    iterations: int
    time_s: float
    message: str
    errors: GoalErrors | None = None
    gains: dict = field(default_factory=lambda: {"shortcut": 0.0, "stretch": 0.0})
    shortcuts: int = 0
    attempts: int = 0
    stretch_steps: int = 0

    @property
    def gain(self) -> float:
        """Fraction of the input's cost removed."""
        return 1.0 - self.cost_after / self.cost_before if self.cost_before > 0 else 0.0


def simplify(trajectory: Trajectory, goal, tolerance: float = 1e-3, *, scene=None,
             objective="duration", options: SimplifyOptions | None = None,
             max_iterations: int | None = DEFAULT_ITERATIONS,
             time_limit: float = SAFETY_SECONDS, seed: int = 0, stop=None) -> SimplifyResult:
    """A cheaper exact path for ``trajectory``, which must reach ``goal`` (a ``Goal`` or a
    fibre element) at ``tolerance`` (and be collision free in ``scene``).

    ``objective``: "duration" (s), "length" (m the body origin travels) or a function of a
    ``Trajectory``.  The budget is work, ``max_iterations`` (None: the time alone);
    ``time_limit`` s is a safety net and ``stop()`` (an OMPL termination condition) ends
    the work early.  Never raises for a path it cannot improve: the result says so.
    """
    began = time.perf_counter()
    system = trajectory.system
    goal = goal if isinstance(goal, Goal) else Goal(goal)
    objective = objective_of(objective, system)
    options = checks.instance(options, SimplifyOptions, "options", "SimplifyOptions or None",
                              optional=True) or SimplifyOptions()
    checks.positive(tolerance, "tolerance")
    checks.positive(time_limit, "time_limit")
    if max_iterations is not None:
        checks.integer(max_iterations, "max_iterations", low=0)
    checks.integer(seed, "seed", low=0)
    system.warm_up()
    before = objective.cost(trajectory)
    check = verify_path(trajectory, trajectory, goal, tolerance, scene)
    if not check.ok:
        return SimplifyResult(False, trajectory, objective.name, before, before, 0,
                              time.perf_counter() - began, f"the input {check.reason}",
                              check.errors)
    work = _Work(trajectory, before, goal, tolerance, scene, objective, options,
                 Budget(time_limit, max_iterations, stop), np.random.default_rng(seed))
    work.run()
    output, after = work.current, work.cost
    final = verify_path(trajectory, output, goal, tolerance, scene)
    if not final.ok or after > before * (1 + COST_SLACK):  # every step was checked: a bug
        reason = final.reason or f"costs more ({after:.6g} > {before:.6g})"
        return SimplifyResult(False, trajectory, objective.name, before, before,
                              work.budget.used, time.perf_counter() - began,
                              f"the simplified path {reason}", check.errors)
    gained = 1.0 - after / before if before > 0 else 0.0
    message = (f"{objective.name} {before:.4g} -> {after:.4g} ({100 * gained:.0f} % less)"
               if after < before else f"no cheaper path found ({objective.name} {before:.4g})")
    return SimplifyResult(True, output, objective.name, before, after, work.budget.used,
                          time.perf_counter() - began, message, final.errors, work.gains,
                          work.shortcuts, work.attempts, work.stretch_steps)


class _Work:
    """One simplification: the current path and its cost, what each move gained."""

    def __init__(self, trajectory, cost, goal: Goal, tolerance, scene, objective: Objective,
                 options: SimplifyOptions, budget: Budget, rng):
        self.input = trajectory
        self.current = trajectory
        self.cost = cost
        self.goal, self.tolerance, self.scene = goal, tolerance, scene
        self.objective, self.options, self.budget, self.rng = objective, options, budget, rng
        self.residual = GoalResidual.of(goal)
        self.gains = {"shortcut": 0.0, "stretch": 0.0}
        self.shortcuts = self.attempts = self.stretch_steps = 0
        self.price = MIN_PRICE  # of a shortcut's end error, in the path's cost per motion

    def run(self):
        """Cycles of shortcut rounds, until ``stall`` in a row gain nothing, and the stretch
        optimisation; done when ``STALLED_CYCLES`` in a row gain nothing."""
        stalled_cycles = 0
        while not self.budget.exhausted() and stalled_cycles < STALLED_CYCLES:
            start = self.cost
            stalled = 0
            while (self.options.pairs and stalled < self.options.stall
                   and not self.budget.exhausted()):
                stalled = 0 if self.shortcut_round() else stalled + 1
            self.optimise_stretches()
            gained = self.cost < start * (1 - self.options.min_gain)
            stalled_cycles = 0 if gained else stalled_cycles + 1

    def keep(self, trajectory, cost, move):
        self.gains[move] += self.cost - cost
        self.current, self.cost = trajectory, cost

    def cheaper(self, cost) -> bool:
        return cost < self.cost * (1 - self.options.min_gain)

    def _free(self, trajectory) -> bool:
        """Collision free (always, without a scene); a check costs ``CHECK_WORK``."""
        if self.scene is None:
            return True
        self.budget.used += CHECK_WORK
        return bool(self.scene.trajectory_valid(trajectory))

    # --- shortcuts ------------------------------------------------------------------------
    def shortcut_round(self) -> bool:
        """Draw candidates and correct the best ``tries`` (free SPC, then a collision
        check), then Algorithm 2 on the best one whose correction collided; True when one
        was kept."""
        self.budget.used += ROUND_WORK
        candidates = shortcut_candidates(self.current, self.cost, self.goal, self.objective,
                                         self.options, self.rng, self.price)
        blocked = []
        for spliced, original_times in self._screened(candidates):
            if self.budget.exhausted():
                return False
            result = self._correct(spliced, original_times, None,
                                   self.options.correction_iterations)
            if result.success and not self._free(result.trajectory):
                blocked.append((spliced, original_times))
            elif self._kept(result):
                return True
        if blocked and self.options.obstacle_iterations and not self.budget.exhausted():
            return self._kept(self._correct(*blocked[0], self.scene,
                                            self.options.obstacle_iterations))
        return False

    def _correct(self, spliced, original_times, scene, iterations):
        """``correct`` on a spliced path within ``iterations`` of the budget left."""
        self.attempts += 1
        if self.budget.iterations is not None:
            iterations = min(iterations, self.budget.iterations - self.budget.used)
        options = replace(self.options.correction, seed=int(self.rng.integers(2**31)))
        result = correct(spliced, self.goal, SHORTCUT_TOLERANCE * self.tolerance, scene=scene,
                         original=self.current, original_times=original_times,
                         options=options, max_iterations=max(iterations, 0),
                         time_limit=max(self.budget.deadline - time.perf_counter(), 1e-3),
                         stop=self.budget.stop)
        self.budget.used += result.iterations
        return result

    def _kept(self, result) -> bool:
        """Keep a verified correction that is cheaper enough; end errors get cheaper after
        a kept shortcut, dearer after a failed one."""
        cost = self.objective.cost(result.trajectory) if result.success else np.inf
        if self.cheaper(cost):
            self.shortcuts += 1
            self.price = max(MIN_PRICE, self.price / PRICE_STEP)
            self.keep(result.trajectory, cost, "shortcut")
            return True
        self.price *= PRICE_STEP
        return False

    def _screened(self, candidates):
        """Splices of the best candidates, at most ``tries``: with a scene those already
        collision free (looking at ``SCREENED`` x ``tries`` candidates at most), then, if
        too few are, the best colliding ones."""
        tries = self.options.tries
        if self.scene is None:
            return [c.splice(self.current) for c in candidates[:tries]]
        free, colliding = [], []
        for candidate in candidates[:SCREENED * tries]:
            if self.budget.exhausted():
                break
            spliced = candidate.splice(self.current)
            (free if self._free(spliced[0]) else colliding).append(spliced)
            if len(free) == tries:
                break
        return (free + colliding)[:tries]

    # --- stretch optimisation -------------------------------------------------------------
    def optimise_stretches(self):
        """Projected-gradient steps on the stretch factors, the goal held by Newton."""
        path, owner = self.current.refined(self.options.max_segment)
        cost = self.cost
        stop = 1e-3 * self.tolerance
        steps, gains = 0, []
        while not self.budget.exhausted():
            self.budget.spend()
            moved = self._stretch_step(path, cost, stop)
            if moved is None:
                break
            gains.append(cost - moved[1])
            path, cost = moved
            steps += 1
            if len(gains) >= STEP_WINDOW and sum(gains[-STEP_WINDOW:]) < \
                    self.options.min_gain * cost:
                break  # the steps have become too small to be worth their work
        if not steps:
            return
        path = path.merged(owner)[0]
        if verify_path(self.input, path, self.goal, self.tolerance, self.scene).ok \
                and self.cheaper(cost):
            self.stretch_steps += steps
            self.keep(path, self.objective.cost(path), "stretch")

    def _stretch_step(self, path: Trajectory, cost, stop):
        """One step down the projected gradient, or None when none gains."""
        weights = self.objective.gradient(path)
        jacobian = candidate_columns(path, self.residual)
        low, high = path.stretch_bounds()
        low = np.minimum(np.maximum(low, MIN_DURATION / np.maximum(path.durations, 1e-300)), 1.0)
        high = np.maximum(np.minimum(high, self.options.max_stretch), 1.0)
        free = (path.durations > MIN_DURATION) & ~((low >= 1.0 - 1e-9) & (weights > 0))
        direction = np.zeros(path.n_pieces)
        for _ in range(ACTIVE_SET_PASSES):
            direction = _projected(-weights, jacobian, free)
            blocked = free & (((direction < 0) & (low >= 1.0 - 1e-9))
                              | ((direction > 0) & (high <= 1.0 + 1e-9)))
            if not blocked.any():
                break
            free &= ~blocked
        size = np.max(np.abs(direction), initial=0.0)
        if size <= 1e-12 or -weights @ direction <= 1e-12 * max(cost, 1e-300):
            return None
        alpha = TRUST / size
        down, up = direction < 0, direction > 0
        alpha = min(alpha, float(np.min((low - 1.0)[down] / direction[down], initial=np.inf)),
                    float(np.min((high - 1.0)[up] / direction[up], initial=np.inf)))
        index = np.flatnonzero(free)
        model = StretchModel(path, index)
        for _ in range(HALVINGS):
            start = np.clip(1.0 + alpha * direction[index], low[index], high[index])
            solution = solve_newton(model, self.residual, low[index], high[index], stop,
                                    max_iter=RESTORE_ITERATIONS, c0=start, give_up=False,
                                    budget=self.budget)
            if solution.distance <= stop:
                moved = path.stretched(index, solution.factors)
                new_cost = (cost + weights[index] @ (solution.factors - 1.0)
                            if self.objective.additive else self.objective.cost(moved))
                if new_cost < cost and self._free(moved):
                    return moved, new_cost
            alpha *= 0.5
            if self.budget.exhausted():
                break
        return None


def _projected(gradient, jacobian, free):
    """``gradient`` on the free pieces projected on the null space of their Jacobian
    columns (zero on the others)."""
    out = np.zeros_like(gradient)
    if not free.any():
        return out
    g, jac = gradient[free], jacobian[:, free]
    out[free] = g - jac.T @ np.linalg.lstsq(jac @ jac.T, jac @ g, rcond=None)[0]
    return out


# --- shortcut candidates -------------------------------------------------------------------
@dataclass(frozen=True)
class Shortcut:
    """Replace the path between ``t1`` and ``t2`` by ``controls``/``durations`` (from the
    base at t1 to the base at t2); ``score`` is what it saves less its end error's price."""

    t1: float
    t2: float
    controls: np.ndarray
    durations: np.ndarray
    score: float

    def splice(self, path: Trajectory):
        """(the spliced path, the time on ``path`` of each of its knots): the head up to t1,
        the connection, then the rest from t2 moved to the connection's end."""
        head = path.prefix(self.t1)
        keep = self.durations > 0
        connection = Trajectory.create(path.system, head.final_fibre, head.final_base,
                                       self.controls[keep], self.durations[keep])
        rest = path.suffix(self.t2)
        joined = head.then(connection).then(rest)
        spliced = Trajectory.create(path.system, path.start_fibre, path.start_base,
                                    joined.controls, joined.durations)
        along = np.cumsum(connection.durations) / max(connection.duration, 1e-300)
        times = np.concatenate([head.knot_times, self.t1 + along * (self.t2 - self.t1),
                                self.t2 + rest.knot_times[1:]])
        return spliced, times


def _connection_bases(system, grid):
    """A grid of base values within the limits (``grid`` per axis, fewer when that would
    exceed ``MAX_CONNECTION_BASES``)."""
    return base_grid(system.limits, grid, MAX_CONNECTION_BASES)


def shortcut_candidates(path: Trajectory, cost: float, goal: Goal, objective: Objective,
                        options: SimplifyOptions, rng, price=1.0) -> list[Shortcut]:
    """Seeded candidates, best first, one per pair of times.

    For ``pairs`` random pairs t1 < t2 of sampled times and every connection base z
    (a grid, and the bases at t1 and t2): a transition to z, a piece holding z for one of
    ``holds`` durations (0 up to what leaves the connection no longer than the part it
    replaces), a transition to the base at t2.  Its end error is where the moved rest
    ends against the goal; its score is the cost it saves less that error times ``price``
    times the path's cost per unit of motion (what a correction will roughly have to
    add).  The general form has no ramps between bases: its paths are simplified by their
    deformations alone (none here)."""
    system, group = path.system, path.group
    if system.general:
        return []
    samples = path.sample(max(0.2, path.duration / 150))
    times, count = samples.times, len(samples.times)
    if count < 3:
        return []
    first = rng.integers(0, count - 1, options.pairs)
    second = rng.integers(0, count, options.pairs)
    i, j = np.minimum(first, second), np.maximum(first, second)
    keep = j - i >= 2
    pairs = np.unique(np.stack([i[keep], j[keep]], 1), axis=0)
    if not len(pairs):
        return []
    i, j = pairs[:, 0], pairs[:, 1]
    grid = _connection_bases(system, options.grid)
    bases = samples.base
    z1, z2 = bases[i], bases[j]
    via = np.concatenate([np.broadcast_to(grid, (len(i),) + grid.shape),
                          z1[:, None], z2[:, None]], axis=1)  # (P, K, m)
    k = via.shape[1]
    from1 = np.broadcast_to(z1[:, None], via.shape)
    to2 = np.broadcast_to(z2[:, None], via.shape)
    u_a, d_a = transition(system.limits, from1, via)
    u_b, d_b = transition(system.limits, via, to2)
    zero_a = np.all(from1 == via, axis=-1)
    zero_b = np.all(via == to2, axis=-1)
    d_a, d_b = np.where(zero_a, 0.0, d_a), np.where(zero_b, 0.0, d_b)
    span = (times[j] - times[i])[:, None]
    room = span - d_a - d_b  # longest hold that keeps the connection no longer
    valid = room >= 0
    holds = np.linspace(0.0, 1.0, options.holds)[None, None, :] * np.maximum(room, 0)[..., None]
    flat = (-1, system.m)
    ends_a = _flows(system, from1.reshape(flat), u_a.reshape(flat), d_a.reshape(-1))
    ends_b = _flows(system, via.reshape(flat), u_b.reshape(flat), d_b.reshape(-1))
    twists = system.twist(via)  # (P, K, dim)
    hold = group.exp(holds[..., None] * twists[:, :, None, :])  # (P, K, H)
    n_holds = options.holds
    a = ends_a[np.repeat(np.arange(len(i) * k), n_holds)]
    b = ends_b[np.repeat(np.arange(len(i) * k), n_holds)]
    connection = a.compose(group.stack([hold])).compose(b)
    start = samples.fibre[np.repeat(i, k * n_holds)]
    tail = samples.fibre[j].inverse().compose(path.final_fibre)  # rest moved: g_j^-1 g_F
    end = start.compose(connection).compose(tail[np.repeat(np.arange(len(i)), k * n_holds)])
    position, orientation = end.distance(goal.fibre)
    error = position + (ORIENTATION_WEIGHT * orientation if goal.fixes_orientation else 0.0)
    saved = _savings(path, objective, samples, i, j, Connections(via, u_a, d_a, u_b, d_b, holds))
    score = saved.reshape(-1) - price * cost / max(_motion(path), 1e-9) * error
    score = np.where(np.repeat(valid.reshape(-1), n_holds) & (saved.reshape(-1) > 0), score,
                     -np.inf)
    score = score.reshape(len(i), k * n_holds)
    best = np.argmax(score, axis=1)
    order = np.argsort(-score[np.arange(len(i)), best], kind="stable")
    out = []
    for p in order:
        s = score[p, best[p]]
        if not np.isfinite(s) or s <= 0:
            break
        kk, h = divmod(int(best[p]), n_holds)
        controls = np.stack([u_a[p, kk], np.zeros(system.m), u_b[p, kk]])
        durations = np.array([d_a[p, kk], holds[p, kk, h], d_b[p, kk]])
        out.append(Shortcut(float(times[i[p]]), float(times[j[p]]), controls, durations,
                            float(s)))
    return out


def _flows(system, base0, controls, durations):
    """End transforms of pieces from the identity (zero-length pieces: the identity)."""
    steps = system.substeps(base0, controls, np.maximum(durations, 1e-12))
    return system.pieces(base0, controls, durations, steps)[0]


@dataclass(frozen=True)
class Connections:
    """The candidate connections of P pairs of sampled times through K bases with H holds:
    a transition (``u_a``, ``d_a``) to the base ``via``, ``holds`` s there, and a transition
    (``u_b``, ``d_b``) on to the base at the pair's second time."""

    via: np.ndarray  # (P, K, m)
    u_a: np.ndarray  # (P, K, m)
    d_a: np.ndarray  # (P, K)
    u_b: np.ndarray  # (P, K, m)
    d_b: np.ndarray  # (P, K)
    holds: np.ndarray  # (P, K, H)


def _savings(path, objective, samples, i, j, links: Connections):
    """Cost of the part between the sampled times i and j less the connection's, per
    (pair, connection base, hold); durations for an objective of the caller's own."""
    via, u_a, d_a, u_b, d_b, holds = (links.via, links.u_a, links.d_a, links.u_b, links.d_b,
                                      links.holds)
    if not objective.additive or objective.name == "duration":
        replaced = (samples.times[j] - samples.times[i])[:, None, None]
        return replaced - (d_a + d_b)[..., None] - holds
    system = path.system
    running = _cumulative(path, objective, samples)
    replaced = (running[j] - running[i])[:, None, None]
    flat = (-1, system.m)
    from1 = np.broadcast_to(samples.base[i][:, None], via.shape)
    cost_a = objective.pieces(system, from1.reshape(flat), u_a.reshape(flat),
                              d_a.reshape(-1), RANKING_STEP).reshape(d_a.shape)
    cost_b = objective.pieces(system, via.reshape(flat), u_b.reshape(flat),
                              d_b.reshape(-1), RANKING_STEP).reshape(d_b.shape)
    rate = objective.pieces(system, via.reshape(flat), np.zeros_like(via.reshape(flat)),
                            np.ones(d_a.size), RANKING_STEP).reshape(d_a.shape)  # per second held
    return replaced - (cost_a + cost_b)[..., None] - rate[..., None] * holds


def _cumulative(path, objective, samples):
    """The objective's cost of the path up to each sampled time."""
    piece = samples.piece[1:]
    parts = objective.pieces(path.system, samples.base[:-1],
                             path.controls[piece], np.diff(samples.times), RANKING_STEP)
    return np.concatenate([[0.0], np.cumsum(parts)])


def _motion(path: Trajectory) -> float:
    """How far the path moves in the end-error metric: metres plus ``ORIENTATION_WEIGHT``
    per radian turned (a piece's share linear in its duration, sampled like a length)."""
    group = path.group
    samples = path.sample(0.1)
    twist = path.system.twist(samples.base, path.controls[samples.piece]) \
        if path.system.general else path.system.twist(samples.base)
    speed = np.linalg.norm(twist[:, group.linear], axis=-1) \
        + ORIENTATION_WEIGHT * np.linalg.norm(twist[:, group.angular], axis=-1)
    dt = np.diff(samples.times)
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * dt))

