"""RRT-Correct(-Bi) on dynobench's three second-order unicycle problems, beside the published
iDb-A* and SST* figures (issue 24, item 7).

Runs every scene of ``examples/suites/dynobench`` (and, with ``--variants``, the 24 generated
ones of ``examples/suites/dynobench-variants``) with each planner and ``--seeds`` seeds,
``--time`` seconds a run; re-verifies every returned path here (the controls re-integrated
with ``Trajectory.create``, the goal at the problem's tolerance, controls and base inside the
limits, ``scene.trajectory_valid``, and dynobench's weighted goal distance < 0.03) and prints
per scene and planner: exact runs, the median time to the first exact path (a run without
one counts as never), the median first cost (path duration, s) and, with ``--optimize
duration`` (anytime: plans on until ``--time``), the median final cost; ``--polish`` spends
what is left of ``--time`` after the planner returned (RRT-Correct-Bi returns after one
simplification of its first path) simplifying the path again, every result re-verified.

    python benchmarks/field.py [--seeds 5] [--time 30] [--variants] [--optimize duration]
                               [--planners rrt-correct-bi,rrt-correct] [--scenes kink_0,...]
                               [--polish] [--json FILE]

A progress line per run goes to stderr, the table to stdout.  The first run of a process
compiles numba's kernels: a short warm-up plan precedes the measured runs (``--no-warmup``
to leave it out).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from ompl import util as ou

import ompl_spc
from ompl_spc.bridge.planners import plan
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.formats.states import state_json

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "examples" / "suites" / "dynobench"
VARIANTS = ROOT / "examples" / "suites" / "dynobench-variants"

# Published figures: the iDb-A* results table (2024-08 revision; Ortiz-Haro, Hoenig,
# Hartmann, Toussaint, "iDb-A*: Iterative Search and Optimization for Optimal Kinodynamic
# Motion Planning", T-RO 2024; quimortiz.github.io/idbastar).  Per planner: (success
# rate, median time to the first solution s, first cost s, final cost s).
PUBLISHED = {
    "parallelpark_0": {"iDb-A*": (1.0, 0.1, 5.8, 5.8), "SST*": (1.0, 0.1, 25.5, 6.0),
                       "RRT*+TO": (1.0, 0.1, 5.7, 5.6)},
    "kink_0": {"iDb-A*": (1.0, 0.3, 17.7, 17.7), "SST*": (1.0, 0.5, 108.6, 36.1),
               "RRT*+TO": (1.0, 0.7, 34.1, 18.1)},
    "bugtrap_0": {"iDb-A*": (1.0, 0.8, 25.3, 25.0), "SST*": (1.0, 0.5, 90.2, 44.3),
                  "RRT*+TO": (0.8, 1.9, 48.9, 29.9)},
}
# issue 24's marks: median time to the first exact path per kind (s)
TIME_MARKS = {"parallelpark": 1.0, "kink": 2.0, "bugtrap": 3.0}
DYNOBENCH_WEIGHTS = (1.0, 0.5, 0.25, 0.25)  # |position|, |yaw|, |v|, |w| errors
DYNOBENCH_GOAL = 0.03


def kind_of(scene: str) -> str:
    return scene.split("_")[0]


def verify(problem, trajectory):
    """(exact, reason, dynobench goal distance) of ``trajectory`` re-integrated from its
    controls: starts at the problem's start, ends within the tolerance, keeps controls and
    base within the limits, and is collision free."""
    system = problem.system
    fresh = Trajectory.create(system, trajectory.start_fibre, trajectory.start_base,
                              trajectory.controls, trajectory.durations)
    start = state_json(system, *problem.start)
    began = state_json(system, fresh.start_fibre, fresh.start_base)
    if any(abs(began[k] - start[k]) > 1e-9 for k in start):
        return False, "does not start at the start", math.nan
    if np.any(fresh.durations < 0):
        return False, "a negative duration", math.nan
    low, high = system.limits.control_bounds()
    if fresh.n_pieces and (np.any(fresh.controls < low - 1e-9)
                           or np.any(fresh.controls > high + 1e-9)):
        return False, "controls outside the limits", math.nan
    low, high = system.limits.base_bounds()
    base, _ = fresh.base_checkpoints()
    if np.any(base < low - 1e-9) or np.any(base > high + 1e-9):
        return False, "base outside the limits", math.nan
    end = state_json(system, fresh.final_fibre, fresh.final_base)
    goal = state_json(system, problem.goal.fibre, problem.goal.base_from(
        system.limits.rest()))
    yaw = abs(math.remainder(end["theta"] - goal["theta"], math.tau))
    dyno = float(np.dot(DYNOBENCH_WEIGHTS, (math.hypot(end["x"] - goal["x"],
                                                       end["y"] - goal["y"]),
                                            yaw, abs(end["v"] - goal["v"]),
                                            abs(end["omega"] - goal["omega"]))))
    errors = problem.goal.errors(fresh.final_fibre, fresh.final_base)
    if not errors.within(problem.tolerance):
        return False, f"ends {errors.worst:.3g} from the goal", dyno
    if problem.scene is not None and not problem.scene.trajectory_valid(fresh):
        return False, "collides", dyno
    if dyno >= DYNOBENCH_GOAL:
        return False, f"dynobench goal distance {dyno:.3g}", dyno
    return True, "exact", dyno


def polish(problem, trajectory, seconds, objective, seed):
    """``trajectory`` simplified again and again (a new seed each time) for ``seconds``:
    the cheapest exact result (re-verified here) and the number of simplifications."""
    from ompl_spc.correction import simplify

    deadline = time.perf_counter() + seconds
    best, cost, rounds = trajectory, trajectory.duration, 0
    while time.perf_counter() < deadline - 0.05:
        rounds += 1
        result = simplify(best, problem.goal, problem.tolerance, scene=problem.scene,
                          objective=objective, max_iterations=None,
                          time_limit=max(deadline - time.perf_counter(), 0.05),
                          seed=seed * 1000 + rounds)
        if result.success and result.trajectory.duration < cost - 1e-9 \
                and verify(problem, result.trajectory)[0]:
            best, cost = result.trajectory, result.trajectory.duration
    return best, rounds


def run(path: Path, planner: str, seed: int, seconds: float, objective, polished=False):
    """One run: a dict of what was measured."""
    problem = ompl_spc.load_problem(path)
    began = time.perf_counter()
    result = plan(problem, planner, seconds, objective=objective, seed=seed)
    out = {"scene": path.stem, "planner": planner, "seed": seed, "time_s": result.time_s,
           "solved": bool(result.solved), "has_path": result.has_path, "exact": False,
           "first_time": None, "first_cost": None, "final_cost": None, "reason": "no path",
           "dynobench_goal": None, "pieces": None}
    if not result.has_path:
        return out
    exact, reason, dyno = verify(problem, result.trajectory)
    out.update(exact=exact, reason=reason, dynobench_goal=dyno,
               pieces=int(result.trajectory.n_pieces))
    if not exact:
        return out
    duration = result.trajectory.duration
    if objective is None:
        out.update(first_time=result.time_s, first_cost=duration)
    else:
        improvements = list(result.improvements)
        first_time, first_cost = improvements[0] if improvements else (result.time_s,
                                                                         duration)
        out.update(first_time=first_time, first_cost=first_cost, final_cost=duration,
                   improvements=improvements)
        left = seconds - (time.perf_counter() - began)
        if polished and left > 0.1:
            best, rounds = polish(problem, result.trajectory, left, objective, seed)
            out.update(planner_final_cost=duration, final_cost=best.duration,
                       polish_rounds=rounds, time_s=time.perf_counter() - began)
    return out


def warm_up(planner):
    """A short plan on the park, so numba's compilation is not in the first measured run."""
    problem = ompl_spc.load_problem(SUITE / "parallelpark_0.json")
    began = time.perf_counter()
    plan(problem, planner, 3.0, seed=12345)
    return time.perf_counter() - began


