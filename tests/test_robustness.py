"""The command line tried as a new user would: bad options and output paths, empty batches,
scene-less planning, time limits, Ctrl-C and SIGTERM.  Exit 0, 1, 2 or 130, at most three
lines on stderr, never a traceback, never a half-written file."""

import json
import math
import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
from conftest import EXAMPLES, TIMEOUT, cli_argv, run


def assert_clean_error(code, err, expected=2, mentions=()):
    assert code == expected, err
    assert "Traceback" not in err
    assert 1 <= len(err.splitlines()) <= 3, err
    for word in mentions:
        assert word in err, (word, err)


PLAN, CORRECT, SIMULATE = (EXAMPLES / n for n in ("plan_car.json", "correct_car.json",
                                                  "simulate.jsonl"))
BAD_OPTIONS = [
    (("plan", PLAN, "--seed", "-5"), "--seed"),
    (("plan", PLAN, "--seed", "4294967296"), "--seed"),
    (("plan", PLAN, "--time", "-1"), "--time"),
    (("plan", PLAN, "--time", "0"), "--time"),
    (("plan", PLAN, "--time", "inf"), "--time"),
    (("plan", PLAN, "--planner", "rrtt"), "--planner"),
    (("plan", PLAN, "--planner", "sst"), "--planner"),
    (("correct", CORRECT, "--time-budget", "-1"), "--time-budget"),
    (("correct", CORRECT, "--method", "bfgs"), "--method"),
    (("correct", CORRECT, "--seed", "x"), "--seed"),
    (("simulate", SIMULATE, "--step", "0"), "--step"),
    (("simulate", SIMULATE, "--step", "-1"), "--step"),
    (("simulate", SIMULATE, "--step", "1e-7"), "--step"),
    (("demo", "car-correction", "-o", "out.xyz"), "xyz"),
    (("demo", "no-such-demo"), "NAME"),
    (("plan", PLAN, "--bogus"), "--bogus"),
]


@pytest.mark.parametrize("args, option", BAD_OPTIONS, ids=lambda a: " ".join(map(str, a))
                         if isinstance(a, tuple) else a)
def test_bad_option_is_one_line_naming_it(tmp_path, args, option):
    code, out, err = run(*args, cwd=tmp_path)
    assert_clean_error(code, err, mentions=[option])
    assert out == "" and not list(tmp_path.iterdir())  # refused before any work


