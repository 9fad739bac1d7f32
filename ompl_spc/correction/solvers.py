"""Solvers for the stretch factors of chosen segments, on a ``StretchModel``.

Each returns a ``Solution``: the factors (one per stretched segment, in the model's order)
and the residual distance they reach.  All keep the factors within [low, high] (the
control limits bound how much a segment may be shortened) and spend one unit of the
``Budget`` per iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.trajectory import StretchModel, suffix_products
from .residual import GoalResidual, distance

BOUND_MARGIN = 0.95  # a step goes at most this fraction of the way to a bound
AT_BOUND = 1e-4  # relative distance to a bound at which a factor counts as held there
BLOCKED_STEP = 1e-3  # a step fraction below this means a factor sits at its bound
TRUST_RADIUS = 1.0  # largest change of any stretch factor in one Newton step
BACKTRACKS = 8  # halvings of a step before an iteration gives up
STALL = 0.9  # Newton gives up when three iterations keep more than this of the distance


@dataclass(frozen=True)
class Solution:
    factors: np.ndarray
    distance: float


SMALL = 6  # up to this many factors, plain floats beat NumPy's per-call overhead
GRAM_FLOOR = 1e-4  # two columns' squared sine above which the 2-column normal equations are exact


def _step_to_bounds(c, step, low, high):
    """Largest fraction (<= 1) of ``step`` that keeps c strictly inside (low, high)."""
    if len(c) <= SMALL:
        alpha = 1.0
        for ci, si, lo, hi in zip(c.tolist(), step.tolist(), low.tolist(), high.tolist()):
            if si < 0:
                alpha = min(alpha, BOUND_MARGIN * (lo - ci) / si)
            elif si > 0:
                alpha = min(alpha, BOUND_MARGIN * (hi - ci) / si)
        return alpha
    down, up = step < 0, step > 0
    return min(1.0, float(np.min(BOUND_MARGIN * (low - c)[down] / step[down], initial=np.inf)),
               float(np.min(BOUND_MARGIN * (high - c)[up] / step[up], initial=np.inf)))


def _gauss_newton_step(jac, r, closed_form=True):
    """Newton's step when ``jac`` is square and regular (a plain solve, the usual case), else
    the minimum-norm least-squares step; with ``closed_form`` (SE(2)) 3 x 3 and 3 x 2 in
    closed form (other groups keep LAPACK's rounding, which their searches amplify)."""
    if closed_form and jac.shape == (3, 3):  # SE(2)'s usual case: Cramer's rule, no LAPACK call
        (a, b, c), (d, e, f), (g, h, i) = jac.tolist()
        co = (e * i - f * h, f * g - d * i, d * h - e * g)  # cofactors of the first row
        det = a * co[0] + b * co[1] + c * co[2]
        if det != 0.0 and np.isfinite(det):
            x, y, z = (-v for v in r.tolist())
            return np.array([x * co[0] + y * (c * h - b * i) + z * (b * f - c * e),
                             x * co[1] + y * (a * i - c * g) + z * (c * d - a * f),
                             x * co[2] + y * (b * g - a * h) + z * (a * e - b * d)]) / det
    if closed_form and jac.shape == (3, 2):  # one of SE(2)'s three factors held at its bound
        a, b = jac.T.tolist()
        aa = sum(x * x for x in a)
        bb = sum(x * x for x in b)
        ab = sum(x * y for x, y in zip(a, b))
        gram = aa * bb - ab * ab
        if gram > GRAM_FLOOR * aa * bb:  # columns far from parallel: the normal equations
            ar = sum(x * y for x, y in zip(a, r.tolist()))  # lose nothing to squaring
            br = sum(x * y for x, y in zip(b, r.tolist()))
            return np.array([ab * br - bb * ar, ab * ar - aa * br]) / gram
    if jac.shape[0] == jac.shape[1]:
        try:
            return np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(jac, -r, rcond=None)[0]


def solve_newton(model: StretchModel, residual: GoalResidual, low, high, stop, max_iter=30, c0=None,
                 give_up=True, budget=None):
    """Bounded Gauss-Newton on the residual with a backtracking line search.

    With dim G segments the step is Newton's; with more it is the minimum-norm step, which
    spreads the correction over all segments.  Factors at a bound are held there.  With
    ``give_up`` it stops once three iterations cut the distance by less than 10 %.
    """
    c = np.ones(len(model.indices)) if c0 is None else np.array(c0, dtype=float)
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if low.shape != c.shape or high.shape != c.shape:
        low, high = np.broadcast_to(low, c.shape), np.broadcast_to(high, c.shape)
    closed_form = model.group.dim == 3
    final, body = model.final_and_jacobian(c)
    r = residual.residual(final)
    dist = distance(r)
    history = [dist]
    for _ in range(max_iter):
        if dist <= stop or (give_up and len(history) > 3 and dist > STALL * history[-4]):
            break  # converged, or stalled (bounds or a poor selection): let the caller move on
        if budget is not None:
            if budget.exhausted():
                break
            budget.spend()
        jac = residual.jacobian(final, body, r)
        free = (c > low * (1 + AT_BOUND)) & (c < high * (1 - AT_BOUND))
        step = np.zeros_like(c)
        step[free] = _gauss_newton_step(jac[:, free], r, closed_form)
        norm = max(map(abs, step.tolist()), default=0.0)
        if norm == 0.0:
            break
        if norm > TRUST_RADIUS:
            step *= TRUST_RADIUS / norm
        alpha = _step_to_bounds(c, step, low, high)
        blocked = alpha < BLOCKED_STEP  # a factor sits at its bound: step onto it instead
        if blocked:
            alpha = 1.0
        for _ in range(BACKTRACKS):
            trial = c + alpha * step
            if blocked:
                trial = np.clip(trial, low, high)
            trial_final, trial_body = model.final_and_jacobian(trial)
            trial_r = residual.residual(trial_final)
            if distance(trial_r) < dist:
                break
            alpha *= 0.5
        else:
            break
        c, final, body, r = trial, trial_final, trial_body, trial_r
        dist = distance(r)
        history.append(dist)
    return Solution(c, dist)


DENSE_LIMIT = 40  # segments up to which the last resort's trust-region steps are exact


def solve_continued(model: StretchModel, residual: GoalResidual, low, high, stop, rng, stage=0.5,
                    restarts=4, last_resort=True, budget=None):
    """Newton towards goals on the geodesic from the current end to the goal, warm-started.

    Far goals are reached through intermediate ones (at most ``stage`` apart in distance),
    so each Newton solve starts close to its solution; it stops at a stage it cannot reach.
    Then, while the goal is not reached, Newton from ``restarts`` random factors in
    [max(low, 0.5), 2] within [low, high] (seeded), and last scipy's least squares.
    """
    group = model.group
    start = group.from_matrix(model.final(np.ones(len(model.indices))))
    goal = group.from_matrix(residual.goal_matrix)
    gap = start.inverse().compose(goal).log()
    stages = max(1, int(np.ceil(np.linalg.norm(gap) / stage)))
    c = np.ones(len(model.indices))
    for k in range(1, stages + 1):
        target = start.compose(group.exp(gap * (k / stages)))
        trial = solve_newton(model, residual.towards(target), low, high,
                             stop if k == stages else 10 * stop, c0=c, max_iter=60,
                             give_up=False, budget=budget)
        if trial.distance > 0.5 * stage:
            break  # this stage is out of reach: keep the last one reached
        c = trial.factors
    dist = distance(residual.residual(model.final(c)))
    for _ in range(restarts):
        if dist <= stop or (budget is not None and budget.exhausted()):
            break
        floor = np.maximum(low, 0.5)
        start_c = np.clip(rng.uniform(floor, np.maximum(floor, 2.0)), low, high)
        trial = solve_newton(model, residual, low, high, stop, max_iter=60, c0=start_c,
                             give_up=False, budget=budget)
        if trial.distance < dist:
            c, dist = trial.factors, trial.distance
    if last_resort and dist > stop and (budget is None or not budget.exhausted()):
        from scipy.optimize import least_squares  # here: scipy.optimize takes 0.3 s to import

        res = least_squares(lambda x: residual.residual(model.final(x)), c,
                            jac=lambda x: _jacobian(model, residual, x), bounds=(low, high),
                            method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=60,
                            # trf's exact step costs an SVD of k x k: iterative when k is large
                            tr_solver="exact" if len(c) <= DENSE_LIMIT else "lsmr")
        if distance(res.fun) < dist:
            c, dist = res.x, distance(res.fun)
    return Solution(c, dist)


def _jacobian(model, residual, c):
    final, body = model.final_and_jacobian(c)
    return residual.jacobian(final, body, residual.residual(final))


def solve_cg(model: StretchModel, residual: GoalResidual, low, high, stop, epsilon=1e-7,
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
        r0 = residual.residual(chain(base))
        f0 = 0.5 * r0 @ r0
        grad = np.empty(k)
        for j in range(k):
            pieces = base.copy()
            pieces[j] = bumped[j]
            r1 = residual.residual(chain(pieces))
            grad[j] = (0.5 * r1 @ r1 - f0) / epsilon
        out = np.empty(k)
        out[model.order] = grad
        return f0, out

    def out_of_time(_):
        if budget is not None:
            if budget.exhausted():
                raise StopIteration
            budget.spend()

    from scipy.optimize import minimize

    res = minimize(fun, np.ones(k), jac=True, method="CG", callback=out_of_time,
                   options={"gtol": 1e-14, "maxiter": 200})
    c = np.clip(res.x, low, high)
    return Solution(c, distance(residual.residual(model.final(c))))
