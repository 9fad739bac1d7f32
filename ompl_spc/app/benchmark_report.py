"""What a benchmark campaign found: its runs read back from ``runs.jsonl`` (``RunTable``), a
summary table per planner, plots and a markdown page.

Per planner: the runs OMPL counts as solved, the verified-exact rate (our re-integration
and collision check at the problem's tolerance), the median time to a verified exact
solution (the time of its first exact path: OMPL's run time, but for an anytime run),
the median final error (the largest error the goal fixes, of the path the run returned)
and the median duration and length of the verified exact paths.  With an optimisation
objective the plots add the median best cost against time, from the database's
``progress`` table.  Words as in docs/formats.md, "Results: one vocabulary".
"""

from __future__ import annotations

import json
import math
from array import array
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import figures
from .files import write_text_atomically


# --- reading the runs ---------------------------------------------------------------------
def final_error(errors: dict | None) -> float:
    """The largest final error, inf without a path."""
    if errors is None:
        return float("inf")
    return max(e for e in errors.values() if e is not None)


@dataclass(frozen=True, slots=True)
class RunRow:
    """One run as the reports read it: its line of ``runs.jsonl`` flat (costs as
    ``path_duration`` and ``path_length``), in a ``RunTable`` without its trajectory unless
    it is its planner's best on its problem."""

    problem_name: str
    planner: str
    run: int
    seed: int
    solved: bool
    approximate: bool
    has_path: bool
    verified_exact: bool
    time: float
    errors: dict | None
    spc_calls: int
    tree_nodes: int
    trajectory: dict | None
    path_duration: float | None = None
    path_length: float | None = None
    time_to_exact: float | None = None
    first_exact: dict | None = None  # kept, like ``trajectory``, for the best run only

    @property
    def final_error(self) -> float:
        return final_error(self.errors)

    @classmethod
    def of(cls, run: dict) -> RunRow:
        """The row of one line of ``runs.jsonl``, with its paths."""
        costs = run["costs"] or {}
        return cls(*(run[k] for k in ("problem_name", "planner", "run", "seed", *FLAGS, "time",
                                      "errors", "spc_calls", "tree_nodes", "trajectory")),
                   costs.get("path_duration"), costs.get("path_length"),
                   run["time_to_exact"], run["first_exact"])


FLAGS = ("solved", "approximate", "has_path", "verified_exact")
ERRORS = ("position", "orientation", "base")
MEASURES = ("path_duration", "path_length", "time_to_exact")


def rank(verified_exact, path_duration, errors) -> tuple:
    """How good a run's path is (smaller is better): verified exact ones first, the
    shortest among them, then the smallest final error."""
    if verified_exact:
        return (0, path_duration or 0.0)
    return (1, final_error(errors))


class Best(NamedTuple):
    """A planner's best run on a problem so far."""

    index: int  # in the table
    score: tuple  # ``rank``
    trajectory: dict
    first_exact: dict | None


