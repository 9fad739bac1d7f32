"""``ompl-spc benchmark``: OMPL's logs and database with our columns, the same runs with
``--jobs 1``, ``--jobs 2`` and on a Dask cluster, plots and a summary."""

import json
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import EXAMPLES

from ompl_spc.app import benchmark_log
from ompl_spc.app.benchmark import DEFAULT_PLANNERS, RUN_COLUMNS, run_seed
from ompl_spc.app.benchmark_report import RunRow, RunTable
from ompl_spc.app.cli import main

PROBLEM = EXAMPLES / "plan_car.json"


def runs_of(out: Path):
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


def db_rows(out: Path, query):
    with sqlite3.connect(out / "benchmark.db") as db:
        return db.execute(query).fetchall()


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """RRT and RRT+SPC plan for their whole 5 s; RRT-Correct is exact in about 0.5 s (10x
    room for a slower or busier machine)."""
    out = tmp_path_factory.mktemp("bench") / "out"
    code = main(["benchmark", str(PROBLEM), "--planners", "rrt-correct,rrt,rrt+spc",
                 "--runs", "2", "--time", "5", "--out", str(out), "--seed", "5"])
    assert code == 0
    return out


def test_log_and_database_hold_our_columns(campaign):
    log = (campaign / "plan_car.log").read_text()
    assert log.count("\nExperiment plan_car\n") == 1 and "2 runs per planner" in log
    for name, kind in RUN_COLUMNS.items():
        assert f"\n{name} {kind}\n" in log
    columns = {row[1]: row[2] for row in db_rows(campaign, "pragma table_info(runs)")}
    assert columns["verified_exact"] == "BOOLEAN" and columns["tree_nodes"] == "INTEGER"
    assert columns["final_position_error"] == "REAL" and columns["spc_calls"] == "INTEGER"
    rows = db_rows(campaign, "select p.name, r.verified_exact, r.final_position_error, "
                   "r.tree_nodes, r.spc_calls, r.correct_solution from runs r join "
                   "plannerConfigs p on r.plannerid = p.id")
    assert len(rows) == 6 and {r[0] for r in rows} == {"control_RRTCorrect", "control_RRT",
                                                       "control_RRT+SPC"}
    for name, exact, error, nodes, calls, _ in rows:
        assert exact in (0, 1) and nodes > 0
        if name == "control_RRTCorrect":
            assert exact == 1 and error <= 0.01 and calls > 0
        if name == "control_RRT":
            assert exact == 0 and calls == 0  # OMPL alone does not reach the goal exactly
    settings = dict(db_rows(campaign, "select name, settings from plannerConfigs"))
    assert "correction_iterations = 150" in settings["control_RRTCorrect"]
    assert "coarse = 1.0" in settings["control_RRT+SPC"]


def test_our_verdict_matches_the_stored_path(campaign):
    from ompl_spc.bridge.problem import load_problem
    from ompl_spc.formats import parse_trajectory

    problem = load_problem(PROBLEM)
    for run in runs_of(campaign):
        if run["trajectory"] is not None:
            check = problem.check(parse_trajectory(run["trajectory"]))
            assert check.exact == run["verified_exact"]
        assert run["seed"] == run_seed(5, "plan_car", run["planner"], run["run"])


def test_the_table_reads_back_each_line_and_keeps_only_the_best_paths(campaign):
    """What ``on_run`` is given (``RunRow.of`` a line) is what the table gives back, but for
    the trajectories of runs that are not their planner's best on the problem."""
    runs = runs_of(campaign)
    table = RunTable.read(campaign / "runs.jsonl", ["plan_car"], ["rrt-correct", "rrt",
                                                                  "rrt+spc"])
    rows = list(table)
    assert len(rows) == len(runs) == 6
    kept = set()
    for row, run in zip(rows, runs):
        full = RunRow.of(run)
        assert row == full or (row.trajectory is None and row.first_exact is None and
                               row == RunRow.of({**run, "trajectory": None,
                                                 "first_exact": None}))
        if row.trajectory is not None:
            assert row.planner not in kept
            kept.add(row.planner)
    assert kept == {r["planner"] for r in runs if r["trajectory"] is not None}


def test_summary_and_plots(campaign, capsys):
    summary = (campaign / "summary.md").read_text()
    assert "| rrt-correct | 2/2 (100 %)" in summary
    for name in ("planners.png", "paths-plan_car.png"):
        assert (campaign / name).stat().st_size > 20_000 and f"]({name})" in summary


def test_jobs_do_not_change_the_runs(tmp_path):
    """The work decides (400 tree iterations at most; all three are exact within them), the
    time is a safety net: the same runs on a loaded or slow machine."""
    outs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        assert main(["benchmark", "fig10", "--planners", "rrt-correct:max_iterations=400",
                     "--runs", "1", "--time", "300", "--out", str(out), "--jobs", jobs]) == 0
        outs.append(runs_of(out))
    key = [(r["problem_name"], r["verified_exact"], r["trajectory"]) for r in outs[0]]
    assert key == [(r["problem_name"], r["verified_exact"], r["trajectory"]) for r in outs[1]]
    assert len(key) == 3 and all(exact for _, exact, _ in key)


