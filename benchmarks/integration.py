"""Cost of the final state after stretching 3 pieces: re-integration versus cached eq. 8.

For car, segway and needle trajectories of 20 and 1000 random pieces this times

  (a) full re-integration from scratch, vectorised: ``Trajectory.create(...).final_fibre``
      on the stretched controls and durations (all pieces integrated at once, prefix products);
  (b) piece-by-piece re-integration as a propagator-based user does it: one
      ``system.pieces`` call per piece, composing as it goes;
  (c) ``trajectory.final_after_stretch(indices, factors)``: only the 3 stretched pieces are
      integrated, the rest comes from the trajectory's caches (``knots``, ``prepared``,
      ``knot_matrices`` and on SE(2) ``planar_knots``, built once before timing);
  (d) ``StretchModel(trajectory, indices)`` built once, then ``.final(factors)``: what an
      optimiser calls at every iteration.

Each repetition draws new indices and factors (c, d) and times one call with
``time.perf_counter``; the table shows medians in microseconds.  All four give the same
final pose: the script prints the largest difference from
``trajectory.stretched(indices, factors).final_fibre``.

Run: ``.venv/bin/python benchmarks/integration.py [--repeat N] [--seed S]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from ompl_spc.app.generate import random_trajectory, system_by_name
from ompl_spc.core.trajectory import StretchModel, Trajectory

SYSTEMS = ("car", "segway", "needle")
SIZES = (20, 1000)
STRETCHED = 3


def median_time(function, arguments):
    """Median wall time in seconds of ``function(*args)`` over the argument tuples."""
    function(*arguments[0])  # warm-up (imports, allocator)
    times = []
    for args in arguments:
        start = time.perf_counter()
        function(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def draw_stretches(trajectory, rng, repeat):
    """Per repetition: (indices, factors) of 3 distinct pieces, within the control limits."""
    draws = []
    minimum, maximum = trajectory.stretch_bounds()
    for _ in range(repeat):
        indices = rng.choice(trajectory.n_pieces, size=STRETCHED, replace=False)
        low = np.maximum(0.8, minimum[indices])
        high = np.minimum(1.25, maximum[indices])
        draws.append((indices, rng.uniform(low, np.maximum(low, high))))
    return draws


def full_reintegration(trajectory, indices, factors):
    """(a): the whole stretched trajectory integrated from scratch (vectorised)."""
    controls = trajectory.controls.copy()
    durations = trajectory.durations.copy()
    controls[indices] /= factors[:, None]
    durations[indices] *= factors
    fresh = Trajectory.create(trajectory.system, trajectory.start_fibre, trajectory.start_base,
                              controls, durations, trajectory.substeps)
    return fresh.final_fibre.matrix()


def piecewise_reintegration(trajectory, indices, factors):
    """(b): one propagator call per piece, composing the results."""
    system = trajectory.system
    controls = trajectory.controls.copy()
    durations = trajectory.durations.copy()
    controls[indices] /= factors[:, None]
    durations[indices] *= factors
    substeps = trajectory.substeps
    fibre, base = trajectory.start_fibre, trajectory.start_base.copy()
    for i in range(trajectory.n_pieces):
        piece, _ = system.pieces(base[None], controls[i:i + 1], durations[i:i + 1],
                                 substeps[i:i + 1])
        fibre = fibre.compose(piece[0])
        base = base + controls[i] * durations[i]
    return fibre.matrix()


def cached(trajectory, indices, factors):
    """(c): eq. 8 with the trajectory's caches."""
    return trajectory.final_after_stretch(indices, factors)


def benchmark(name, pieces, repeat, seed):
    rng = np.random.default_rng([seed, SIZES.index(pieces), SYSTEMS.index(name)])
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=pieces, duration=(0.05, 1.2))
    # the caches are the point of (c) and (d): build them once, outside the timing
    trajectory.knots, trajectory.prepared, trajectory.knot_matrices  # noqa: B018
    draws = draw_stretches(trajectory, rng, repeat)
    slow_draws = draws[:max(3, repeat // 5)] if pieces > 100 else draws

    times = {
        "a": median_time(lambda i, c: full_reintegration(trajectory, i, c), draws),
        "b": median_time(lambda i, c: piecewise_reintegration(trajectory, i, c), slow_draws),
        "c": median_time(lambda i, c: cached(trajectory, i, c), draws),
    }
    indices = draws[0][0]
    model = StretchModel(trajectory, indices)
    factor_draws = [(d[1],) for d in draws]
    times["d"] = median_time(model.final, factor_draws)

    # same answer: compare every method with the stretched trajectory's final pose
    worst = {key: 0.0 for key in "abcd"}
    for i, c in draws[:10]:
        expected = trajectory.stretched(i, c).final_fibre.matrix()
        worst["a"] = max(worst["a"], np.abs(full_reintegration(trajectory, i, c) - expected).max())
        worst["c"] = max(worst["c"], np.abs(cached(trajectory, i, c) - expected).max())
    for i, c in slow_draws[:3]:
        expected = trajectory.stretched(i, c).final_fibre.matrix()
        got = piecewise_reintegration(trajectory, i, c)
        worst["b"] = max(worst["b"], np.abs(got - expected).max())
    for (c,) in factor_draws[:10]:
        expected = trajectory.stretched(indices, c).final_fibre.matrix()
        worst["d"] = max(worst["d"], np.abs(model.final(c) - expected).max())
    return times, worst, int(trajectory.substeps.sum()), len(slow_draws)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=50,
                        help="timed repetitions per method (median reported; default 50; "
                             "(b) on 1000 pieces uses a fifth of them, at least 3)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")

    header = (f"{'system':<7} {'pieces':>6} {'substeps':>8} {'(a) full':>11} {'(b) loop':>11} "
              f"{'(c) cached':>11} {'(d) model':>10} {'a/c':>7} {'b/c':>7} {'a/d':>7}  "
              f"{'max |c - stretched|':>19} {'max |a,b,d - ...|':>17}")
    print(f"median of {args.repeat} repetitions, times in microseconds, {STRETCHED} pieces "
          f"stretched\n")
    print(header)
    print("-" * len(header))
    started = time.perf_counter()
    for pieces in SIZES:
        for name in SYSTEMS:
            t, worst, substeps, _ = benchmark(name, pieces, args.repeat, args.seed)
            us = {k: 1e6 * v for k, v in t.items()}
            others = max(worst["a"], worst["b"], worst["d"])
            print(f"{name:<7} {pieces:>6} {substeps:>8} {us['a']:>11.1f} {us['b']:>11.1f} "
                  f"{us['c']:>11.1f} {us['d']:>10.1f} {t['a'] / t['c']:>7.1f} "
                  f"{t['b'] / t['c']:>7.1f} {t['a'] / t['d']:>7.1f}  {worst['c']:>19.2e} "
                  f"{others:>17.2e}")
            sys.stdout.flush()
    print(f"\n(a) Trajectory.create(...).final_fibre on the stretched pieces; (b) one "
          f"system.pieces call per piece;\n(c) trajectory.final_after_stretch (caches built "
          f"beforehand); (d) StretchModel.final, model built once.\n"
          f"total {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