class RunTable:
    """The runs of ``runs.jsonl`` in columns (under 150 bytes a run), iterated as
    ``RunRow``s; of the trajectories only each planner's best on each problem (``rank``,
    the first on ties) is kept, with its first exact path when it has one."""

    def __init__(self, problem_names, planners):
        self.problem_names, self.planners = list(problem_names), list(planners)
        self._rank = {name: i for i, name in enumerate(self.problem_names)}
        self._column = {name: i for i, name in enumerate(self.planners)}
        self._columns = {name: array("q") for name in ("problem", "planner", "run", "seed",
                                                       "spc_calls", "tree_nodes", "flags")}
        self._columns.update({name: array("d") for name in ("time", *ERRORS, *MEASURES)})
        self._best: dict[tuple[int, int], Best] = {}

    @classmethod
    def read(cls, path, problem_names, planners) -> RunTable:
        table = cls(problem_names, planners)
        with open(path) as lines:
            for line in lines:
                table.add(json.loads(line))
        return table

    def add(self, run: dict):
        """One line of ``runs.jsonl``."""
        problem, planner = self._rank[run["problem_name"]], self._column[run["planner"]]
        key = (problem, planner)
        score = rank(run["verified_exact"], (run.get("costs") or {}).get("path_duration"),
                     run["errors"])
        if run["trajectory"] is not None and (key not in self._best
                                              or score < self._best[key].score):
            self._best[key] = Best(len(self), score, run["trajectory"], run.get("first_exact"))
        errors = run["errors"] or {}
        measures = {**(run.get("costs") or {}), "time_to_exact": run.get("time_to_exact")}
        values = {"problem": problem, "planner": planner,
                  "flags": sum(int(bool(run[k])) << i for i, k in enumerate(FLAGS)),
                  **{k: run[k] for k in ("run", "seed", "spc_calls", "tree_nodes", "time")},
                  **{k: math.nan if errors.get(k) is None else errors[k] for k in ERRORS},
                  **{k: math.nan if measures.get(k) is None else measures[k]
                     for k in MEASURES}}
        for name, column in self._columns.items():
            column.append(values[name])

    def __len__(self):
        return len(self._columns["time"])

    def __iter__(self):
        best = {b.index: (b.trajectory, b.first_exact) for b in self._best.values()}
        c = self._columns
        for i in range(len(self)):
            flags = c["flags"][i]
            errors = None if not flags >> FLAGS.index("has_path") & 1 else {
                k: None if math.isnan(c[k][i]) else c[k][i] for k in ERRORS}
            trajectory, first = best.get(i, (None, None))
            yield RunRow(self.problem_names[c["problem"][i]], self.planners[c["planner"][i]],
                         c["run"][i], c["seed"][i], *(bool(flags >> k & 1) for k in range(4)),
                         c["time"][i], errors, c["spc_calls"][i], c["tree_nodes"][i],
                         trajectory, *(None if math.isnan(c[k][i]) else c[k][i]
                                       for k in MEASURES), first)


# --- the summary --------------------------------------------------------------------------
@dataclass(frozen=True)
class PlannerSummary:
    planner: str
    runs: int
    solved: int  # OMPL's: exact by OMPL's goal test
    exact: int  # ours: verified exact
    median_time_to_exact: float | None  # s
    median_final_error: float | None  # over runs that returned a path
    median_duration: float | None = None  # s, of the verified exact paths
    median_length: float | None = None  # m, of the verified exact paths

    @property
    def rate(self) -> float:
        return self.exact / self.runs if self.runs else 0.0


@dataclass
class PlannerSamples:
    """What the summary and the plots read of one planner's runs."""

    runs: int = 0
    solved: int = 0
    exact: int = 0
    times: list = field(default_factory=list)  # time to exact, of the verified exact runs
    errors: list = field(default_factory=list)  # final error, of the runs with a path
    durations: list = field(default_factory=list)  # of the verified exact paths
    lengths: list = field(default_factory=list)


def planner_samples(records, planners) -> dict[str, PlannerSamples]:
    """One pass over the runs (a campaign may hold a million): per planner with runs, in
    the order of ``planners``."""
    out = {planner: PlannerSamples() for planner in planners}
    for r in records:
        mine = out.get(r.planner)
        if mine is None:
            continue
        mine.runs += 1
        mine.solved += r.solved
        mine.exact += r.verified_exact
        if r.has_path:
            mine.errors.append(r.final_error)
        if r.verified_exact:
            mine.times.append(time_to_exact(r))
            if r.path_duration is not None:
                mine.durations.append(r.path_duration)
            if r.path_length is not None:
                mine.lengths.append(r.path_length)
    return {planner: mine for planner, mine in out.items() if mine.runs}


def summarize(records, planners, samples=None) -> list[PlannerSummary]:
    samples = planner_samples(records, planners) if samples is None else samples
    return [PlannerSummary(planner, s.runs, s.solved, s.exact, _median(s.times),
                           _median(s.errors), _median(s.durations), _median(s.lengths))
            for planner, s in samples.items()]


def time_to_exact(record) -> float:
    """When a run's first verified exact path came (its run time, but for an anytime run)."""
    return record.time if record.time_to_exact is None else record.time_to_exact


def _median(values):
    return float(np.median(values)) if len(values) else None


