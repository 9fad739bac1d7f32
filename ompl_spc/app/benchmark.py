"""``ompl-spc benchmark``: campaigns of ``ompl.tools.Benchmark`` runs, on one machine or a
Dask cluster, with our own verification of every run.

Every run is one task: a fresh ``SimpleSetup`` and planner in a one-run ``Benchmark``,
seeded from (campaign seed, problem, planner, run index).  OMPL cannot reseed between
the runs of one ``Benchmark``, so this is what makes ``--jobs 1``, ``--jobs 4`` and a
cluster give the same runs.  Each run's path is re-integrated and collision-checked
(``Problem.check``) and the verdict added to OMPL's run record (``verified_exact`` and the
other columns of ``RUN_COLUMNS``), since OMPL's own ``correct solution`` re-propagates in
whole steps and rejects every stretched path.

Memory stays flat in the number of runs: tasks are made as they are started, at most
``IN_FLIGHT_PER_JOB`` per worker wait in the queue, and each finished run goes to disk at
once (its line to ``runs.jsonl``, its OMPL log to a spool file of its problem), in campaign
order: a run that finishes early waits in memory for the runs before it, at most
``REORDER_WINDOW`` of them.  At the end the spooled runs of a problem are merged into one
OMPL log (one experiment), all logs into one SQLite database by OMPL's
``readBenchmarkLog``, and the summary is read back from ``runs.jsonl``.
"""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import queue
import shutil
import signal
import tempfile
import time
import uuid
import zlib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..core.errors import InputError
from . import benchmark_log

if TYPE_CHECKING:
    from .benchmark_report import RunTable

DEFAULT_PLANNERS = ("rrt-correct", "rrt-correct-bi", "rrt", "kpiece", "est", "rrt+spc",
                    "kpiece+spc")
MAX_MEMORY_MB = 4096.0
MAX_RUNS = 100_000  # --runs: runs of one planner on one problem
MAX_CAMPAIGN_RUNS = 1_000_000  # runs in all: runs.jsonl alone then takes a few GB
IN_FLIGHT_PER_JOB = 2  # tasks handed to a worker ahead of time: it never waits for one
REORDER_WINDOW = 1_000  # finished runs held back, at most, until the runs before them end
POLL = 0.05  # s between looks at the stop condition while runs are running
RUN_COLUMNS = {  # added to OMPL's per-run properties
    "verified_exact": "BOOLEAN", "final_position_error": "REAL",
    "final_orientation_error": "REAL", "final_base_error": "REAL", "spc_calls": "INTEGER",
    "tree_nodes": "INTEGER", "seed": "INTEGER", "run_index": "INTEGER",
    "path_duration": "REAL", "path_length": "REAL", "time_to_exact": "REAL",
}
PROGRESS = ("time REAL", "best cost REAL")  # OMPL's progress properties of a run


@dataclass(frozen=True)
class RunKey:
    """Which run: fixed before it runs, wherever it runs."""

    problem_name: str
    planner: str
    run: int
    seed: int


@dataclass(frozen=True)
class Task:
    key: RunKey
    problem: dict  # planning problem JSON: what a cluster worker needs, nothing more
    time_limit: float
    objective: str | None = None  # "duration" or "length": the setup's optimisation objective


@dataclass(frozen=True)
class Verdict:
    """What OMPL and our check said of a run (docs/formats.md, "Results: one vocabulary")."""

    solved: bool  # OMPL: an exact solution, by OMPL's goal test
    approximate: bool  # OMPL: the planner returned an approximate path
    verified_exact: bool  # ours: re-integrated, at the tolerance, collision free
    time: float  # OMPL's "time" of the run, s
    time_to_exact: float | None = None  # s to the first verified exact path


@dataclass(frozen=True)
class ReturnedPath:
    """The path a run returned, as our check measured it."""

    trajectory: dict
    errors: dict  # final position, orientation and base errors
    costs: dict  # path_duration and path_length