def test_dask_cluster_on_the_loopback(tmp_path):
    dask = pytest.importorskip("dask")
    distributed = pytest.importorskip("distributed")
    dask.config.set({"distributed.worker.profile.enabled": False})
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        out = tmp_path / "cluster"
        assert main(["benchmark", str(PROBLEM), "--planners", "rrt-correct,rrt", "--runs", "2",
                     "--time", "1", "--out", str(out), "--cluster",
                     cluster.scheduler_address]) == 0
    rows = db_rows(out, "select p.name, count(*) from runs r join plannerConfigs p on "
                   "r.plannerid = p.id group by p.name")
    assert dict(rows) == {"control_RRTCorrect": 2, "control_RRT": 2}


def test_unreachable_cluster_and_bad_options(tmp_path, capsys):
    assert main(["benchmark", str(PROBLEM), "--out", str(tmp_path / "o"), "--cluster",
                 "tcp://127.0.0.1:9", "--runs", "1", "--time", "1"]) == 2
    assert "--cluster" in capsys.readouterr().err
    for args in (["--planners", "rrt,foo"], ["--runs", "0"], ["--jobs", "-1"],
                 ["--planners", "rrt,rrt"]):
        with pytest.raises(SystemExit) as exit_:
            main(["benchmark", str(PROBLEM), "--out", str(tmp_path / "o"), *args])
        assert exit_.value.code == 2
    assert main(["benchmark", "no-such-suite", "--out", str(tmp_path / "o")]) == 2
    assert "neither a problem file nor a suite" in capsys.readouterr().err


def test_merge_joins_runs_by_property_name():
    one = ("OMPL version 2.0.1\nExperiment e\n1 seconds per run\n1 runs per planner\n"
           "0.5 seconds spent to collect the data\n1 planners\nA\n1 common properties\n"
           "x = 1\n2 properties for each run\nt REAL\nv INTEGER\n1 runs\n0.1; 3; \n.\n")
    two = one.replace("2 properties for each run\nt REAL\nv INTEGER\n1 runs\n0.1; 3; ",
                      "2 properties for each run\nt REAL\nw BOOLEAN\n1 runs\n0.2; 1; ")
    merged = benchmark_log.parse(benchmark_log.merge([one, two]))
    assert merged.planners[0].properties == ["t REAL", "v INTEGER", "w BOOLEAN"]
    assert merged.planners[0].runs == [{"t REAL": "0.1", "v INTEGER": "3", "w BOOLEAN": ""},
                                       {"t REAL": "0.2", "v INTEGER": "", "w BOOLEAN": "1"}]
    text = benchmark_log.merge([one, two])
    assert "2 runs per planner" in text and "1 seconds spent" in text
    assert "0.1; 3; ; \n0.2; ; 1; \n" in text


def test_runs_and_database_share_the_vocabulary(campaign):
    """``solved`` and ``approximate`` are OMPL Benchmark's columns, copied into runs.jsonl;
    ``verified_exact`` is ours (docs/formats.md, "Results: one vocabulary")."""
    runs = runs_of(campaign)
    rows = db_rows(campaign, "select solved, approximate_solution, verified_exact from runs")
    assert sorted(rows) == sorted((int(r["solved"]), int(r["approximate"]),
                                   int(r["verified_exact"])) for r in runs)
    for run in runs:
        assert run["has_path"] == (run["trajectory"] is not None)
        assert run["solved"] + run["approximate"] == run["has_path"]
    assert any(r["approximate"] for r in runs if r["planner"] == "rrt")


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS")) / 1024


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc")
def test_a_huge_campaign_starts_at_once_stays_small_and_stops(tmp_path):
    """100,000 runs of every default planner asked for: they are made as workers free up,
    finished runs go to disk, and Ctrl-C keeps them (the bounds are generous safety nets,
    not timings)."""
    out = tmp_path / "huge"
    proc = subprocess.Popen([sys.executable, "-m", "ompl_spc", "benchmark", str(PROBLEM),
                             "--runs", "100000", "--time", "1", "-o", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 120
    while not (runs.exists() and runs.read_text().count("\n") >= 2):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.2)
    memory = rss_mb(proc.pid)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    asked = 100_000 * len(DEFAULT_PLANNERS)
    assert err.splitlines()[-1].endswith(f"of {asked} runs; results written")
    assert memory < 150, memory  # a list of 600,000 tasks alone took 100 MB more
    done = runs_of(out)
    assert len(done) >= 2 and (out / "benchmark.db").exists()
    assert "Interrupted" in (out / "summary.md").read_text()