def test_output_paths(tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    code, _, err = run("correct", CORRECT, "-o", folder)
    assert_clean_error(code, err, mentions=["-o", "folder"])
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        code, _, err = run("correct", CORRECT, "-o", locked / "r.json")
        assert_clean_error(code, err, mentions=["-o", "permission"])
    code, _, err = run("correct", CORRECT, "-o", "/proc/none/r.json")
    assert_clean_error(code, err, mentions=["-o", "cannot create"])
    nested = tmp_path / "new" / "deeper" / "r.json"
    code, _, err = run("correct", CORRECT, "-o", nested)
    assert code == 0, err
    assert json.loads(nested.read_text())["success"]
    assert [p.name for p in nested.parent.iterdir()] == ["r.json"]  # no temporary left


def test_empty_and_unreadable_batches(tmp_path):
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n\n")
    for command in ("simulate", "correct", "plan"):
        code, out, err = run(command, empty)
        assert_clean_error(code, err, mentions=["empty.jsonl", "no problems"])
        assert out == ""
    code, _, err = run("correct", tmp_path)
    assert_clean_error(code, err, mentions=["folder"])
    binary = tmp_path / "b.json"
    binary.write_bytes(b"\xff\xfe\x00")
    code, _, err = run("correct", binary)
    assert_clean_error(code, err, mentions=["b.json"])


def test_many_bad_lines_keep_stderr_short(tmp_path):
    good = CORRECT.read_text().replace("\n", " ")
    batch = tmp_path / "p.jsonl"
    batch.write_text("\n".join(["{bad", good, "[]", '{"trajectory": 1}', "7", good]) + "\n")
    code, out, err = run("correct", batch)
    assert_clean_error(code, err, mentions=["line 1", "line 3", "2 more bad lines"])
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 6 and lines[1]["success"] and "error" in lines[4]


def test_unknown_field_names_the_nearest(tmp_path):
    problem = json.loads(PLAN.read_text())
    problem["goal"]["thta"] = problem["goal"].pop("theta")
    path = tmp_path / "p.json"
    path.write_text(json.dumps(problem))
    code, _, err = run("plan", path)
    assert_clean_error(code, err, mentions=["goal.thta", "did you mean 'theta'"])


def closed_goal_problem():
    """A car goal walled in on every side: no planner can reach it."""
    walls = [{"type": "box", "center": c, "size": s} for c, s in
             (([6, 4], [4, 0.4]), ([6, 8], [4, 0.4]), ([4, 6], [0.4, 4]), ([8, 6], [0.4, 4]))]
    return {"system": "car", "scene": {"bounds": {"low": [-10, -10], "high": [10, 10]},
                                       "robot": {"type": "box", "size": [0.4, 0.2]},
                                       "obstacles": walls},
            "start": {"x": 0, "y": 0, "theta": 0, "v": 0, "omega": 0},
            "goal": {"x": 6, "y": 6, "theta": 0, "v": 0, "omega": 0}}


@pytest.mark.parametrize("planner", ["rrt-correct", "rrt", "rrt+spc"])
def test_planners_return_soon_after_their_time(tmp_path, planner):
    """Given 1 s for a goal no planner can reach, each plans for about 1 s (generous
    safety bounds: planners check their time between iterations, which a busy machine
    makes longer)."""
    path = tmp_path / "closed.json"
    path.write_text(json.dumps(closed_goal_problem()))
    start = time.perf_counter()
    code, out, err = run("plan", path, "--planner", planner, "--time", "1", "--seed", "1")
    elapsed = time.perf_counter() - start
    assert code == 1, err
    result = json.loads(out)
    assert not result["exact"] and 0.9 <= result["time_s"] < 4.0, result["time_s"]
    assert elapsed < 60  # interpreter start and imports included


# seconds: RRT-Correct and RRT+SPC stop at their first exact path (far sooner); the others
# never reach this goal exactly and plan for their whole time (1 s)
PLAN_TIME = {"rrt-correct": "30", "rrt+spc": "30"}


@pytest.mark.parametrize("planner", ["rrt-correct", "rrt", "kpiece", "est", "rrt+spc",
                                     "kpiece+spc", "est+spc"])
def test_every_planner_plans_without_a_scene(planner):
    code, out, err = run("plan", EXAMPLES / "plan_car_free.json", "--planner", planner,
                         "--time", PLAN_TIME.get(planner, "1"), "--seed", "2")
    assert code in (0, 1) and "Traceback" not in err, err
    result = json.loads(out)
    assert result["trajectory"] is not None and result["collision_free"]
    assert result["solved"] != result["approximate"]  # OMPL's words: exact or approximate
    if planner in ("rrt-correct", "rrt+spc"):
        assert result["exact"] and result["goal_error"] <= 0.01


STOPS_WITHIN = 30  # s from the signal to the exit: a safety bound for a busy machine


def cpu_seconds(pid):
    """CPU time (s) that process ``pid`` and its worker processes have used, or None
    without Linux's /proc."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    used = sum(int(f) for f in fields[11:15]) / os.sysconf("SC_CLK_TCK")  # with ended children
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        children = []
    return used + sum(cpu_seconds(int(child)) or 0.0 for child in children)


def interrupt(args, cwd, cpu, signum=signal.SIGINT):
    """Run ``ompl-spc ARGS`` and send ``signum`` once it has used ``cpu`` s of CPU time:
    (exit status, stdout, stderr, seconds from the signal to the exit).

    CPU time, not wall-clock time, so that the command has done the same work (start-up,
    imports, its first results) when the signal comes on a busy machine as on an idle one.
    Without /proc: after 2 ``cpu`` s of wall-clock time."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cli_argv(*args), cwd=cwd, stdout=out, stderr=err, text=True)
        began = time.perf_counter()
        while proc.poll() is None and time.perf_counter() - began < TIMEOUT:
            used = cpu_seconds(proc.pid)
            if used is None:
                time.sleep(2 * cpu)
            if used is None or used >= cpu:
                break
            time.sleep(0.05)
        sent = time.perf_counter()
        proc.send_signal(signum)
        proc.wait(timeout=TIMEOUT)
        waited = time.perf_counter() - sent
        out.seek(0)
        err.seek(0)
        return proc.returncode, out.read(), err.read(), waited


def cpu_of(args, cwd):
    """CPU time (s) that ``ompl-spc ARGS`` uses to run to its end, measured on its second
    run (the first compiles numba's kernels into their cache): the work a signal must wait
    for, counted on this machine whatever its speed or load."""
    for _ in range(2):
        before = os.times()
        subprocess.run(cli_argv(*args), cwd=cwd, capture_output=True, timeout=TIMEOUT)
        after = os.times()
    return (after.children_user - before.children_user
            + after.children_system - before.children_system)


@pytest.fixture(scope="module")
def short_plan_cpu(tmp_path_factory):
    """CPU time of a whole ``plan --time 1`` on the walled-in goal (measured once for both
    signals)."""
    folder = tmp_path_factory.mktemp("short_plan")
    problem = folder / "closed.json"
    problem.write_text(json.dumps(closed_goal_problem()))
    return cpu_of(["plan", problem, "--time", "1", "-o", folder / "short.json"], folder)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_plan_writes_its_best_path(tmp_path, signum, short_plan_cpu):
    problem = tmp_path / "closed.json"
    problem.write_text(json.dumps(closed_goal_problem()))
    out_file = tmp_path / "plan.json"
    # the signal after start-up and more than a second of planning
    code, _, err, waited = interrupt(["plan", problem, "--time", "60", "-o", out_file],
                                     tmp_path, cpu=short_plan_cpu + 1.0, signum=signum)
    assert_clean_error(code, err, expected=130, mentions=["interrupted"])
    assert waited < STOPS_WITHIN
    result = json.loads(out_file.read_text())
    assert result["time_s"] < 50  # stopped by the signal, not by its 60 s
    # the best path so far: approximate (the goal is walled in), nearer it than the start
    assert result["trajectory"] is not None and not result["exact"]
    assert result["goal_errors"]["position"] < math.hypot(6, 6)


def test_interrupted_batch_keeps_finished_lines(tmp_path):
    """The signal comes after 1.5 times the work of a two-line batch (start-up, the check
    of every line, two corrections), long before the 100th line."""
    lines = (EXAMPLES / "correct_obstacles.jsonl").read_text().splitlines()
    two = tmp_path / "two.jsonl"
    two.write_text("\n".join(lines[:2]) + "\n")
    two_lines = cpu_of(["correct", two, "-o", tmp_path / "two_out.jsonl"], tmp_path)
    batch = tmp_path / "many.jsonl"
    batch.write_text("\n".join(lines * 5) + "\n")
    out_file = tmp_path / "out.jsonl"
    code, _, err, waited = interrupt(["correct", batch, "-o", out_file], tmp_path,
                                     cpu=1.5 * two_lines)
    assert_clean_error(code, err, expected=130, mentions=["interrupted"])
    assert waited < STOPS_WITHIN
    done = [json.loads(line) for line in out_file.read_text().splitlines()]
    assert 0 < len(done) < len(lines) * 5
    assert all("success" in r for r in done)
    assert {p.name for p in tmp_path.iterdir()} == {"two.jsonl", "two_out.jsonl",
                                                     "many.jsonl", "out.jsonl"}


def test_interrupted_benchmark_keeps_finished_runs(tmp_path):
    """40 RRT runs of 0.5 s each (the goal is never exact for RRT): the signal comes after
    the first few, long before the last, even if a busy machine gives each less CPU."""
    out = tmp_path / "bench"
    code, stdout, err, waited = interrupt(["benchmark", PLAN, "--planners", "rrt", "--runs",
                                           "40", "--time", "0.5", "-o", out, "-q"],
                                          tmp_path, cpu=5.0)
    assert_clean_error(code, err, expected=130, mentions=["interrupted"])
    assert waited < STOPS_WITHIN
    done = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert 0 < len(done) < 40
    assert (out / "benchmark.db").exists() and "verified exact" in stdout


def test_interrupted_track_writes_the_run_so_far(tmp_path):
    out_file = tmp_path / "track.json"
    # the signal after the work of a whole run at period 1 s (start-up and about 13 cycles);
    # at period 0.1 s the run has about 130 cycles, several times that work
    coarse = cpu_of(["track", EXAMPLES / "track_needle.json", "--period", "1.0", "-o",
                     tmp_path / "coarse.json"], tmp_path)
    (tmp_path / "coarse.json").unlink()
    code, _, err, waited = interrupt(["track", EXAMPLES / "track_needle.json", "--period", "0.1",
                                      "-o", out_file], tmp_path, cpu=coarse)
    assert_clean_error(code, err, expected=130, mentions=["interrupted"])
    assert waited < STOPS_WITHIN
    result = json.loads(out_file.read_text())
    assert result["duration_s"] > 0 and result["cycles"] == len(result["cycle_times_s"])
    assert len(result["executed"]) >= 2