def table(summaries) -> str:
    lines = [f"{'planner':12s} {'verified exact':>16s} {'solved (OMPL)':>13s} "
             f"{'median time to exact':>21s} {'median final error':>19s} "
             f"{'median duration':>16s} {'median length':>14s}"]
    for s in summaries:
        lines.append(f"{s.planner:12s} {f'{s.exact}/{s.runs} ({100 * s.rate:.0f}%)':>16s} "
                     f"{f'{s.solved}/{s.runs}':>13s} "
                     f"{_seconds(s.median_time_to_exact):>21s} "
                     f"{_number(s.median_final_error):>19s} "
                     f"{_seconds(s.median_duration, 1):>16s} "
                     f"{_metres(s.median_length):>14s}")
    return "\n".join(lines)


def markdown(summaries, command, figure_names, interrupted=False) -> str:
    rows = ["| planner | verified exact | solved (OMPL) | median time to exact | "
            "median final error | median duration | median length |",
            "|---|---|---|---|---|---|---|"]
    rows += [f"| {s.planner} | {s.exact}/{s.runs} ({100 * s.rate:.0f} %) | {s.solved}/{s.runs} | "
             f"{_seconds(s.median_time_to_exact)} | {_number(s.median_final_error)} | "
             f"{_seconds(s.median_duration, 1)} | {_metres(s.median_length)} |"
             for s in summaries]
    images = "\n".join(f"![{name}]({name})" for name in figure_names)
    note = ("Interrupted: these are the runs that finished; the plots were not drawn.\n\n"
            if interrupted else "")
    return (f"# Benchmark\n\n`{command}`\n\n" + note + "\n".join(rows) + "\n\n"
            "*verified exact*: the run's path, re-integrated from its controls, ends within "
            "the problem's tolerance of the goal and is collision free (column "
            "`verified_exact` of the database; OMPL's `correct solution` rejects every "
            "stretched path). *solved (OMPL)*: OMPL's `solved` column, an exact solution by "
            "OMPL's own goal test (an approximate path is not solved). *Time to exact*: "
            "OMPL's run time of the verified exact runs (an anytime run's: when its first "
            "exact path came, column `time_to_exact`). *Final error*: the largest error the "
            "goal fixes (position m, orientation rad, base) of the path a run returned. "
            "*Duration*, *length*: of the verified exact paths (columns `path_duration`, "
            "`path_length`; the length is the distance the robot travels).\n\n"
            + images + "\n")


def _seconds(value, digits=2):
    return "-" if value is None else f"{value:.{digits}f} s"


def _metres(value):
    return "-" if value is None else f"{value:.1f} m"


def _number(value):
    return "-" if value is None or not np.isfinite(value) else f"{value:.2g}"


def plots(records, planners, problems, out: Path, database=None) -> list[str]:
    """Rate, time to exact (box plot), final error (log scale), duration and length, cost
    against time (from ``database``'s progress table, when it has rows), and a solved
    problem with each planner's best path; returns the file names written into ``out``."""
    written = [figures.save(planners_figure(records, planners, problems, database),
                            out / "planners.png", dpi=100)]
    name, problem = _showcase(records, problems)
    if name is not None:
        objective = campaign_objective(database) if database is not None else None
        figure = paths_figure(records, name, problem, planners, among=len(problems),
                              objective=objective)
        written.append(figures.save(figure, out / f"paths-{name}.png", dpi=100))
    return [Path(w).name for w in written]


def planners_figure(records, planners, problems, database=None):
    """Panels over the planners: verified-exact rate, time to exact, final error, and the
    duration and length of the verified exact paths; then the median best cost against
    time when ``database`` has progress rows (else that panel is hidden: no empty box).  A
    planner with nothing to show in a box plot gets "n/a" in its place."""
    plt = figures.pyplot()
    samples = planner_samples(records, planners)
    summaries = summarize(records, planners, samples)
    names = list(samples)
    fig, grid = plt.subplots(2, 3, figsize=(15, 9.2), layout="constrained")
    axes = grid.ravel()
    ax = axes[0]
    bars = ax.bar(names, [100 * s.rate for s in summaries], color="C0")
    ax.bar_label(bars, labels=[f"{s.exact}/{s.runs}" for s in summaries], fontsize=8)
    ax.set_ylabel("verified exact runs [%]")
    ax.set_ylim(0, 105)
    ax.set_title("verified-exact rate")
    ax = axes[1]
    _boxes(ax, [samples[n].times for n in names], names)
    ax.set_ylabel("time to a verified exact solution [s]")
    ax.set_title("time to exact (verified exact runs)")
    ax = axes[2]
    errors = [samples[n].errors for n in names]
    floor = 1e-12
    _boxes(ax, [np.maximum(e, floor) for e in errors], names)
    if any(len(e) for e in errors):
        ax.set_yscale("log")
    tolerances = sorted({t for t in [_tolerance(p) for _, p in problems] if t})
    for t in tolerances:
        ax.axhline(t, color="C3", ls="--", lw=1, label=f"tolerance {t:g}")
    ax.set_ylabel("final error (largest of the goal's) [m, rad]")
    ax.set_title("final error of the returned path")
    if tolerances:
        ax.legend(fontsize=8)
    for ax, key, label in ((axes[3], "durations", "duration [s]"),
                           (axes[4], "lengths", "length [m]")):
        _boxes(ax, [getattr(samples[n], key) for n in names], names)
        ax.set_ylabel(f"{label} of the path")
        ax.set_title(f"{label.split()[0]} of the verified exact paths")
    for ax in axes[:5]:
        ax.tick_params(axis="x", rotation=30)
    _progress_panel(axes[5], database, names)
    return fig


