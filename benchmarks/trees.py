"""One tree against two: ``rrt-correct`` and ``rrt-correct-bi`` on every shipped suite, the
same runs (``ompl-spc benchmark``'s campaign: seeds fixed by suite problem, planner and run
index), each path verified again (re-integrated, at the tolerance, collision free).

Prints a row per suite and planner: verified exact runs of all, the median time to the first
exact path (of the exact runs), the median duration and length of the exact paths, and the
median time with a miss counted as the budget; each run's line goes to stderr.  Times depend
on the machine and its load; a run that ends before its budget gives the same answer on any
machine.

    python benchmarks/trees.py [--suites a,b] [--runs 2] [--time 20] [--jobs 1] [--seed 0]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile

import numpy as np

from ompl_spc.app import suites
from ompl_spc.app.benchmark import run_campaign
from ompl_spc.app.benchmark_report import summarize, time_to_exact

PLANNERS = ("rrt-correct", "rrt-correct-bi")


def suite_rows(suite, runs, seconds, jobs, seed):
    """The summaries of one suite's campaign, and each planner's median time with a miss
    counted as ``seconds``."""
    problems = suites.problems(suite)
    with tempfile.TemporaryDirectory() as out:
        campaign = run_campaign(problems, list(PLANNERS), runs, seconds, out, seed, jobs,
                                on_run=lambda r: print(
                                    f"{suite} {r.planner} {r.problem_name} #{r.run}: "
                                    f"{'exact' if r.verified_exact else 'miss'} "
                                    f"{r.time:.1f} s", file=sys.stderr, flush=True))
        records = list(campaign.records)
    capped = {p: float(np.median([time_to_exact(r) if r.verified_exact else seconds
                                  for r in records if r.planner == p])) for p in PLANNERS}
    return summarize(records, PLANNERS), capped


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suites", default=",".join(suites.names()))
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--time", type=float, default=20.0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    print(f"commit {commit or '?'}, {args.runs} runs of {args.time:g} s a problem, seed "
          f"{args.seed}")
    print(f"{'suite':20s} {'planner':15s} {'exact':>8s} {'t first exact':>14s} "
          f"{'t (miss = budget)':>18s} {'duration':>9s} {'length':>8s}")
    for suite in args.suites.split(","):
        summaries, capped = suite_rows(suite, args.runs, args.time, args.jobs, args.seed)
        for s in summaries:
            print(f"{suite:20s} {s.planner:15s} {f'{s.exact}/{s.runs}':>8s} "
                  f"{_value(s.median_time_to_exact, 's'):>14s} "
                  f"{_value(capped[s.planner], 's'):>18s} "
                  f"{_value(s.median_duration, 's'):>9s} {_value(s.median_length, 'm'):>8s}",
                  flush=True)


def _value(value, unit):
    return "-" if value is None else f"{value:.1f} {unit}"


if __name__ == "__main__":
    main()