@dataclass(frozen=True)
class PlannerWork:
    """What our planners report of their work; OMPL's C++ planners only their tree."""

    spc_calls: int = 0
    tree_nodes: int | None = None  # None: OMPL counts the tree of a C++ planner
    improvements: list | None = None  # (s, cost) of each better exact path, with an objective
    first_exact: dict | None = None  # an anytime run's first exact path


@dataclass(frozen=True)
class RunRecord:
    """One run as we saw it; ``log`` is OMPL's log of it, with our columns added."""

    key: RunKey
    verdict: Verdict
    path: ReturnedPath | None  # None: no path returned
    work: PlannerWork
    log: str

    def line(self) -> dict:
        """The run's line of ``runs.jsonl`` (docs/formats.md): every field but the log."""
        k, v, p, w = self.key, self.verdict, self.path, self.work
        return {"problem_name": k.problem_name, "planner": k.planner, "run": k.run,
                "seed": k.seed, "solved": v.solved, "approximate": v.approximate,
                "has_path": p is not None, "verified_exact": v.verified_exact, "time": v.time,
                "errors": p and p.errors, "spc_calls": w.spc_calls,
                "tree_nodes": w.tree_nodes, "trajectory": p and p.trajectory,
                "costs": p and p.costs, "time_to_exact": v.time_to_exact,
                "improvements": w.improvements, "first_exact": w.first_exact}


def run_seed(base: int, problem_name: str, planner: str, run: int) -> int:
    """OMPL's seed of one run: fixed by what the run is, not by where or when it runs."""
    words = [base, zlib.crc32(problem_name.encode()), zlib.crc32(planner.encode()), run]
    return int(np.random.SeedSequence(words).generate_state(1)[0]) + 1  # OMPL refuses 0


def campaign_size(problems, planners, runs) -> int:
    return len(problems) * len(planners) * runs


def iter_tasks(problems, planners, runs, time_limit, seed, objective=None):
    """The campaign's tasks in campaign order (problem, run, planner), made one at a time."""
    for name, problem in problems:
        for run in range(runs):
            for planner in planners:
                key = RunKey(name, planner, run, run_seed(seed, name, planner, run))
                yield Task(key, problem, time_limit, objective)


