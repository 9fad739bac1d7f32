"""The ompl-spc command line: formats, exit codes, error lines."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, run

from ompl_spc.app import generate
from ompl_spc.app.cli import main
from ompl_spc.app.generate import perturbed_goal, random_trajectory, system_by_name


def correction_record(name, seed):
    rng = np.random.default_rng(seed)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=10, duration=(1.0, 1.0))
    goal, _, _ = perturbed_goal(trajectory, rng, count=3, factors=(0.7, 1.4))
    return generate.correction_record(trajectory, goal)


def test_simulate_jsonl_one_result_per_line(tmp_path):
    records = [correction_record(n, s)["trajectory"] for n, s in
               [("car", 0), ("segway", 1), ("needle", 2)]]
    path = tmp_path / "t.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    code, out, err = run("simulate", path)
    assert code == 0, err
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 3
    for record, result in zip(records, lines):
        assert len(result["states"]) == len(record["controls"]) + 1
        assert result["states"][0]["v"] == record["start"]["v"]
        assert result["final_state"] == result["states"][-1]
    q = lines[2]["final_state"]["orientation"]
    assert abs(np.linalg.norm(q) - 1) < 1e-12


def test_correct_writes_result_file(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(correction_record("car", 3)))
    out = tmp_path / "r.json"
    assert main(["correct", str(path), "-o", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["success"] and result["position_error"] <= 1e-3
    for key in ("trajectory", "final_state", "orientation_error", "time_s", "passes", "message"):
        assert key in result


def test_unsolvable_problem_exits_1(tmp_path):
    record = correction_record("car", 4)
    record["trajectory"]["controls"] = [[0.0, 0.0]] * 10  # a straight line cannot turn
    record["goal"] = {"x": 3.0, "y": 2.0, "theta": 1.0}
    path = tmp_path / "p.json"
    path.write_text(json.dumps(record))
    code, out, err = run("correct", path)
    assert code == 1, err
    assert json.loads(out)["success"] is False


@pytest.mark.parametrize("mutate, field", [
    (lambda r: r["trajectory"]["start"].pop("theta"), "trajectory.start.theta"),
    (lambda r: r["trajectory"]["durations"].__setitem__(2, -1), "trajectory.durations[2]"),
    (lambda r: r["trajectory"]["controls"].__setitem__(1, [5.0, 0.0]),
     "trajectory.controls[1]"),
    (lambda r: r.__setitem__("tolerance", "small"), "tolerance"),
    (lambda r: r["trajectory"].__setitem__("system", "boat"), "trajectory.system"),
    (lambda r: r["goal"].__setitem__("v", 99.0), "goal.v"),
    (lambda r: r["trajectory"]["start"].__setitem__("v", 5.0), "trajectory.start"),
    (lambda r: r.__setitem__("tolerance", 1e-15), "tolerance"),
])
def test_bad_input_exits_2_naming_the_field(tmp_path, mutate, field):
    record = correction_record("car", 5)
    mutate(record)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(record))
    code, out, err = run("correct", path)
    assert code == 2
    assert field in err and str(path) in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_bad_line_in_jsonl_keeps_order(tmp_path):
    good = correction_record("segway", 6)
    path = tmp_path / "p.jsonl"
    path.write_text(json.dumps(good) + "\n{not json\n" + json.dumps(good) + "\n")
    code, out, err = run("correct", path)
    assert code == 2 and "line 2" in err
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 3 and "error" in lines[1] and lines[2]["success"]


def test_missing_file_exits_2(tmp_path):
    code, _, err = run("simulate", tmp_path / "nope.json")
    assert code == 2 and "nope.json" in err


# --- the command line as a whole ---------------------------------------------------------
def test_version_and_help():
    from importlib.metadata import version

    code, out, err = run("--version")
    assert code == 0 and out.startswith(f"ompl-spc {version('ompl-spc')} (ompl ")
    code, out, _ = run("--help")
    assert code == 0
    commands = {"simulate": "TRAJECTORY", "correct": "PROBLEM", "plan": "PROBLEM",
                "track": "PROBLEM", "benchmark": "PROBLEM_OR_SUITE", "demo": "NAME"}
    listed = [line.split()[:2] for line in out.splitlines() if line.startswith("  ")]
    for name, metavar in commands.items():
        assert [name, metavar] in listed, out  # one line per command, with what it takes
        code, usage, _ = run(name, "--help")
        assert code == 0 and metavar in usage.split("\n\n")[0]


def test_every_seed_defaults_to_0():
    from ompl_spc.app.cli import build_parser

    parser = build_parser()
    for command in ("correct", "plan", "track", "benchmark"):
        extra = ["-o", "out"] if command == "benchmark" else []
        assert parser.parse_args([command, "p.json", *extra]).seed == 0


def test_unsolved_problems_are_counted_on_stderr(tmp_path):
    good = correction_record("car", 3)
    bad = correction_record("car", 4)
    bad["trajectory"]["controls"] = [[0.0, 0.0]] * 10  # a straight line cannot turn
    bad["goal"] = {"x": 3.0, "y": 2.0, "theta": 1.0}
    path = tmp_path / "p.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in (good, bad, good)))
    code, out, err = run("correct", path)
    assert code == 1 and len(out.splitlines()) == 3
    assert err.splitlines() == [f"ompl-spc: {path}: 1 of 3 problems not solved (line 2: "
                                f"{json.loads(out.splitlines()[1])['message']} (stage "
                                f"{json.loads(out.splitlines()[1])['stage']}))"]


def test_progress_lines_on_stderr_and_quiet(tmp_path):
    problem = (ROOT / "examples" / "plan_car_free.json").read_text().replace("\n", " ")
    path = tmp_path / "p.jsonl"
    path.write_text(f"{problem}\n{problem}\n")
    code, out, err = run("plan", path, "--time", "5")
    results = [json.loads(line) for line in out.splitlines()]  # stdout: results only
    assert len(results) == 2 and code == (0 if all(r["exact"] for r in results) else 1)
    progress = [line for line in err.splitlines() if line.startswith("ompl-spc plan: ")]
    assert [line.split(":")[1] for line in progress] == [" problem 1 of 2", " problem 2 of 2"]
    code, out, err = run("plan", path, "--time", "5", "--quiet")
    assert len(out.splitlines()) == 2 and "ompl-spc plan:" not in err


def test_plan_result_vocabulary(tmp_path):
    """``solved`` and ``approximate`` are OMPL's and exclude each other; ``exact`` ours."""
    # RRT-Correct's work bounded by iterations, its time a safety net (a busy machine gets
    # the same answer); OMPL's RRT runs for its whole time, whatever it finds
    for planner, budget in (("rrt", ["--time", "3"]),
                            ("rrt-correct", ["--iterations", "200", "--time", "600"])):
        code, out, err = run("plan", ROOT / "examples" / "plan_car_free.json", "--planner",
                             planner, *budget, "--quiet")
        result = json.loads(out)
        assert result["solved"] + result["approximate"] == (result["trajectory"] is not None)
        if planner == "rrt-correct":
            assert code == 0 and result["solved"] and result["exact"]
        elif not result["solved"]:
            assert code == 1 and result["approximate"] and not result["exact"]