def _progress_panel(ax, database, names):
    """Median best cost over the runs of each planner against time, from the progress
    table (OMPL's schema: ``time``, ``best_cost``; NULL before a first solution).  A run
    counts as inf before its first solution and keeps its last cost after it ends (a run
    that returned early is not dropped from the median), so each curve only falls.  Without
    rows (a campaign without ``--optimize``) the panel is hidden."""
    rows = progress_rows(database) if database is not None else []
    if not any(planner in names for planner, *_ in rows):
        ax.set_visible(False)
        return
    ax.set_title("best cost against time (median of runs)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("best cost (the objective's)")
    for k, name in enumerate(names):
        runs = {}
        for planner, run, t, c in rows:
            if planner == name:
                runs.setdefault(run, []).append((t, np.inf if c is None else c))
        if not runs:
            continue
        times = np.unique([t for series in runs.values() for t, _ in series])
        costs = []
        for series in runs.values():
            at, cost = np.array(sorted(series)).T
            index = np.searchsorted(at, times, side="right") - 1  # the last row at or before
            costs.append(np.where(index >= 0, cost[np.maximum(index, 0)], np.inf))
        median = np.median(costs, axis=0)
        finite = np.isfinite(median)
        ax.step(times[finite], median[finite], where="post", color=f"C{k}", label=name)
    ax.legend(fontsize=8)


def progress_rows(database) -> list[tuple]:
    """(planner, run id, time, best cost) of every progress row, as Planner Arena joins
    them."""
    import re
    import sqlite3

    with sqlite3.connect(database) as db:
        if "best_cost" not in {row[1] for row in db.execute("pragma table_info(progress)")}:
            return []
        rows = db.execute("select c.settings, p.runid, p.time, p.best_cost from progress p "
                          "join runs r on r.id = p.runid "
                          "join plannerConfigs c on c.id = r.plannerid")
        name = re.compile(r"ompl_spc_planner = (\S+)")  # our planner name, a common property
        return [(name.search(settings).group(1), run, t, c) for settings, run, t, c in rows
                if name.search(settings)]


def campaign_objective(database) -> str | None:
    """The optimisation objective the campaign's runs had ("duration", "length"), None
    without one: each planner's common property ``optimization_objective``."""
    import re
    import sqlite3

    with sqlite3.connect(database) as db:
        settings = [row[0] for row in db.execute("select settings from plannerConfigs")]
    found = {m.group(1) for text in settings
             for m in [re.search(r"optimization_objective = (\S+)", text)] if m}
    found.discard("None")
    return min(found) if found else None


def simplifies(planner) -> bool:
    """True for our planners, which shorten their exact path only under an objective
    (RRT-Correct's and the ``+spc`` ones); OMPL's own ignore it."""
    from ..bridge.planners import SETTABLE

    base = str(planner).split(":")[0]
    return base in SETTABLE or base.endswith("+spc")


def _boxes(ax, samples, names):
    """A box per planner; "n/a" where a planner has no sample (no y scale when none has)."""
    ax.boxplot([s if len(s) else [np.nan] for s in samples], tick_labels=names)
    for x, sample in enumerate(samples, 1):
        if not len(sample):
            figures.mark_empty(ax, x=x)
    if not any(len(s) for s in samples):
        ax.set_yticks([])


def _tolerance(problem):
    return problem.get("tolerance", 0.01) if isinstance(problem, dict) else None


def _showcase(records, problems):
    """The problem with the most verified exact runs (the first on ties)."""
    best, score = (None, None), -1
    for name, problem in problems:
        exact = sum(r.verified_exact for r in records if r.problem_name == name)
        if exact > score:
            best, score = (name, problem), exact
    return best


def paths_figure(records, name, problem_json, planners, among=1, objective=None):
    """Problem ``name`` once per planner, on the same extent (scene, bounds, every obstacle):
    the planner's best path of its runs (the shortest verified exact one, else the smallest
    final error), with the first exact path of an anytime run dashed, or "no path"; no
    path hides another.  The title says why this problem when it is one of ``among``
    (``_showcase``), and without an ``objective`` our planners' panels say their paths
    were not simplified (a long detour is then no fault of the figure's)."""
    from ..bridge.problem import load_problem
    from ..formats import parse_trajectory

    problem = load_problem(problem_json)
    best = {}
    for r in records:
        if r.problem_name == name and r.trajectory is not None:
            if r.planner not in best or _rank(r) < _rank(best[r.planner]):
                best[r.planner] = r
    paths = {p: parse_trajectory(best[p].trajectory) for p in planners if p in best}
    dim = len(problem.sampling_bounds[0])
    stack = np.vstack([figures.problem_extent(problem),
                       np.reshape(problem.start[0].translation, (-1, dim)),
                       np.reshape(problem.goal.position, (-1, dim))]
                      + [figures.positions(t)[0] for t in paths.values()])
    planar = problem.system.position_dim == 2
    rows = -(-len(planners) // 3)
    columns = -(-len(planners) // rows)
    panel = (4.2, 4.2 * figures.planar_aspect(stack) * 0.9 + 0.45) if planar else (4.6, 4.4)
    plt = figures.pyplot()
    fig = plt.figure(figsize=(panel[0] * columns, panel[1] * rows + 0.9), layout="constrained")
    for i, planner in enumerate(planners):
        ax = fig.add_subplot(rows, columns, i + 1, **({} if planar else {"projection": "3d"}))
        (figures.fit_planar if planar else figures.fit_spatial)(ax, stack, margin=0.03)
        if problem.scene is not None:
            figures.draw_scene(ax, problem.scene)
        else:
            figures.draw_bounds(ax, *problem.sampling_bounds, label="sampling bounds")
        if planner in paths:
            record = best[planner]
            exact = record.verified_exact
            if record.first_exact is not None:  # an anytime run: where it started from
                figures.draw_path(ax, parse_trajectory(record.first_exact), "first")
            figures.draw_path(ax, paths[planner], "solution" if exact else "corrected", lw=2.0,
                              label="best path, exact" if exact else "best path, approximate")
            verdict = "exact" if exact else f"error {record.final_error:.2g}"
            if exact and record.path_duration is not None:
                verdict += f", {record.path_duration:.1f} s"
            if objective is None and simplifies(planner):
                verdict += "\nnot simplified (run with --optimize)"
        else:
            figures.mark_empty(ax, "no path")
            verdict = "no path"
        figures.mark_start_goal(ax, problem.start[0].translation, problem.goal.position)
        ax.set_title(f"{planner}: {verdict}", fontsize=10)
    figures.figure_legend(fig, columns=7)
    which = f", of {among} problems the one with the most verified exact runs" \
        if among > 1 else ""
    fig.suptitle(f"{name}{which}: each planner's best path", fontsize=11)
    return fig


def _rank(record) -> tuple:
    return rank(record.verified_exact, record.path_duration, record.errors)


def write_report(campaign, planners, problems, out: Path, command: str) -> str:
    """Summary table (returned), plots and ``summary.md`` in ``out``; an interrupted
    campaign gets no plots (they take a second or more: Ctrl-C asks for a quick stop)."""
    summaries = summarize(campaign.records, planners)
    names = (plots(campaign.records, planners, problems, out, campaign.database)
             if len(campaign.records) and not campaign.interrupted else [])
    write_text_atomically(out / "summary.md", markdown(summaries, command, names,
                                                       campaign.interrupted))
    return table(summaries)