# --- one run ------------------------------------------------------------------------------
def run_task(task: Task) -> RunRecord:
    """One run in a fresh one-run ``ompl.tools.Benchmark`` (in whatever process runs it)."""
    from ompl import tools as ot
    from ompl import util as ou

    from ..bridge.objectives import make_objective
    from ..bridge.planners import make_planner
    from ..bridge.problem import parse_problem

    key = task.key
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # quiet, and no "already seeded" complaint
    ou.RNG.setSeed(key.seed)
    problem = parse_problem(task.problem)
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    if task.objective is not None:
        ss.setOptimizationObjective(make_objective(si, task.objective))
    planner = make_planner(key.planner, si)
    bench = ot.Benchmark(ss, key.problem_name)
    bench.addPlanner(planner)
    for name, kind, value in _experiment_properties(problem):
        bench.addExperimentParameter(name, kind, value)
    seen = []
    bench.setPostRunEvent(lambda p, _: seen.append(_after_run(p, problem)))
    request = ot.Request(task.time_limit, MAX_MEMORY_MB, 1)
    request.displayProgress = False
    request.saveConsoleOutput = False
    request.simplify = False
    bench.benchmark(request)
    block = bench.getRecordedExperimentData().planners[0]
    run = block.runs[0]
    path, exact, work = seen[0]
    if work.tree_nodes is None:  # a C++ planner: OMPL counted its tree
        work = replace(work, tree_nodes=int(float(run["graph states INTEGER"] or 0)))
    else:  # Python planners report no planner data to OMPL
        run["graph states INTEGER"] = str(work.tree_nodes)
    time_s = float(run["time REAL"] or task.time_limit)
    # OMPL's C++ control planners record no progress; ours do when they optimise
    if task.objective is None:
        work = replace(work, improvements=None)
    improvements = work.improvements
    time_to_exact = None
    if exact:  # an anytime run has its first exact path long before its end
        time_to_exact = improvements[0][0] if improvements else time_s
    errors = {"position": None, "orientation": None, "base": None} if path is None \
        else path.errors
    values = {"verified_exact": int(exact), "spc_calls": work.spc_calls,
              "tree_nodes": work.tree_nodes, "seed": key.seed, "run_index": key.run,
              "time_to_exact": time_to_exact,
              **{f"final_{k}_error": v for k, v in errors.items()},
              **({"path_duration": None, "path_length": None} if path is None
                 else path.costs)}
    for name, kind in RUN_COLUMNS.items():
        value = values[name]
        run[f"{name} {kind}"] = "" if value is None else \
            repr(float(value)) if kind == "REAL" else str(value)
    block.common["ompl_spc_planner"] = key.planner
    block.common["optimization_objective"] = str(task.objective)
    for name, value in getattr(planner, "settings", dict)().items():
        block.common[name] = str(value)
    with tempfile.TemporaryDirectory() as folder:
        log_path = Path(folder) / "run.log"
        bench.saveResultsToFile(str(log_path))
        log = log_path.read_text()
    if improvements is not None:
        log = benchmark_log.with_progress(log, PROGRESS, progress_rows(
            improvements, time_s, request.timeBetweenUpdates))
    solved, approximate = (run[f"{name} BOOLEAN"] == "1"
                           for name in ("solved", "approximate solution"))
    del bench  # C++ holds the event callable: release it inside this scope
    return RunRecord(key, Verdict(solved, approximate, exact, time_s, time_to_exact), path,
                     work, log)


def progress_rows(improvements, run_time, step):
    """OMPL's progress series of a run: (time, best cost) every ``step`` s up to the run's
    end, as Benchmark samples a planner's progress properties; the best cost is inf
    until the first exact path (readBenchmarkLog stores NULL)."""
    count = max(1, int(math.floor(run_time / step + 1e-9)))
    times = [step * (k + 1) for k in range(count)]
    if times[-1] < run_time:
        times.append(run_time)
    rows, best, found = [], math.inf, 0
    for t in times:
        while found < len(improvements) and improvements[found][0] <= t:
            best = min(best, improvements[found][1])
            found += 1
        rows.append((t, best))
    return rows


def _experiment_properties(problem):
    scene = problem.scene
    return [("system", "TEXT", problem.system.name),
            ("tolerance", "REAL", repr(problem.tolerance)),
            ("obstacles", "INTEGER", str(0 if scene is None else len(scene.obstacles))),
            ("point_goal", "BOOLEAN", str(int(not problem.goal.fixes_orientation)))]


class RunFindings(NamedTuple):
    """What a run left, read before the next ``clear()``."""

    path: ReturnedPath | None
    exact: bool  # our check of ``path``
    work: PlannerWork


def _after_run(planner, problem) -> RunFindings:
    """Our check of the run's path and the tree statistics of our planners."""
    from ..bridge.spaces import path_to_trajectory
    from ..formats import trajectory_json
    from ..formats.problems import path_costs

    work = PlannerWork()
    if hasattr(planner, "statistics"):  # ours (OMPL's own planners have no counters here)
        stats, first = planner.statistics(), planner.first_exact
        work = PlannerWork(stats["corrections"], stats["nodes"] + stats.get("backward_nodes", 0),
                           list(planner.improvements),
                           None if first is None else trajectory_json(first))
    pdef = planner.getProblemDefinition()
    if not pdef.hasSolution():
        return RunFindings(None, False, work)
    trajectory = path_to_trajectory(problem.system, pdef.getSolutionPath())
    check = problem.check(trajectory)
    e = check.errors
    base = [b for b in e.base if b is not None]
    path = ReturnedPath(trajectory_json(trajectory),
                        {"position": e.position, "orientation": e.orientation,
                         "base": max(base) if base else None}, path_costs(trajectory))
    return RunFindings(path, check.exact, work)


