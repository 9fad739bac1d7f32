"""Closed-loop tracking (SPC feedback) against open loop, and cycle cost against plan length.

Seeded tracking problems like the paper's Segway runs (``generate.tracking_problem``: a
random 10-s plan, small obstacles beside it), each run closed and open loop under the
system's default disturbances with the same seed, in this process.  Prints per system the
marks of issue 19: the share of runs ending within 5 cm of the goal, the closed- and
open-loop median final position errors and their ratio, collisions, the median compute
time of a correction cycle (wall clock, and this process's processor time, which a busy
machine does not inflate), the replans, the closed loop's median final orientation error,
and how far the final model estimate is from the simulated truth (per parameter: median
and worst |estimate - true| over the runs); with
``--nominal`` also the closed loop without the online estimate (the nominal model in every
correction, the tracker before issue 19), same seeds, same process.  Then the median cycle
time against the plan's length.  ``--harder``: instead, the needle on harder scenes (issue
25, item 6): plans of 20-40 pieces among spheres 0.15-0.3 m beside the plan (centre to the
plan; the generator keeps those the plan clears) and a few oriented boxes 0.25-0.5 m beside
it, tolerance 0.05 m, default disturbances.

    python benchmarks/tracking.py [--problems 8] [--seeds 3] [--systems needle car segway]
                                  [--nominal] [--harder] [--position-horizon S]
                                  [--position-after N]
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np
from ompl import util as ou

from ompl_spc.app import generate
from ompl_spc.bridge.problem import load_problem
from ompl_spc.bridge.tracking import TrackingOptions, track
from ompl_spc.formats import parse_scene

WITHIN = 0.05  # m: the mark's "within 5 cm of the goal"


def problems_of(system, problems, pieces=20):
    return [load_problem(generate.tracking_problem(np.random.default_rng([k, 90]),
                                                   system=system, pieces=pieces))
            for k in range(problems)]


def harder_needle(k):
    """Harder needle scene ``k``: 20-40 pieces, 5-8 spheres 0.15-0.3 m beside the plan, 2-4
    oriented boxes 0.25-0.5 m beside it (each kept only if the plan clears it)."""
    rng = np.random.default_rng([k, 125])
    spec = generate.tracking_problem(rng, system="needle", pieces=int(rng.integers(20, 41)),
                                     obstacles=(5, 9), gap=(0.15, 0.3))
    problem = load_problem(spec)
    points = np.real(problem.plan.sample(0.05).fibre.translation)
    shapes = spec["scene"]["obstacles"]
    wanted = len(shapes) + int(rng.integers(2, 5))
    for _ in range(200):
        if len(shapes) >= wanted:
            break
        beside = points[rng.integers(int(0.2 * len(points)), int(0.9 * len(points)))]
        side = rng.normal(size=3)
        centre = beside + side / np.linalg.norm(side) * rng.uniform(0.25, 0.5)
        quaternion = rng.normal(size=4)
        box = {"type": "box", "center": centre.tolist(),
               "size": rng.uniform(0.1, 0.5, 3).tolist(),
               "orientation": (quaternion / np.linalg.norm(quaternion)).tolist()}
        if parse_scene(dict(spec["scene"], obstacles=shapes + [box]),
                       problem.system).trajectory_valid(problem.plan):
            shapes = shapes + [box]
    spec["scene"]["obstacles"] = shapes
    return load_problem(spec)


def runs(system, problems, seeds, nominal=False, pieces=20, family=None, options=None):
    """Per run: the closed-, open- (and with ``nominal`` nominal-model closed-) loop final
    errors, every cycle's time and work, collisions, replans and the final estimate's
    errors.  ``family``: a function of k giving problem k (default: ``problems_of``);
    ``options``: the closed loop's ``TrackingOptions`` (default: the defaults)."""
    out = defaultdict(list)
    scenes = (problems_of(system, problems, pieces) if family is None
              else [family(k) for k in range(problems)])
    for problem in scenes:
        for seed in range(seeds):
            result = track(problem, seed=seed, options=options)
            open_loop = track(problem, seed=seed, options=TrackingOptions(open_loop=True))
            out["closed"].append(result.errors.position)
            out["angle"].append(result.errors.orientation)
            out["open"].append(open_loop.errors.position)
            out["cycles"] += result.cycle_times
            out["cpu"] += result.cycle_cpu_times
            out["work"] += result.cycle_iterations
            out["collisions"].append(not result.collision_free)
            out["replans"].append(len(result.replan_log))
            for name, value in result.estimate.values.items():
                out["model " + name].append(abs(value - result.true_model[name]))
            if nominal:
                plain = track(problem, seed=seed, options=TrackingOptions(estimate=False))
                out["nominal"].append(plain.errors.position)
                out["nominal collisions"].append(not plain.collision_free)
    return {key: np.array(values) for key, values in out.items()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problems", type=int, default=8)
    parser.add_argument("--seeds", type=int, default=3, help="disturbance seeds a problem")
    parser.add_argument("--systems", nargs="+", default=["needle", "car", "segway"])
    parser.add_argument("--nominal", action="store_true",
                        help="also the closed loop without the online estimate")
    parser.add_argument("--no-lengths", action="store_true",
                        help="skip the cycle time against plan length")
    parser.add_argument("--harder", action="store_true",
                        help="only the needle on the harder scenes (harder_needle)")
    parser.add_argument("--position-horizon", type=float, default=None,
                        help="TrackingOptions.position_horizon, s (inf: anywhere)")
    parser.add_argument("--position-after", type=int, default=None,
                        help="TrackingOptions.position_after, failed cycles in a row")
    args = parser.parse_args()
    fallback = {key: value for key, value in (("position_horizon", args.position_horizon),
                                              ("position_after", args.position_after))
                if value is not None}
    options = TrackingOptions(**fallback)
    ou.setLogLevel(ou.LogLevel.LOG_WARN)  # replans print OMPL's info lines otherwise
    print(f"{'system':8s} {'runs':>5s} {'<= 5 cm':>8s} {'closed median':>14s} {'p90':>8s} "
          f"{'open median':>12s} {'open/closed':>12s} {'collisions':>11s} "
          f"{'cycle median':>13s} {'(cpu)':>9s} {'iterations':>11s} {'replans':>8s} "
          f"{'angle median':>13s}")
    results = {}
    family = harder_needle if args.harder else None
    for system in ["needle"] if args.harder else args.systems:
        r = results[system] = runs(system, args.problems, args.seeds, args.nominal,
                                   family=family, options=options)
        closed, opened = r["closed"], r["open"]
        print(f"{system:8s} {len(closed):5d} {100 * np.mean(closed <= WITHIN):7.0f}% "
              f"{np.median(closed):12.4f} m {np.percentile(closed, 90):6.3f} m "
              f"{np.median(opened):10.3f} m {np.median(opened) / np.median(closed):11.1f}x "
              f"{int(r['collisions'].sum()):11d} {1e3 * np.median(r['cycles']):10.1f} ms "
              f"{1e3 * np.median(r['cpu']):6.1f} ms {np.median(r['work']):11.0f} "
              f"{int(r['replans'].sum()):8d} {np.median(r['angle']):9.3f} rad", flush=True)
    print("\nfinal model estimate against the simulated truth, |estimate - true| over runs")
    for system, r in results.items():
        for key in sorted(k for k in r if k.startswith("model ")):
            print(f"  {system:8s} {key[6:]:16s} median {np.median(r[key]):.5f}  "
                  f"max {np.max(r[key]):.5f}")
    if args.nominal:
        print("\nclosed loop with the nominal model (no estimate), same runs")
        for system, r in results.items():
            plain = r["nominal"]
            ratio = np.median(r["open"]) / np.median(plain)
            print(f"  {system:8s} {100 * np.mean(plain <= WITHIN):4.0f}% within 5 cm, median "
                  f"{np.median(plain):.4f} m (open/closed {ratio:.1f}x), "
                  f"{int(r['nominal collisions'].sum())} collisions")
    if args.no_lengths or args.harder:
        return
    print("\ncycle time against plan length (segway, median over runs)")
    base = None
    for pieces in (10, 20, 40):
        cycles = runs("segway", max(2, args.problems // 3), 1, pieces=pieces)["cycles"]
        median = float(np.median(cycles))
        base = base or median
        print(f"  {pieces:3d} pieces ({pieces // 2:3d} s): {1e3 * median:7.2f} ms "
              f"({median / base:.2f}x the 10-piece plans)")


if __name__ == "__main__":
    main()
