"""Every input a user can give, wrong: any JSON type where a problem should be, output
folders that cannot be used, out-of-range options, starts and goals in collision, and
wrong arguments to the public constructors.  Each is one clear line (``InputError`` in
Python), never a traceback."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import EXAMPLES, ROOT
from ompl import control as oc

import ompl_spc
from ompl_spc import SE2, SE3, Goal, InputError, Problem, Scene, Shape, make_system
from ompl_spc.app.benchmark import DEFAULT_PLANNERS, MAX_CAMPAIGN_RUNS, MAX_RUNS

PLAN = EXAMPLES / "plan_car.json"
COMMANDS = ("simulate", "correct", "plan", "track", "benchmark")


def run(*args, cwd=None):
    proc = subprocess.run([sys.executable, "-m", "ompl_spc", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def one_line(code, err, *mentions):
    assert code == 2, err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for word in mentions:
        assert word in err, (word, err)


def output_args(command, tmp_path):
    return ["-o", tmp_path / "out"] if command == "benchmark" else []


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("text, kind", [("[1, 2]", "an array"), ("7", "a number"),
                                        ('"examples/plan_car.json"', "a string"),
                                        ("null", "null")])
def test_a_problem_file_of_another_json_type_is_one_line(tmp_path, command, text, kind):
    path = tmp_path / "p.json"
    path.write_text(text)
    code, out, err = run(command, path, *output_args(command, tmp_path), cwd=ROOT)
    one_line(code, err, "p.json", f"must be a JSON object, got {kind}")
    assert out == "" and not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", COMMANDS)
def test_an_array_line_in_a_batch_is_one_line(tmp_path, command):
    path = tmp_path / "p.jsonl"
    path.write_text("[1]\n")
    code, _, err = run(command, path, *output_args(command, tmp_path))
    one_line(code, err, "p.jsonl", "line 1: must be a JSON object, got an array")


def test_benchmark_output_folders(tmp_path):
    code, _, err = run("benchmark", PLAN, "-o", "/proc/x")
    one_line(code, err, "-o", "cannot create the folder /proc/x")
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine")
    code, _, err = run("benchmark", PLAN, "-o", full)
    one_line(code, err, "-o", "not empty", "--force")
    code, _, err = run("benchmark", PLAN, "-o", PLAN)
    one_line(code, err, "-o", "is a file")
    code, out, err = run("benchmark", PLAN, "--out", full, "--force", "--planners", "rrt",
                         "--runs", "1", "--time", "0.5", "--quiet")
    assert code == 0 and err == "", err
    assert (full / "notes.txt").read_text() == "mine"  # --force replaces only its own files
    assert len((full / "runs.jsonl").read_text().splitlines()) == 1


@pytest.mark.parametrize("args, mentions", [
    (["--jobs", "1000"], ["--jobs", "at most", "CPUs"]),
    (["--runs", str(MAX_RUNS + 1)], ["--runs", f"at most {MAX_RUNS}"]),
    (["--runs", "1000000000"], ["--runs", f"at most {MAX_RUNS}"]),
    (["--runs", str(MAX_RUNS)], ["--runs", f"{MAX_CAMPAIGN_RUNS}",
                                 f"3 problems x {len(DEFAULT_PLANNERS)} planners"]),
])
def test_campaign_bounds_are_named(tmp_path, args, mentions):
    code, _, err = run("benchmark", "fig10", "-o", tmp_path / "out", *args)
    one_line(code, err, *mentions)
    assert not (tmp_path / "out").exists()


# --- starts and goals in collision --------------------------------------------------------
def walled_problem(**changes):
    problem = {"system": "car", "scene": {
        "bounds": {"low": [-10, -10], "high": [10, 10]},
        "robot": {"type": "box", "size": [0.4, 0.2]},
        "obstacles": [{"type": "box", "center": [6, 4], "size": [4, 0.4]},
                      {"type": "circle", "center": [0, 3], "radius": 1}]},
        "start": {"x": 0, "y": 0, "theta": 0, "v": 0, "omega": 0},
        "goal": {"x": 6, "y": 6, "theta": 0, "v": 0, "omega": 0}}
    for key, value in changes.items():
        problem[key] = {**problem[key], **value} if value is not None else problem.pop(key)
    return problem


IN_COLLISION = [
    ({"start": {"x": 6, "y": 4}}, "start", "obstacles[0]"),
    ({"start": {"x": 0, "y": 1.95, "theta": 1.5708}}, "start", "obstacles[1]"),  # box's tip
    ({"goal": {"x": 6.5, "y": 4.1}}, "goal", "obstacles[0]"),
]


@pytest.mark.parametrize("changes, field, obstacle", IN_COLLISION)
def test_start_or_goal_in_collision_is_named(changes, field, obstacle):
    with pytest.raises(InputError) as error:
        ompl_spc.load_problem(walled_problem(**changes))
    assert error.value.field == field and obstacle in error.value.reason
    assert "in collision" in error.value.reason


def test_commands_refuse_a_start_in_collision(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(walled_problem(start={"x": 6, "y": 4})))
    for command in ("plan", "track", "benchmark"):
        code, _, err = run(command, path, *output_args(command, tmp_path))
        one_line(code, err, "p.json", "start: in collision", "obstacles[0]")
        assert "Planner.cpp" not in err


def test_point_goal_of_a_box_robot_is_checked_at_its_centre():
    """The orientation a point goal is reached with is free: a box robot whose box would
    touch the circle at heading 0 can still arrive there turned; only a centre inside an
    obstacle is refused."""
    near = walled_problem(goal={"x": 0.0, "y": 1.95})
    near["goal"].pop("theta")
    assert not ompl_spc.load_problem(near).goal.fixes_orientation
    inside = walled_problem(goal={"x": 6.5, "y": 4.1})
    inside["goal"].pop("theta")
    with pytest.raises(InputError, match="goal: in collision"):
        ompl_spc.load_problem(inside)


def test_needle_point_goal_inside_a_sphere_is_refused():
    problem = json.loads((EXAMPLES / "plan_needle.json").read_text())
    sphere = next(i for i, o in enumerate(problem["scene"]["obstacles"])
                  if o["type"] == "sphere")
    problem["goal"] = {"position": problem["scene"]["obstacles"][sphere]["center"]}
    with pytest.raises(InputError, match=rf"goal: in collision.*obstacles\[{sphere}\]"):
        ompl_spc.load_problem(problem)


# --- public constructors ----------------------------------------------------------------
CAR = make_system("car")
START = (SE2(np.zeros(3)), np.zeros(2))
GOAL = Goal(SE2(np.array([3.0, 1.0, 0.0])))


def problem_with(**changes):
    args = dict(system=CAR, scene=None, start=START, goal=GOAL, tolerance=0.01)
    return Problem(**{**args, **changes})


@pytest.mark.parametrize("make, field", [
    (lambda: problem_with(goal=SE2(np.array([3.0, 1.0, 0.0]))), "Problem.goal"),
    (lambda: problem_with(goal=Goal(SE3.identity())), "Problem.goal"),
    (lambda: problem_with(system="car"), "Problem.system"),
    (lambda: problem_with(start=(SE3.identity(), [0, 0])), "Problem.start[0]"),
    (lambda: problem_with(start=(SE2(np.zeros(3)), [0, 0, 0])), "Problem.start[1]"),
    (lambda: problem_with(start=SE2(np.zeros(3))), "Problem.start"),
    (lambda: problem_with(tolerance=0), "Problem.tolerance"),
    (lambda: problem_with(scene=Scene([0, 0, 0], [1, 1, 1])), "Problem.scene"),
    (lambda: problem_with(plan="plan.json"), "Problem.plan"),
    (lambda: Goal(np.zeros(3)), "Goal.fibre"),
    (lambda: Goal(SE2(np.zeros((4, 3)))), "Goal.fibre"),
    (lambda: Goal(SE2(np.array([np.nan, 0.0, 0.0]))), "Goal.fibre"),
    (lambda: Goal(SE2(np.zeros(3)), "fast"), "Goal.base"),
    (lambda: Goal(SE2(np.zeros(3)), None, "yes"), "Goal.orientation"),
    (lambda: Shape("cube"), "Shape.type"),
    (lambda: Shape("box", size=[1.0, -1.0]), "Shape.size"),
    (lambda: Shape("circle", [0.0, 0.0]), "Shape.radius"),
    (lambda: Shape("box", [0, 0, 0], [1, 1, 1], orientation=[0, 0, 0, 0]),
     "Shape.orientation"),
    (lambda: Scene([0, 0], [-1, 1]), "Scene.bounds_low"),
    (lambda: Scene([0, 0], [1, 1], "point"), "Scene.robot"),
    (lambda: Scene([0, 0], [1, 1], obstacles=[Shape("circle", radius=1.0)]),
     "Scene.obstacles[0].center"),
    (lambda: Scene([0, 0], [1, 1], obstacles=[Shape("sphere", [0, 0], radius=1.0)]),
     "Scene.obstacles[0].type"),
])
def test_constructors_name_the_wrong_argument(make, field):
    with pytest.raises(InputError) as error:
        make()
    assert error.value.field == field, error.value


@pytest.fixture(scope="module")
def space_information():
    return ompl_spc.load_problem(PLAN).simple_setup().getSpaceInformation()


@pytest.mark.parametrize("make, field", [
    (lambda si: ompl_spc.RRTCorrect(si, goal_bias=1.5), "RRTCorrect.goal_bias"),
    (lambda si: ompl_spc.RRTCorrect(si, library_grid=0), "RRTCorrect.library_grid"),
    (lambda si: ompl_spc.RRTCorrect(si, correction_time="long"), "RRTCorrect.correction_time"),
    (lambda si: ompl_spc.RRTCorrect(si, seed=-1), "RRTCorrect.seed"),
    (lambda si: ompl_spc.RRTCorrect(None), "RRTCorrect.si"),
    (lambda si: ompl_spc.SymmetryPathCorrector(si, tolerance=-1),
     "SymmetryPathCorrector.tolerance"),
    (lambda si: ompl_spc.SymmetryPathCorrector(si, attempts=0),
     "SymmetryPathCorrector.attempts"),
    (lambda si: ompl_spc.SymmetryPathCorrector(si, options={"seed": 1}),
     "SymmetryPathCorrector.options"),
    (lambda si: ompl_spc.PlannerThenSPC(si, "rrt"), "PlannerThenSPC.inner"),
    (lambda si: ompl_spc.PlannerThenSPC(si, lambda s: None), "PlannerThenSPC.inner"),
    (lambda si: ompl_spc.PlannerThenSPC(si, oc.RRT, coarse=0), "PlannerThenSPC.coarse"),
    (lambda si: ompl_spc.SystemSpaceInformation("car"), "SystemSpaceInformation.system"),
    (lambda si: ompl_spc.SystemSpaceInformation(CAR), "SystemSpaceInformation.sampling_bounds"),
    (lambda si: ompl_spc.SystemSpaceInformation(CAR, None, ([0, 0], [1, 1, 1])),
     "SystemSpaceInformation.sampling_bounds"),
])
def test_ompl_facing_constructors_name_the_wrong_argument(space_information, make, field):
    with pytest.raises(InputError) as error:
        make(space_information)
    assert error.value.field == field, error.value


def test_a_checked_problem_plans():
    """What the checks let through works: a problem built in Python, without a file."""
    problem = problem_with(scene=Scene([-5, -5], [5, 5], Shape("box", size=[0.4, 0.2]),
                                       [Shape("circle", [1.5, -1.0], radius=0.5)]))
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation(), seed=3))
    ss.solve(20.0)
    found = problem.check(ompl_spc.path_to_trajectory(CAR, ss.getSolutionPath()))
    assert found.exact and found.collision_free


# --- every command checks what it reads the same way --------------------------------------
def test_simulate_refuses_controls_outside_the_limits_as_correct_does(tmp_path):
    problem = json.loads((EXAMPLES / "correct_car.json").read_text())
    problem["trajectory"]["controls"][1] = [50.0, 0.0]
    trajectory, whole = tmp_path / "t.json", tmp_path / "p.json"
    trajectory.write_text(json.dumps(problem["trajectory"]))
    whole.write_text(json.dumps(problem))
    code, out, err = run("simulate", trajectory)
    one_line(code, err, "t.json", "controls[1]", "outside the limits")
    assert out == ""
    code, _, err = run("correct", whole)
    one_line(code, err, "p.json", "trajectory.controls[1]", "outside the limits")


def test_a_batch_is_checked_whole_before_the_first_problem_runs(tmp_path):
    good = json.loads((EXAMPLES / "plan_car_free.json").read_text())
    bad = {**good, "goal": {**good["goal"], "x": "far"}}
    path = tmp_path / "p.jsonl"
    path.write_text(f"{json.dumps(good)}\n{json.dumps(bad)}\n")
    code, out, err = run("plan", path, "--time", "5")
    assert code == 2 and "Traceback" not in err, err
    lines = err.splitlines()
    error = next(i for i, line in enumerate(lines) if "line 2: goal.x" in line)
    progress = next(i for i, line in enumerate(lines) if "problem 1 of 2" in line)
    assert error < progress, err  # found before line 1 was planned
    results = [json.loads(line) for line in out.splitlines()]
    assert len(results) == 2 and "trajectory" in results[0] and "goal.x" in results[1]["error"]


HIDE = """
import importlib.abc, sys
HIDDEN = {hidden!r}
class Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in HIDDEN:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, Hide())
from ompl_spc.app.cli import main
sys.exit(main({argv!r}))
"""


@pytest.mark.parametrize("hidden, argv, pip", [
    ("ompl", ["plan", str(PLAN)], "pip install ompl"),
    ("ompl", ["demo", "car-correction", "-o", "figure.png"], "pip install ompl"),
    ("ompl", ["benchmark", "fig10", "--planners", "rrt", "-o", "out"], "pip install ompl"),
    ("fcl", ["correct", str(EXAMPLES / "correct_car_obstacles.json")],
     "pip install python-fcl"),
])
def test_a_missing_optional_package_is_one_line_naming_it(tmp_path, hidden, argv, pip):
    proc = subprocess.run([sys.executable, "-c", HIDE.format(hidden=[hidden], argv=argv)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    one_line(proc.returncode, proc.stderr, f"needs the Python package {hidden!r}", pip)
    assert not list(tmp_path.iterdir())


def test_a_factory_beside_the_problem_file_is_found(tmp_path):
    folder = tmp_path / "models"
    folder.mkdir()
    (folder / "mymodels.py").write_text((EXAMPLES / "custom_system" / "mymodels.py").read_text())
    problem = (EXAMPLES / "custom_system" / "correct_spacecraft.json").read_text()
    (folder / "p.json").write_text(problem)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code, out, err = run("correct", folder / "p.json", cwd=elsewhere)
    assert code == 0, err
    assert json.loads(out)["success"]
    (folder / "q.json").write_text(problem.replace("mymodels:", "nomodels:"))
    code, _, err = run("correct", folder / "q.json", cwd=elsewhere)
    one_line(code, err, "q.json", "system", "cannot import 'nomodels'",
             f"the current folder {elsewhere}", "PYTHONPATH", str(folder))