HIDE_OMPL = """
import importlib.abc, sys
class NoOmpl(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "ompl" or name.startswith("ompl."):
            raise ModuleNotFoundError(f"No module named {name!r} (hidden)")
sys.meta_path.insert(0, NoOmpl())
"""


def test_core_and_correction_import_without_ompl():
    """What the README calls OMPL-free works with OMPL missing: every core module, the
    correction package, a correction through the package's lazy names, and the start of
    the command line with a correction."""
    import ompl_spc.core

    core = sorted(p.stem for p in Path(ompl_spc.core.__file__).parent.glob("*.py")
                  if p.stem != "__init__")
    script = HIDE_OMPL + f"""
import importlib
for name in {core!r}:
    importlib.import_module("ompl_spc.core." + name)
import ompl_spc.correction
from ompl_spc import correct, load_correction_problem
problem = load_correction_problem({str(ROOT / "examples" / "correct_car.json")!r})
assert correct(problem.trajectory, problem.goal, problem.tolerance).success
from ompl_spc.app.cli import main
assert main(["correct", {str(ROOT / "examples" / "correct_car.json")!r}]) == 0
assert not any(m == "ompl" or m.startswith("ompl.") for m in sys.modules)
try:
    import ompl_spc.bridge.problem
except ModuleNotFoundError as err:
    assert "hidden" in str(err)
else:
    raise AssertionError("the finder did not hide OMPL")
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_package_names_are_loaded_on_first_use():
    script = """
