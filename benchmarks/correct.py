"""Correction benchmark: success rate and time per system, for both solvers and a baseline.

The baseline is what a user would otherwise write: least-squares shooting over the stretch
factors of all pieces (scipy's bounded trust-region least squares, finite-difference
Jacobian), re-integrating the whole trajectory for every evaluation.  All methods run in
this one process on the same problems; the script prints ratios against the baseline and
the cost of correcting 10-, 100- and 1000-piece trajectories.

    python benchmarks/correct.py [--problems FILE.jsonl ...] [--limit N] [--generated N]
    python benchmarks/correct.py --compare REV [--problems ...] [--repeat N]

By default the example problems of ``examples/`` (free and with obstacles).  ``--compare``
runs the Newton corrections of this tree and of git revision REV in this one process,
problem by problem in turn, and prints each system's median of the fastest of ``--repeat``
runs in CPU time (a shared machine's load touches both alike) and their ratio.
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ompl_spc.app.generate import perturbed_goal, random_trajectory, system_by_name
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.correction import CorrectionOptions, SolverOptions, correct, verify
from ompl_spc.correction.residual import GoalResidual
from ompl_spc.formats import parse_correction_problem

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def shooting_baseline(trajectory, goal, tolerance):
    """Least squares over all stretch factors, full re-integration per evaluation."""
    start = time.perf_counter()
    error = GoalResidual.of(goal)
    low, high = trajectory.stretch_bounds()
    low, high = np.maximum(low, 1e-3), np.minimum(high, 10.0)

    def simulate(c):
        return Trajectory.create(trajectory.system, trajectory.start_fibre,
                                 trajectory.start_base, trajectory.controls / c[:, None],
                                 trajectory.durations * c)

    def residual(c):
        return error.residual(simulate(c).final_fibre.matrix())

    x0 = np.clip(np.ones(trajectory.n_pieces), low * 1.0001, high)
    fit = least_squares(residual, x0, bounds=(low, np.maximum(high, low * 1.0002)),
                        method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    ok = verify(trajectory, simulate(fit.x), goal, tolerance).ok
    return ok, time.perf_counter() - start


def run_spc(method):
    def run(problem):
        result = correct(problem.trajectory, problem.goal, problem.tolerance,
                         options=CorrectionOptions(SolverOptions(method=method)),
                         scene=problem.scene, original=problem.original)
        return result.success, result.time_s
    return run


def table(problems, methods):
    stats = defaultdict(lambda: defaultdict(list))
    for problem in problems:
        name = problem.trajectory.system.name
        for label, run in methods.items():
            stats[name][label].append(run(problem))
    rows = []
    for name, per_method in stats.items():
        base = per_method.get("shooting baseline")
        base_median = np.median([t for _, t in base]) if base else None
        for label, runs in per_method.items():
            ok = np.mean([s for s, _ in runs])
            times = np.array([t for _, t in runs]) * 1e3
            ratio = f"{base_median * 1e3 / np.median(times):8.1f}x" if base else ""
            rows.append(f"{name:8s} {label:18s} {len(runs):4d} {100 * ok:7.1f}% "
                        f"{np.median(times):9.2f} {np.percentile(times, 90):9.2f} {ratio}")
    print(f"{'system':8s} {'method':18s} {'n':>4s} {'success':>8s} {'median ms':>9s} "
          f"{'p90 ms':>9s} {'speed-up vs baseline (median)':>10s}")
    print("\n".join(rows))


def scaling(repeat=5):
    """Correction time against trajectory length, same perturbation size."""
    print("\ncorrection time against trajectory length (car, 3 stretched pieces perturbed)")
    rng = np.random.default_rng(0)
    system = system_by_name("car")
    medians = {}
    for pieces in (10, 100, 1000):
        times = []
        for _ in range(repeat):
            trajectory = random_trajectory(system, rng, pieces=pieces, duration=(0.5, 0.5))
            goal, _, _ = perturbed_goal(trajectory, rng, count=3, factors=(0.8, 1.25))
            result = correct(trajectory, goal, 1e-3)
            times.append(result.time_s if result.success else np.nan)
        medians[pieces] = np.nanmedian(times)
        print(f"  {pieces:5d} pieces: median {1e3 * medians[pieces]:7.2f} ms "
              f"({np.sum(np.isfinite(times))}/{repeat} solved)")
    print(f"  1000-piece / 10-piece cost: {medians[1000] / medians[10]:.2f}x")


def harder(count):
    """Generated problems harder than the example set: 6-20 pieces of 0.2-1 s, 1-6 of them
    stretched by 0.3-3 (SPC is not told which); Newton only."""
    print(f"\ngenerated harder problems ({count} per system; 1-6 pieces stretched by 0.3-3)")
    for name in ("car", "segway", "needle"):
        runs = []
        for seed in range(count):
            rng = np.random.default_rng([seed, 77])
            system = system_by_name(name, rng)
            trajectory = random_trajectory(system, rng, pieces=int(rng.integers(6, 21)),
                                           duration=(0.2, 1.0))
            goal, _, _ = perturbed_goal(trajectory, rng, count=int(rng.integers(1, 7)),
                                        factors=(0.3, 3.0))
            result = correct(trajectory, goal, 1e-3)
            runs.append((result.success, result.time_s))
        times = np.array([t for _, t in runs]) * 1e3
        print(f"  {name:8s} success {100 * np.mean([s for s, _ in runs]):5.1f}%  median "
              f"{np.median(times):7.2f} ms  p90 {np.percentile(times, 90):7.2f} ms")


def revision(rev, folder):
    """The package at git revision ``rev`` importable as ``ompl_spc_rev`` from ``folder``."""
    root = Path(__file__).resolve().parents[1]
    archive = subprocess.run(["git", "archive", "--format=tar", rev, "ompl_spc"], cwd=root,
                             check=True, capture_output=True).stdout
    with tempfile.TemporaryFile() as tar:
        tar.write(archive)
        tar.seek(0)
        with tarfile.open(fileobj=tar) as files:
            files.extractall(folder, filter="data")
    package = Path(folder) / "ompl_spc_rev"
    (Path(folder) / "ompl_spc").rename(package)
    for source in package.rglob("*.py"):
        text = source.read_text()
        source.write_text(re.sub(r"\bompl_spc(?=[. ]|$)", "ompl_spc_rev", text, flags=re.M))
    sys.path.insert(0, str(folder))
    return importlib.import_module("ompl_spc_rev.correction"), \
        importlib.import_module("ompl_spc_rev.formats")


def compare(rev, paths, limit, repeat):
    """Median CPU ms per system of this tree's corrections and of revision ``rev``'s."""
    from ompl_spc import correction, formats

    with tempfile.TemporaryDirectory() as folder:
        versions = {rev: revision(rev, folder), "this tree": (correction, formats)}
        for path in paths:
            records = [json.loads(line) for line in path.read_text().splitlines()[:limit]
                       if line.strip()]
            runs = {}
            for label, (module, parse) in versions.items():
                problems = [parse.parse_correction_problem(r) for r in records]
                for p in problems:  # compiled kernels and caches warm before timing
                    module.correct(p.trajectory, p.goal, p.tolerance, scene=p.scene,
                                   original=p.original)
                runs[label] = (module, problems, np.full(len(records), np.inf), [])
            for round_ in range(repeat):
                for i in range(len(records)):
                    for module, problems, best, solved in runs.values():
                        p = problems[i]
                        start = time.process_time()
                        result = module.correct(p.trajectory, p.goal, p.tolerance,
                                                scene=p.scene, original=p.original)
                        best[i] = min(best[i], time.process_time() - start)
                        if not round_:
                            solved.append(result.success)
            names = np.array([r["trajectory"]["system"] for r in records])
            print(f"\n{path.name}: median CPU ms (fastest of {repeat} runs per problem)")
            for name in dict.fromkeys(names):
                cells = [(1e3 * np.median(best[names == name]),
                          np.mean(np.array(solved)[names == name]))
                         for _, _, best, solved in runs.values()]
                (old, old_ok), (new, new_ok) = cells
                print(f"  {name:8s} {rev} {old:8.2f} ({old_ok:.0%} solved)  this tree "
                      f"{new:8.2f} ({new_ok:.0%})  {old / new:5.2f}x")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--problems", nargs="*", type=Path,
                        default=[EXAMPLES / "correct_free.jsonl",
                                 EXAMPLES / "correct_obstacles.jsonl"])
    parser.add_argument("--limit", type=int, default=None, help="problems per file")
    parser.add_argument("--no-baseline", action="store_true")
    parser.add_argument("--generated", type=int, default=0, metavar="N",
                        help="also N generated harder problems per system")
    parser.add_argument("--compare", metavar="REV", help="against git revision REV instead")
    parser.add_argument("--repeat", type=int, default=5, help="runs per problem (--compare)")
    args = parser.parse_args()
    if args.compare:
        compare(args.compare, args.problems, args.limit, args.repeat)
        return
    for path in args.problems:
        lines = path.read_text().splitlines()[:args.limit]
        problems = [parse_correction_problem(json.loads(line)) for line in lines if line.strip()]
        methods = {"spc newton": run_spc("newton"), "spc cg": run_spc("cg")}
        if not args.no_baseline and all(p.scene is None for p in problems):
            methods["shooting baseline"] = lambda p: shooting_baseline(p.trajectory,
                                                                       p.goal, p.tolerance)
        print(f"\n{path.name}: {len(problems)} problems")
        table(problems, methods)
    scaling()
    if args.generated:
        harder(args.generated)


if __name__ == "__main__":
    main()