# --- where the runs run -------------------------------------------------------------------
class Feed:
    """The tasks to start, numbered, one at a time: ``take()`` gives ``(number, task)``, or
    None when none may start now (all started, or ``limit()`` reached: the writer is
    holding as many finished runs as it may)."""

    def __init__(self, tasks, limit=lambda: float("inf")):
        self._tasks = enumerate(tasks)
        self._next = None
        self.limit = limit

    def take(self):
        if self._next is None:
            self._next = next(self._tasks, False)
        if self._next is False or self._next[0] >= self.limit():
            return None
        item, self._next = self._next, None
        return item


def _quiet_worker():
    """Workers leave Ctrl-C to the campaign, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def in_processes(feed: Feed, jobs, on_done, stop=lambda: False):
    """``jobs`` worker processes on this machine (spawned: nothing of OMPL is shared), at
    most ``IN_FLIGHT_PER_JOB`` tasks each queued; returns when all are done or ``stop()``
    (the workers are then killed, their runs lost)."""
    finished = queue.SimpleQueue()
    with multiprocessing.get_context("spawn").Pool(jobs, initializer=_quiet_worker) as pool:
        running = 0
        while True:
            while running < IN_FLIGHT_PER_JOB * jobs and (item := feed.take()) is not None:
                pool.apply_async(run_task, (item[1],), callback=finished.put,
                                 error_callback=finished.put)
                running += 1
            if not running or stop():  # nothing running: every task was taken
                break  # leaving the block terminates the pool
            with contextlib.suppress(queue.Empty):
                _done(finished.get(timeout=POLL), on_done)
                running -= 1
        with contextlib.suppress(queue.Empty):
            while True:  # runs that finished while stopping
                _done(finished.get_nowait(), on_done)


def _done(result, on_done):
    if isinstance(result, BaseException):
        raise result
    on_done(result)


def _stop_profiler(dask_worker):
    """Dask's profiler samples the task thread's stack while OMPL calls into Python, which
    crashed workers in our tests: switch it off on each worker."""
    for name in ("profile", "profile-cycle"):
        callback = dask_worker.periodic_callbacks.pop(name, None)
        if callback is not None:
            callback.stop()


def on_cluster(feed: Feed, address, on_done, stop=lambda: False):
    """The runs on an existing Dask distributed cluster (``dask scheduler`` and ``dask
    worker`` with this package installed), one task each, at most ``IN_FLIGHT_PER_JOB``
    per worker thread submitted at a time."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("--cluster", "needs Dask: pip install -e \".[cluster]\"") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise InputError("--cluster", f"cannot reach the scheduler at {address}: {err}") from None
    submitted = set()
    try:
        client.run(_stop_profiler)
        window = IN_FLIGHT_PER_JOB * max(1, sum(client.nthreads().values()))
        prefix = uuid.uuid4().hex[:8]
        pending = as_completed()
        while True:
            while pending.count() < window and (item := feed.take()) is not None:
                number, task = item
                future = client.submit(run_task, task, key=f"ompl-spc-{prefix}-{number}",
                                       pure=False)
                submitted.add(future)
                pending.add(future)
            stopping = stop()
            if pending.is_empty() or (stopping and not pending.has_ready()):
                return
            if not pending.has_ready():
                time.sleep(POLL)
                continue
            for future in pending.next_batch(block=False):
                submitted.discard(future)
                on_done(future.result())
            if stopping:
                return
    finally:
        if submitted:
            client.cancel(list(submitted))
        client.close()