def median_time(runs, seconds):
    """Median time to the first exact path, a run without one counted as never (inf)."""
    times = sorted(r["first_time"] if r["exact"] else math.inf for r in runs)
    return statistics.median(times) if times else math.nan


def median_of(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def fmt(value, digits=1, width=6):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return f"{'-':>{width}s}"
    if math.isinf(value):
        return f"{'never':>{width}s}"
    return f"{value:{width}.{digits}f}"


def published(scene, name):
    p = PUBLISHED.get(scene, {}).get(name)
    return "-" if p is None else f"{p[0]:.1f} / {p[1]:.1f} / {p[2]:.1f} / {p[3]:.1f}"


def summary(runs, scenes, planners, seconds, objective):
    lines = []
    anytime = objective is not None
    pw = max(15, *(len(p) for p in planners))
    head = (f"{'scene':16s} {'planner':{pw}s} {'exact':>6s} {'t_first':>8s} {'(mark)':>6s} "
            f"{'cost1':>6s} {'x iDb':>6s}")
    if anytime:
        head += f" {'final':>6s} {'x iDb':>6s}"
    head += f"  {'iDb-A* p/t/c1/cf':>24s}  {'SST* p/t/c1/cf':>24s}"
    lines += [head, "-" * len(head)]
    for scene in scenes:
        for planner in planners:
            mine = [r for r in runs if r["scene"] == scene and r["planner"] == planner]
            if not mine:
                continue
            exact = sum(r["exact"] for r in mine)
            t = median_time(mine, seconds)
            c1 = median_of([r["first_cost"] for r in mine])
            ref = PUBLISHED.get(scene, {}).get("iDb-A*")
            ratio1 = c1 / ref[2] if c1 is not None and ref else None
            line = (f"{scene:16s} {planner:{pw}s} {exact:>3d}/{len(mine):<2d} {fmt(t, 2, 8)} "
                    f"{fmt(TIME_MARKS.get(kind_of(scene)), 1)} {fmt(c1)} {fmt(ratio1, 2)}")
            if anytime:
                cf = median_of([r["final_cost"] for r in mine])
                ratio_f = cf / ref[3] if cf is not None and ref else None
                line += f" {fmt(cf)} {fmt(ratio_f, 2)}"
            line += f"  {published(scene, 'iDb-A*'):>24s}  {published(scene, 'SST*'):>24s}"
            lines.append(line)
    return "\n".join(lines)


def kind_summary(runs, planners, objective):
    """Per kind of the variants: exact runs, median time and cost over all its scenes."""
    pw = max(15, *(len(p) for p in planners))
    lines = [f"{'kind':14s} {'planner':{pw}s} {'exact':>7s} {'t_first':>8s} {'(mark)':>6s} "
             f"{'cost1':>6s}" + (f" {'final':>6s}" if objective else "")]
    for kind in TIME_MARKS:
        for planner in planners:
            mine = [r for r in runs if kind_of(r["scene"]) == kind and r["planner"] == planner]
            if not mine:
                continue
            line = (f"{kind:14s} {planner:{pw}s} {sum(r['exact'] for r in mine):>3d}/"
                    f"{len(mine):<3d} {fmt(median_time(mine, 0), 2, 8)} "
                    f"{fmt(TIME_MARKS[kind], 1)} {fmt(median_of([r['first_cost'] for r in mine]))}")
            if objective:
                line += f" {fmt(median_of([r['final_cost'] for r in mine]))}"
            lines.append(line)
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5, help="runs per scene and planner")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--time", type=float, default=30.0, help="seconds per run")
    parser.add_argument("--planners", default="rrt-correct-bi,rrt-correct")
    parser.add_argument("--scenes", default=None,
                        help="comma-separated scene names (default: all of the suite)")
    parser.add_argument("--variants", action="store_true",
                        help="also the generated variants (examples/suites/dynobench-variants)")
    parser.add_argument("--optimize", choices=("duration", "length"), default=None,
                        help="anytime: plan until --time, report the final cost too")
    parser.add_argument("--polish", action="store_true",
                        help="with --optimize: spend what is left of --time (RRT-Correct-Bi "
                             "returns after one simplification) simplifying the path again")
    parser.add_argument("--json", type=Path, default=None, help="write every run here")
    parser.add_argument("--no-warmup", action="store_true")
    args = parser.parse_args()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)

    paths = sorted(SUITE.glob("*.json"), key=lambda p: list(PUBLISHED).index(p.stem)
                   if p.stem in PUBLISHED else 99)
    if args.variants:
        paths += sorted(VARIANTS.glob("*.json"))
    if args.scenes:
        wanted = args.scenes.split(",")
        paths = [p for p in paths if p.stem in wanted]
        missing = set(wanted) - {p.stem for p in paths}
        if missing:
            parser.error(f"--scenes: no scene {', '.join(sorted(missing))}")
    planners = args.planners.split(",")
    if args.polish and not args.optimize:
        parser.error("--polish needs --optimize")
    if not args.no_warmup:
        print(f"warm-up: {warm_up(planners[0]):.1f} s", file=sys.stderr, flush=True)

    runs = []
    began = time.perf_counter()
    for path in paths:
        for planner in planners:
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                r = run(path, planner, seed, args.time, args.optimize, args.polish)
                runs.append(r)
                first = (f"first {r['first_time']:.2f} s cost {r['first_cost']:.1f}"
                         if r["exact"] else r["reason"])
                final = f" final {r['final_cost']:.1f}" if r.get("final_cost") else ""
                print(f"[{time.perf_counter() - began:7.1f}s] {path.stem} {planner} seed {seed}:"
                      f" {'exact' if r['exact'] else 'NOT exact'}, {first}{final} "
                      f"(run {r['time_s']:.1f} s)", file=sys.stderr, flush=True)
                if args.json is not None:
                    args.json.write_text(json.dumps(runs, indent=1) + "\n")

    print(f"# benchmarks/field.py --seeds {args.seeds} --time {args.time:g}"
          + (f" --optimize {args.optimize}" if args.optimize else "")
          + (" --polish" if args.polish else "")
          + (" --variants" if args.variants else ""))
    print("# exact: verified exact runs / runs; t_first: median s to the first exact path "
          "(a run without one: never); cost1 / final: median duration s of the first / final "
          "exact path; x iDb: ratio to iDb-A*'s; published: success / time s / first cost s / "
          "final cost s")
    scenes = [p.stem for p in paths]
    suite = [s for s in scenes if s in PUBLISHED]
    print(summary(runs, suite, planners, args.time, args.optimize))
    if args.variants:
        print()
        print(summary(runs, [s for s in scenes if s not in PUBLISHED], planners, args.time,
                      args.optimize))
        print()
        print(kind_summary([r for r in runs if r["scene"] not in PUBLISHED], planners,
                           args.optimize))


if __name__ == "__main__":
    main()