import sys
import ompl_spc
assert "ompl" not in sys.modules and "ompl_spc.bridge" not in sys.modules
names = {}
exec("from ompl_spc import *", names)
missing = [n for n in ompl_spc.__all__ if n not in names]
assert not missing, missing
assert set(ompl_spc.__all__) <= set(dir(ompl_spc))
assert ompl_spc.RRTCorrect.__name__ == "RRTCorrect"
try:
    ompl_spc.NoSuchThing
except AttributeError:
    pass
else:
    raise AssertionError("unknown name accepted")
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


# --- one vocabulary ----------------------------------------------------------------------
def test_bare_command_prints_the_usage_and_a_hint():
    code, out, err = run()
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.startswith("usage: ompl-spc")
    assert "ompl-spc --help" in err and "ompl-spc demo car-correction" in err


def test_time_planner_and_output_in_every_command_that_takes_them():
    from ompl_spc.app.cli import build_parser

    parser = build_parser()
    for command in ("correct", "plan", "simplify", "track"):
        assert parser.parse_args([command, "p.json", "--time", "7"]).time == 7.0
    assert parser.parse_args(["correct", "p.json", "--time-budget", "7"]).time == 7.0
    assert parser.parse_args(["benchmark", "p.json", "-o", "d", "--time", "7"]).time == 7.0
    assert parser.parse_args(["plan", "p.json", "--planners", "rrt"]).planner == "rrt"
    assert parser.parse_args(["benchmark", "p.json", "-o", "d", "--planner",
                              "rrt"]).planners == ["rrt"]
    helps = {}
    for command in ("simulate", "correct", "plan", "simplify", "track", "benchmark", "demo"):
        code, usage, _ = run(command, "--help")
        assert code == 0 and "-o" in usage
        text = " ".join(usage.split())
        helps[command] = text[text.index("-o "):][:60]
        if command not in ("simulate", "demo"):
            assert "--time S" in text and ("budget" in text or "safety net" in text), text
    assert len(set(helps.values())) == len(helps), helps  # each says what it writes


def test_plan_runs_one_planner():
    code, _, err = run("plan", ROOT / "examples" / "plan_car.json", "--planners", "rrt,kpiece")
    assert code == 2 and "--planner" in err and "one planner" in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_examples_lists_every_example_and_suite_once(capsys):
    from ompl_spc.app.examples import EXAMPLES

    assert main(["examples"]) == 0
    lines = capsys.readouterr().out.splitlines()
    named = [line.split()[0] for line in lines if line.startswith("  ")]
    files = sorted(str(p.relative_to(EXAMPLES)) for p in EXAMPLES.rglob("*") if p.is_file()
                   and p.parts[len(EXAMPLES.parts)] != "suites" and "__pycache__" not in p.parts)
    suites = sorted(p.name for p in (EXAMPLES / "suites").iterdir() if p.is_dir())
    assert named == files + suites
    assert "  fig10               3 problems: car, 10 obstacles" in lines
    assert "  correct_car_obstacles.json" in "\n".join(lines)
    assert all(len(line.split(None, 1)) == 2 for line in lines if line.startswith("  "))


def test_examples_copy_runs_where_it_was_copied(tmp_path, capsys):
    from ompl_spc.app.examples import EXAMPLES

    target = tmp_path / "mine"
    assert main(["examples", "--copy", str(target)]) == 0
    assert str(target) in capsys.readouterr().out
    copied = {p.relative_to(target) for p in target.rglob("*") if p.is_file()}
    shipped = {p.relative_to(EXAMPLES) for p in EXAMPLES.rglob("*") if p.is_file()
               and "__pycache__" not in p.parts and p.suffix != ".pyc"}
    assert copied == shipped
    # a system defined beside its problem file, found there in the copy
    code, out, err = run("correct", target / "custom_system" / "correct_spacecraft.json",
                         cwd=tmp_path)
    assert code == 0 and json.loads(out)["success"], err


@pytest.mark.parametrize("case", ["not empty", "a file", "force alone"])
def test_examples_copy_refuses_in_one_line(tmp_path, capsys, case):
    target = tmp_path / "there"
    if case == "not empty":
        target.mkdir()
        (target / "mine.json").write_text("{}")
    elif case == "a file":
        target.write_text("x")
    argv = ["examples", "--force"] if case == "force alone" else ["examples", "--copy",
                                                                  str(target)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ("--copy" in err or "--force" in err), err
    if case == "not empty":
        assert sorted(p.name for p in target.iterdir()) == ["mine.json"]