# --- the campaign -------------------------------------------------------------------------
class RunWriter:
    """Finished runs to disk in campaign order: a line each to ``runs.jsonl`` and OMPL's log
    of each to its problem's spool file; runs that finish early wait in memory for the
    runs before them (``held``)."""

    def __init__(self, out: Path, spool: Path, number_of, rank):
        self.runs_path, self.spool, self.number_of = out / "runs.jsonl", spool, number_of
        self.rank = rank
        self.next = 0  # number of the next run to write
        self.held: dict[int, tuple] = {}
        self.written = 0
        self._runs = None

    def add(self, record: RunRecord):
        self.held[self.number_of(record.key)] = (record.key.problem_name,
                                                 json.dumps(record.line()),
                                                 json.dumps(record.log))
        while self.next in self.held:
            self._write(*self.held.pop(self.next))
            self.next += 1

    def limit(self) -> int:
        """Runs numbered from here on may not start yet."""
        return self.next + REORDER_WINDOW

    def close(self):
        """Writes the runs still held (an interrupted campaign's), in order."""
        for number in sorted(self.held):
            self._write(*self.held.pop(number))
        if self._runs is None:
            self.runs_path.write_text("")
        else:
            self._runs.close()

    def _write(self, problem_name, line, log):
        if self._runs is None:
            self._runs = self.runs_path.open("w")
        self._runs.write(line + "\n")
        self._runs.flush()
        with self.spool_of(problem_name).open("a") as spool:
            spool.write(log + "\n")
        self.written += 1

    def spool_of(self, problem_name) -> Path:
        return self.spool / f"{self.rank[problem_name]}.jsonl"


@dataclass
class Campaign:
    records: RunTable  # the finished runs, read back from runs.jsonl
    planned: int  # runs asked for
    interrupted: bool
    logs: list[Path]
    database: Path | None


def run_campaign(problems, planners, runs, time_limit, out_dir, seed=0, jobs=1, cluster=None,
                 on_run=None, stop=lambda: False, objective=None) -> Campaign:
    """All runs, then OMPL's logs (one per problem) and database in ``out_dir``.

    ``on_run(row)`` is called with each run's ``RunRow`` as it finishes (progress);
    ``stop()`` (or Ctrl-C) stops the runs and keeps what finished.  ``objective``
    ("duration", "length" or None) is set on every run's setup: our planners then
    optimise, and their cost against time goes into OMPL's progress table.
    """
    from .benchmark_report import RunRow, RunTable  # reading the runs: not in the workers

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rank = {name: i for i, (name, _) in enumerate(problems)}
    column = {planner: i for i, planner in enumerate(planners)}

    def number_of(key):
        return (rank[key.problem_name] * runs + key.run) * len(planners) + column[key.planner]

    spool = Path(tempfile.mkdtemp(prefix=".runs-", dir=out))
    interrupted = False
    try:
        writer = RunWriter(out, spool, number_of, rank)

        def done(record):
            writer.add(record)
            if on_run is not None:
                on_run(RunRow.of(record.line()))

        feed = Feed(iter_tasks(problems, planners, runs, time_limit, seed, objective),
                    writer.limit)
        try:
            if cluster is not None:
                on_cluster(feed, cluster, done, stop)
            else:
                in_processes(feed, jobs, done, stop)
        except KeyboardInterrupt:
            interrupted = True
        interrupted = interrupted or bool(stop())
        writer.close()
        logs = []
        for name, _ in problems:
            path = writer.spool_of(name)
            if path.exists():
                logs.append(benchmark_log.merge_file(path, out / f"{name}.log"))
        database = benchmark_log.write_database(out / "benchmark.db", logs) if logs else None
    finally:
        shutil.rmtree(spool, ignore_errors=True)
    table = RunTable.read(writer.runs_path, [name for name, _ in problems], planners)
    return Campaign(table, campaign_size(problems, planners, runs), interrupted, logs, database)
