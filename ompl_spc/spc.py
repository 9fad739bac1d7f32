"""Symmetry Path Correction without obstacles (paper section 4, Algorithm 1).

A trajectory whose end misses a goal on the fibre is corrected by stretching dim G of its
segments (controls / c, duration * c).  The base-space path is kept as a curve (eq. 7), so
only the fibre end pose moves, by group operations (eq. 8).  Steps:

1. candidates: the pieces, long ones cut into parts (a part keeps its piece's control);
2. the Jacobian of the final pose in the stretch factors at c = 1, one analytic column per
   candidate (the piece's own derivative carried to the end by the adjoint of the tail),
   computed once;
3. selections of dim G candidates with the smallest condition numbers, from seeded draws;
4. a bounded Newton solve (default) or the paper's conjugate gradient on the selection;
5. passes while the distance drops by at least 30 %, retrying the next selections.

The result is verified by re-integrating the whole output before it is called a success.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares, minimize

from .lie import so3_log
from .trajectory import StretchModel, Trajectory, suffix_products

METHODS = ("newton", "cg")
MAX_CONDITION = 1e8  # selections worse than this cannot move the end in every direction
RESTRETCH_SPREADS = (0.2, 0.4, 0.7)  # log-normal spreads of random re-stretchings, in turn


@dataclass(frozen=True)
class SPCOptions:
    """Tuning of Algorithm 1; the defaults are what the benchmarks measure."""

    method: str = "newton"  # "newton" (bounded Gauss-Newton) or "cg" (paper's conjugate gradient)
    selections: int = 200  # random draws of dim G candidates (paper: maxSelections)
    retries: int = 3  # next-best selections tried when a pass makes no progress
    max_passes: int = 8
    progress: float = 0.3  # a pass must cut the distance by this fraction (section 6)
    max_segment: float = 0.5  # candidate segments longer than this (s) are cut into parts
    max_stretch: float = 10.0  # upper bound of a stretch factor per pass
    time_budget: float = 2.0  # seconds
    fallback: bool = True  # when no selection of dim G works, stretch all candidates at once
    last_resort: bool = True  # then scipy's least squares (slow on long paths: planners skip it)
    alpha: float = 0.5  # Algorithm 2: intermediate goals pulled back by alpha^n (paper: 1/2)
    restarts: int = 3  # with obstacles: Algorithm 2 runs again from the start when one fails
    # with obstacles, of the budget left after the free attempt: Algorithm 2 gets
    # 1 - restretch_share, random re-stretchings (at most restretch_trials) the rest
    restretch_share: float = 0.75
    restretch_trials: int = 100
    seed: int = 0

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")
        if not 0.0 <= self.restretch_share <= 1.0:
            raise ValueError(f"restretch_share must be in [0, 1], got {self.restretch_share!r}")
        if self.restarts < 0 or self.restretch_trials < 0:
            raise ValueError("restarts and restretch_trials must be >= 0")


class Budget:
    """The work a correction may do: Newton iterations, which make runs repeatable (RRT-Correct
    is deterministic for a seed), and a wall-clock deadline as the safety net."""

    def __init__(self, seconds=np.inf, iterations=None):
        self.deadline = time.perf_counter() + seconds
        self.iterations = iterations
        self.used = 0
        self.parent = None

    def spend(self):
        self.used += 1
        if self.parent is not None:
            self.parent.spend()

    def portion(self, fraction: float) -> Budget:
        """A budget for ``fraction`` of what is left here; its spending counts here too."""
        left = max(0.0, self.deadline - time.perf_counter())
        part = Budget(fraction * left if fraction > 0 else 0.0,
                      None if self.iterations is None
                      else int(fraction * max(0, self.iterations - self.used)))
        part.parent = self
        return part

    def exhausted(self) -> bool:
        return ((self.iterations is not None and self.used >= self.iterations)
                or time.perf_counter() > self.deadline)


@dataclass
class CorrectionResult:
    """Outcome of a correction; ``trajectory`` is only a verified answer when ``success``."""

    success: bool
    trajectory: Trajectory
    position_error: float
    orientation_error: float
    time_s: float
    passes: int
    message: str
    stretched: list = field(default_factory=list)  # [(output piece, source piece, factor)]

    @property
    def final_fibre(self):
        return self.trajectory.final_fibre

    def to_json(self) -> dict:
        from .io import trajectory_json

        system = self.trajectory.system
        return {"success": self.success, "trajectory": trajectory_json(self.trajectory),
                "final_state": system.state_json(self.trajectory.final_fibre,
                                                 self.trajectory.final_base),
                "position_error": self.position_error,
                "orientation_error": self.orientation_error, "time_s": self.time_s,
                "passes": self.passes, "message": self.message,
                "stretched": [{"piece": int(i), "source": int(j), "factor": float(c)}
                              for i, j, c in self.stretched]}


# --- error coordinates ----------------------------------------------------------------
class GoalError:
    """Residual r(F) between a final pose F and the goal, and dr/d(body twist at F).

    SE(2): (p_F - p_goal, wrap(theta_F - theta_goal)); SE(3): (p_F - p_goal,
    rotvec(R_goal^T R_F)).  Positions in metres, angles in radians.  ``position_only``
    keeps the position rows: intermediate goals of Algorithm 2, where getting the path off
    an obstacle is what matters, ask for fewer segments and are easier to reach.
    """

    def __init__(self, group, goal, position_only=False):
        self.goal_matrix = goal.matrix()
        self.npos = 2 if group.dim == 3 else 3
        self.dim = self.npos if position_only else group.dim
        self.rotation_rows = group.dim - self.npos if not position_only else 0

    def residual(self, final):
        g = self.goal_matrix
        n = self.npos
        r = np.empty(self.dim)
        r[:n] = final[:n, n] - g[:n, n]
        if self.rotation_rows == 1:
            r[2] = np.arctan2(g[0, 0] * final[1, 0] - g[1, 0] * final[0, 0],
                              g[0, 0] * final[0, 0] + g[1, 0] * final[1, 0])
        elif self.rotation_rows == 3:
            r[3:] = so3_log(g[:3, :3].T @ final[:3, :3])
        return r

    def jacobian(self, final, body_columns, residual=None):
        """dr/dc from body-twist columns; SE(3) rotations use the exact inverse right Jacobian."""
        n = self.npos
        out = body_columns[:self.dim].copy()
        out[:n] = final[:n, :n] @ body_columns[:n]
        if self.rotation_rows == 3 and residual is not None:
            out[3:] = so3_right_jacobian_inverse(residual[3:]) @ body_columns[3:]
        return out

    def errors(self, r):
        """(position error, orientation error) of a residual."""
        return math.hypot(*r[:self.npos]), math.hypot(*r[self.npos:])


def so3_right_jacobian_inverse(phi):
    """J_r^-1(phi): d log(R exp(w)) / dw at w = 0 (closed form)."""
    theta = math.hypot(*phi)
    k = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < 1e-6:
        return np.eye(3) + 0.5 * k + (k @ k) / 12.0
    coef = 1.0 / theta**2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) + 0.5 * k + coef * (k @ k)


def _distance(r):
    return math.hypot(*r)  # np.linalg.norm costs more than the rest on 3 to 6 entries


# --- candidates, Jacobian and selection ----------------------------------------------
def candidate_columns(trajectory: Trajectory, error: GoalError):
    """Jacobian columns (dim, n) of the residual in every piece's stretch factor at c = 1.

    d(final)/dc_i = final * Ad(final^-1 knot_{i+1}) eta_i with eta_i the piece's own body
    derivative (eq. 9, analytic).
    """
    knots = trajectory.knots
    final = knots[-1]
    tail_inverse = final.inverse().compose(knots[1:])  # final^-1 * knot_{i+1}
    body = np.einsum("nij,nj->in", tail_inverse.adjoint(), trajectory.stretch_twists)
    return error.jacobian(final.matrix(), body)


def rank_selections(columns, candidates, dim, draws, rng):
    """Distinct random selections of ``dim`` candidates (rows), best condition number first."""
    m = len(candidates)
    if m < dim:
        return np.zeros((0, dim), np.int64), np.zeros(0)
    if m < 4 * dim:
        picks = np.argsort(rng.random((draws, m)), axis=1)[:, :dim]
    else:  # cheap for long paths: draw with replacement, drop the rare repeats
        picks = rng.integers(0, m, size=(draws, dim))
    picks = np.sort(picks, axis=1)
    picks = picks[np.all(np.diff(picks, axis=1) > 0, axis=1)]
    mats = np.moveaxis(columns[:, candidates[picks]], 0, 1)  # (draws, dim, dim)
    with np.errstate(all="ignore"):
        conds = np.linalg.cond(mats, "fro")  # within a factor dim of the 2-norm's, 3x cheaper
    conds = np.where(np.isfinite(conds), conds, np.inf)
    order = np.lexsort((*picks.T[::-1], conds))  # by condition; repeated draws side by side
    picks, conds = picks[order], conds[order]
    first = np.ones(len(picks), dtype=bool)
    first[1:] = np.any(picks[1:] != picks[:-1], axis=1)
    return candidates[picks[first]], conds[first]


# --- solvers --------------------------------------------------------------------------
def _step_to_bounds(c, step, low, high):
    """Largest fraction (<= 1) of ``step`` that keeps c strictly inside (low, high)."""
    down, up = step < 0, step > 0
    return min(1.0, float(np.min(0.95 * (low - c)[down] / step[down], initial=np.inf)),
               float(np.min(0.95 * (high - c)[up] / step[up], initial=np.inf)))


def _gauss_newton_step(jac, r):
    """Newton's step when ``jac`` is square and regular (a plain solve, the usual case), else
    the minimum-norm least-squares step."""
    if jac.shape[0] == jac.shape[1]:
        try:
            return np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(jac, -r, rcond=None)[0]


def solve_newton(model: StretchModel, error: GoalError, low, high, stop, max_iter=30, c0=None,
                 give_up=True, budget=None):
    """Bounded Gauss-Newton on the residual with a backtracking line search.

    With dim G segments the step is Newton's; with more it is the minimum-norm step, which
    spreads the correction over all segments.  Factors at a bound are held there.  With
    ``give_up`` it stops once three iterations cut the distance by less than 10 %.
    """
    c = np.ones(len(model.indices)) if c0 is None else np.array(c0, dtype=float)
    low = np.broadcast_to(low, c.shape)
    high = np.broadcast_to(high, c.shape)
    final, body = model.final_and_jacobian(c)
    r = error.residual(final)
    dist = _distance(r)
    history = [dist]
    for _ in range(max_iter):
        if dist <= stop or (give_up and len(history) > 3 and dist > 0.9 * history[-4]):
            break  # converged, or stalled (bounds or a poor selection): let the caller move on
        if budget is not None:
            if budget.exhausted():
                break
            budget.spend()
        jac = error.jacobian(final, body, r)
        free = (c > low * 1.0001) & (c < high * 0.9999)
        step = np.zeros_like(c)
        step[free] = _gauss_newton_step(jac[:, free], r)
        norm = np.max(np.abs(step), initial=0.0)
        if norm == 0.0:
            break
        if norm > 1.0:  # trust region in stretch factors
            step /= norm
        alpha = _step_to_bounds(c, step, low, high)
        blocked = alpha < 1e-3  # a factor sits at its bound: step onto it instead
        if blocked:
            alpha = 1.0
        for _ in range(8):
            trial = c + alpha * step
            if blocked:
                trial = np.clip(trial, low, high)
            trial_final, trial_body = model.final_and_jacobian(trial)
            trial_r = error.residual(trial_final)
            if _distance(trial_r) < dist:
                break
            alpha *= 0.5
        else:
            break
        c, final, body, r = trial, trial_final, trial_body, trial_r
        dist = _distance(r)
        history.append(dist)
    return c, dist


def solve_continued(model: StretchModel, error: GoalError, low, high, stop, rng, stage=0.5,
                    restarts=4, last_resort=True, budget=None):
    """Newton towards goals on the geodesic from the current end to the goal, warm-started.

    Far goals are reached through intermediate ones (at most ``stage`` apart in distance),
    so each Newton solve starts close to its solution; it stops at a stage it cannot reach.
    Then, while the goal is not reached, Newton from ``restarts`` random factors in
    [max(low, 0.5), 2] (seeded), and last scipy's least squares.
    """
    group = model.group
    start = group.from_matrix(model.final(np.ones(len(model.indices))))
    goal = group.from_matrix(error.goal_matrix)
    gap = start.inverse().compose(goal).log()
    stages = max(1, int(np.ceil(np.linalg.norm(gap) / stage)))
    c = np.ones(len(model.indices))
    for k in range(1, stages + 1):
        target = start.compose(group.exp(gap * (k / stages)))
        trial, dist = solve_newton(model, GoalError(group, target, error.rotation_rows == 0),
                                   low, high, stop if k == stages else 10 * stop, c0=c,
                                   max_iter=60, give_up=False, budget=budget)
        if dist > 0.5 * stage:
            break  # this stage is out of reach: keep the last one reached
        c = trial
    dist = _distance(error.residual(model.final(c)))
    for _ in range(restarts):
        if dist <= stop or (budget is not None and budget.exhausted()):
            break
        start_c = rng.uniform(np.maximum(low, 0.5), np.maximum(np.maximum(low, 0.5), 2.0))
        trial, trial_dist = solve_newton(model, error, low, high, stop, max_iter=60, c0=start_c,
                                         give_up=False, budget=budget)
        if trial_dist < dist:
            c, dist = trial, trial_dist
    if last_resort and dist > stop and (budget is None or not budget.exhausted()):
        res = least_squares(lambda x: error.residual(model.final(x)), c,
                            jac=lambda x: _jacobian(model, error, x), bounds=(low, high),
                            method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=60)
        if _distance(res.fun) < dist:
            c, dist = res.x, _distance(res.fun)
    return c, dist


def _jacobian(model, error, c):
    final, body = model.final_and_jacobian(c)
    return error.jacobian(final, body, error.residual(final))


def solve_cg(model: StretchModel, error: GoalError, low, high, stop, epsilon=1e-7,
             budget=None):
    """The paper's conjugate gradient on f = |r|^2 / 2.

    The gradient comes from recombining cached segment results: each stretched segment is
    integrated at c_i and c_i + epsilon (two integrations per segment) and the
    dim G + 1 end poses are assembled by group products.  Factors are clipped to bounds.
    """
    k = len(model.indices)
    doubled = model.prepared.take(np.concatenate([np.arange(k), np.arange(k)]))

    def chain(pieces):
        return model.gaps[0] @ suffix_products(pieces @ model.later_gaps)[0]

    def fun(c):
        c = np.clip(c, low, high)
        sorted_c = c[model.order]
        mats = doubled.transforms(np.concatenate([sorted_c, sorted_c + epsilon]))[0].matrix()
        base, bumped = mats[:k], mats[k:]
        r0 = error.residual(chain(base))
        f0 = 0.5 * r0 @ r0
        grad = np.empty(k)
        for j in range(k):
            pieces = base.copy()
            pieces[j] = bumped[j]
            r1 = error.residual(chain(pieces))
            grad[j] = (0.5 * r1 @ r1 - f0) / epsilon
        out = np.empty(k)
        out[model.order] = grad
        return f0, out

    def out_of_time(_):
        if budget is not None:
            if budget.exhausted():
                raise StopIteration
            budget.spend()

    res = minimize(fun, np.ones(k), jac=True, method="CG", callback=out_of_time,
                   options={"gtol": 1e-14, "maxiter": 200})
    c = np.clip(res.x, low, high)
    return c, _distance(error.residual(model.final(c)))


def segment_length(trajectory: Trajectory, options: SPCOptions) -> float:
    """Longest candidate segment: ``max_segment``, shorter on short paths so that there are
    at least ``4 dim G`` candidates to select from."""
    length = trajectory.duration / (4 * trajectory.group.dim)
    return min(options.max_segment, length) if length > 0 else options.max_segment


# --- passes ---------------------------------------------------------------------------
@dataclass
class _State:
    trajectory: Trajectory
    factors: np.ndarray  # cumulative stretch per piece
    residual: np.ndarray
    passes: int = 0
    message: str = ""


def stretch_towards(trajectory: Trajectory, goal, tolerance, options: SPCOptions, rng,
                    budget, thorough=True, position_only=False) -> _State:
    """Algorithm 1 passes on ``trajectory`` (pieces as given); the best result, unverified.

    ``thorough`` adds scipy's least squares as the last resort; intermediate goals, which
    need not be reached exactly (Algorithm 2), go without it.
    """
    error = GoalError(trajectory.group, goal, position_only)
    dim = error.dim
    state = _State(trajectory, np.ones(trajectory.n_pieces),
                   error.residual(trajectory.final_fibre.matrix()))
    solver = solve_newton if options.method == "newton" else solve_cg
    stop = 1e-3 * tolerance
    while state.passes < options.max_passes:
        pos, ori = error.errors(state.residual)
        if pos <= tolerance and ori <= tolerance:
            state.message = "reached the goal"
            break
        if budget.exhausted():
            state.message = "work or time budget exhausted"
            break
        current = state.trajectory
        dist = _distance(state.residual)
        candidates = np.nonzero(current.durations > 1e-9)[0]
        if len(candidates) < dim:
            state.message = (f"only {len(candidates)} usable segments, {dim} needed to span "
                             f"{current.group.__name__}")
            break
        low_all = np.maximum(current.min_stretch(), 1e-3)
        columns = candidate_columns(current, error)
        selections, conds = rank_selections(columns, candidates, dim, options.selections, rng)
        usable = selections[conds < MAX_CONDITION]
        best = None
        for selection in usable[:options.retries]:
            model = StretchModel(current, selection)
            c, new = solver(model, error, low_all[selection], options.max_stretch, stop,
                            budget=budget)
            if best is None or new < best[2]:
                best = (selection, c, new)
            if new <= dist * (1.0 - options.progress) or new <= stop:
                break
        if (options.fallback and (best is None or best[2] > dist * (1.0 - options.progress))
                and not budget.exhausted()):
            c, new = solve_continued(StretchModel(current, candidates), error,
                                     low_all[candidates], options.max_stretch, stop, rng,
                                     last_resort=thorough and options.last_resort,
                                     budget=budget)
            if best is None or new < best[2]:
                best = (candidates, c, new)
        if best is None:
            state.message = ("path has too few features to span the group: every selection of "
                             f"{dim} segments is singular (straight line or single arc?)")
            break
        selection, c, new = best
        if not new < dist:
            state.message = f"no selection makes progress (distance {dist:.3g})"
            break
        moved = np.abs(c - 1.0) > 1e-15
        selection, c = selection[moved], c[moved]
        next_trajectory = current.stretched(selection, c)
        factors = state.factors.copy()
        factors[selection] *= c
        state = _State(next_trajectory, factors,
                       error.residual(next_trajectory.final_fibre.matrix()), state.passes + 1)
        if new > dist * (1.0 - options.progress):
            pos, ori = error.errors(state.residual)
            if not (pos <= tolerance and ori <= tolerance):
                state.message = f"progress below {options.progress:.0%} per pass"
                break
    else:
        state.message = f"pass limit {options.max_passes} reached"
    return state


# --- verification and the public entry point ----------------------------------------
def same_base_curve(original: Trajectory, output: Trajectory, tol=1e-7) -> bool:
    """True if ``output`` traces the base-space polyline of ``original`` in order (eq. 7)."""
    def arclength(traj):
        knots = traj.base_knots
        return knots, np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0),
                                                                       axis=1))])

    zin, sin = arclength(original)
    zout, sout = arclength(output)
    if abs(sin[-1] - sout[-1]) > tol * max(1.0, sin[-1]) or np.any(np.abs(zin[0] - zout[0]) > tol):
        return False

    def at(knots, s, query):
        return np.stack([np.interp(query, s, knots[:, k]) for k in range(2)], -1)

    return bool(np.all(np.abs(at(zin, sin, sout) - zout) <= tol)
                and np.all(np.abs(at(zout, sout, sin) - zin) <= tol))


def verify(original: Trajectory, output: Trajectory, goal, tolerance):
    """Re-integrate ``output`` from scratch and check goal, limits, start and base curve.

    Returns (ok, position error, orientation error, reason).
    """
    fresh = Trajectory.create(output.system, output.start_fibre, output.start_base,
                              output.controls, output.durations)
    error = GoalError(fresh.group, goal)
    pos, ori = error.errors(error.residual(fresh.final_fibre.matrix()))
    low, high = fresh.system.limits.control_bounds()
    if not (pos <= tolerance and ori <= tolerance):
        return False, pos, ori, f"misses the goal (position {pos:.3g}, orientation {ori:.3g})"
    if np.any(fresh.controls < low - 1e-9) or np.any(fresh.controls > high + 1e-9):
        return False, pos, ori, "controls leave the limits"
    if np.any(fresh.durations < 0):
        return False, pos, ori, "negative duration"
    if not same_base_curve(original, fresh):
        return False, pos, ori, "base-space path changed"
    return True, pos, ori, ""


def stretch_to_goal(trajectory: Trajectory, goal, tolerance, options: SPCOptions, rng, budget):
    """Algorithm 1 on a whole trajectory: candidates cut from its pieces, output merged back.

    Returns (output, passes, message, [(output piece, source piece, factor)]); unverified.
    """
    refined, owner = trajectory.refined(segment_length(trajectory, options))
    state = stretch_towards(refined, goal, tolerance, options, rng, budget)
    output, first = state.trajectory.merged(owner)
    changed = np.nonzero(state.factors[first] != 1.0)[0]
    stretched = [(int(k), int(owner[first[k]]), float(state.factors[first[k]])) for k in changed]
    return output, state.passes, state.message, stretched


def correct_in_scene(trajectory: Trajectory, goal, tolerance, options: SPCOptions, rng, budget,
                     scene, original: Trajectory):
    """SPC without obstacles first, kept when it is collision free and reaches the goal (the
    cheap common case); otherwise SPC with obstacles (Algorithm 2) on part of the budget, then
    (``restretch_share`` > 0) free SPC from random re-stretchings of the path until one is
    collision free.  Unverified."""
    from .avoidance import correct_with_obstacles

    def usable(output):
        return verify(trajectory, output, goal, tolerance)[0] and scene.trajectory_valid(output)

    if not bool(np.all(scene.valid(trajectory.start_fibre))):
        return trajectory, 0, "the start state is in collision", []
    output, passes, message, stretched = stretch_to_goal(trajectory, goal, tolerance, options,
                                                         rng, budget)
    if usable(output):
        return output, passes, message, stretched
    output, passes, message = correct_with_obstacles(
        trajectory, goal, tolerance, options, rng, budget.portion(1.0 - options.restretch_share),
        scene, original)
    if options.restretch_share == 0 or budget.exhausted() or usable(output):
        return output, passes, message, []
    resampled = restretch_to_goal(trajectory, goal, tolerance, options, rng, budget, usable)
    return (output, passes, message, []) if resampled is None else (*resampled, "", [])


def restretch_to_goal(trajectory: Trajectory, goal, tolerance, options: SPCOptions, rng, budget,
                      accept):
    """Free SPC from randomly stretched copies of ``trajectory`` (same base curve) until
    ``accept`` takes an output: a sampling search over the stretch factors, for the paths
    whose projected obstacles Algorithm 2 does not get round.  (output, passes), or None
    after ``options.restretch_trials`` trials or when the budget ends."""
    low = np.maximum(trajectory.min_stretch(), 1e-3) * (1.0 + 1e-9)
    every = np.arange(trajectory.n_pieces)
    quick = replace(options, last_resort=False)
    for trial in range(options.restretch_trials):
        if budget.exhausted():
            return None
        spread = RESTRETCH_SPREADS[trial % len(RESTRETCH_SPREADS)]
        factors = np.clip(np.exp(rng.normal(0.0, spread, trajectory.n_pieces)), low,
                          options.max_stretch)
        output, passes, _, _ = stretch_to_goal(trajectory.stretched(every, factors), goal,
                                               tolerance, quick, rng, budget)
        if accept(output):
            return output, passes
    return None


def correct(trajectory: Trajectory, goal, tolerance=1e-3, options: SPCOptions = SPCOptions(),
            *, scene=None, original=None) -> CorrectionResult:
    """Correct ``trajectory`` so that its final fibre pose reaches ``goal`` (a group element).

    With a ``scene`` obstacles are avoided (Algorithm 2, with ``original`` as the reference
    path, by default ``trajectory``); without, Algorithm 1.  Never raises for an
    uncorrectable path: the result says why, and only a verified result is a success.
    """
    start = time.perf_counter()
    rng = np.random.default_rng(options.seed)
    budget = Budget(options.time_budget)
    if scene is None:
        output, passes, message, stretched = stretch_to_goal(trajectory, goal, tolerance,
                                                             options, rng, budget)
    else:
        output, passes, message, stretched = correct_in_scene(
            trajectory, goal, tolerance, options, rng, budget, scene,
            trajectory if original is None else original)
    ok, pos, ori, reason = verify(trajectory, output, goal, tolerance)
    if ok and scene is not None and not scene.trajectory_valid(output):
        ok, reason = False, "the corrected path collides"
    if not ok:
        message = f"{message}; {reason}" if message else reason
    return CorrectionResult(ok, output if ok else trajectory, pos, ori,
                            time.perf_counter() - start, passes, message or "reached the goal",
                            stretched)
