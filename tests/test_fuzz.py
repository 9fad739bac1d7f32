"""Fuzzing: random mutations of valid problem files never end in anything but a result or
a named ``InputError`` (exit 0, 1 or 2, never a traceback), and SPC never calls a path a
success that an independent check rejects."""

import copy
import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from conftest import EXAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_integration import reference_knots  # the DOP853 reference of the integration tests

from ompl_spc.app import generate
from ompl_spc.app.cli import main
from ompl_spc.bridge.problem import load_problem
from ompl_spc.core.errors import InputError
from ompl_spc.correction import correct
from ompl_spc.formats import parse_scene

VALID = {
    "correct": [json.loads(line) for line in
                (EXAMPLES / "correct_obstacles.jsonl").read_text().splitlines()[::7]]
    + [json.loads((EXAMPLES / "correct_needle.json").read_text())],
    "simulate": [json.loads(line) for line in
                 (EXAMPLES / "simulate.jsonl").read_text().splitlines()],
    "plan": [json.loads((EXAMPLES / "plan_car.json").read_text()),
             json.loads((EXAMPLES / "plan_car_free.json").read_text())],
}
JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-10**12, 10**12)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=3),
    max_leaves=8)


def nodes(obj, path=()):
    """Every (path, value) inside a JSON object."""
    yield path, obj
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from nodes(value, (*path, key))
    elif isinstance(obj, list):
        for i, value in enumerate(obj[:6]):
            yield from nodes(value, (*path, i))


@st.composite
def mutated(draw, command):
    record = copy.deepcopy(draw(st.sampled_from(VALID[command])))
    for _ in range(draw(st.integers(1, 3))):
        places = list(nodes(record))
        path, value = draw(st.sampled_from(places))
        if not path:
            continue
        parent = record
        for key in path[:-1]:
            parent = parent[key]
        operation = draw(st.sampled_from(["replace", "delete", "add", "scale"]))
        if operation == "replace":
            parent[path[-1]] = draw(JSON_VALUES)
        elif operation == "delete":
            del parent[path[-1]]
        elif operation == "add" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=6))] = draw(JSON_VALUES)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[path[-1]] = value * draw(st.sampled_from([-1, 0, 1e-9, 1e9, 1.0001]))
    return record


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def survives(folder, record, *command):
    """``ompl-spc COMMAND`` on the record, in this process: a result (exit 0 or 1), or
    exit 2 and one line naming the file; any other exception fails the test."""
    path = folder / "problem.json"
    path.write_text(json.dumps(record))
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main([command[0], str(path), *command[1:]])
    if code == 2:
        assert err.getvalue().count("\n") == 1 and str(path) in err.getvalue(), err.getvalue()
    else:  # unsolved: one line saying so
        assert code in (0, 1) and err.getvalue().count("\n") == code, (code, err.getvalue())
        result = json.loads(out.getvalue())
        assert {"correct": "success", "simulate": "final_state"}[command[0]] in result


def test_a_line_break_in_a_field_name_keeps_the_error_on_one_line(folder, capsys):
    record = copy.deepcopy(VALID["simulate"][0])
    record["start"]["a\nb"] = 1.0
    path = folder / "problem.json"
    path.write_text(json.dumps(record))
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "start.a\\nb: unknown field" in err


FUZZ = settings(max_examples=120, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FUZZ
@given(mutated("correct"))
def test_mutated_correction_problems(folder, record):
    survives(folder, record, "correct", "--time-budget", "0.05")


@FUZZ
@given(mutated("simulate"))
def test_mutated_trajectories(folder, record):
    survives(folder, record, "simulate")


@FUZZ
@given(mutated("plan"))
def test_mutated_planning_problems(record):
    try:
        problem = load_problem(record)
    except InputError as err:
        assert str(err)
        return
    assert problem.tolerance > 0
    assert problem.simple_setup().getGoal().getThreshold() == problem.tolerance


# --- SPC never reports a success an independent check rejects ----------------------------
def exactly_clear(trajectory, scene_json, step=0.005):
    """Every 5 ms the point robot is outside every disc/ball (plain geometry)."""
    points = np.real(trajectory.sample(step).fibre.translation)
    for obstacle in scene_json["obstacles"]:
        gaps = np.linalg.norm(points - np.asarray(obstacle["center"]), axis=1)
        if np.any(gaps <= obstacle["radius"]):
            return False
    return True


def random_problem(seed):
    """A random path, a goal near its end (reached by stretching pieces of it, or a random
    pose nearby), and discs near the path: (trajectory, goal, scene JSON, stretched)."""
    rng = np.random.default_rng(seed)
    name = rng.choice(["car", "segway", "needle"])
    system = generate.system_by_name(name, rng)
    trajectory = generate.random_trajectory(system, rng, pieces=int(rng.integers(3, 16)),
                                            duration=(0.2, 1.2))
    stretched = rng.random() < 0.6
    if stretched:
        goal = generate.perturbed_goal(trajectory, rng, count=int(rng.integers(1, 5)),
                                       factors=(0.5, 2.0)).goal
    else:
        dim = system.group.dim
        goal = trajectory.final_fibre.compose(system.group.exp(rng.normal(0, 0.5, dim)))
    points = np.real(trajectory.sample(0.1).fibre.translation)
    obstacles = []
    for _ in range(int(rng.integers(0, 4))):
        center = points[rng.integers(len(points))] + rng.normal(0, 0.6, points.shape[1])
        obstacles.append({"type": "circle" if points.shape[1] == 2 else "sphere",
                          "center": center.tolist(), "radius": float(rng.uniform(0.05, 0.4))})
    scene_json = {"bounds": {"low": (points.min(0) - 5).tolist(),
                             "high": (points.max(0) + 5).tolist()}, "obstacles": obstacles}
    return trajectory, goal, scene_json, stretched


def assert_verified(out, goal, tolerance, scene_json):
    """``out`` ends within ``tolerance`` of ``goal`` by an independent integration, keeps
    the limits and (with obstacles) is clear of them by plain geometry."""
    fibres, bases = reference_knots(out.system, out.start_fibre, out.start_base, out.controls,
                                    out.durations)  # DOP853, independent of our integrator
    position, orientation = out.group.distance(fibres[-1], goal)
    slack = tolerance * (1 + 1e-6) + 1e-9
    assert position <= slack and orientation <= slack
    low, high = out.system.limits.control_bounds()
    assert np.all(out.controls >= low - 1e-9) and np.all(out.controls <= high + 1e-9)
    low, high = out.system.limits.base_bounds()
    assert np.all(bases >= low - 1e-9) and np.all(bases <= high + 1e-9)
    assert np.all(out.durations >= 0) and out.durations.sum() > 0
    if scene_json["obstacles"]:
        assert exactly_clear(out, scene_json)


SEEDS = range(24)


def test_a_success_is_verified_and_a_failure_returns_the_input_path():
    """Each result is a success an independent check confirms, or a failure that says why
    and hands back the path it was given (never an unverified one); and most goals made by
    stretching pieces are reached (9 of 12 when written).  The budget is work (40 solver
    iterations), so the counts are the same on any machine."""
    reached = stretched_goals = 0
    for seed in SEEDS:
        trajectory, goal, scene_json, stretched = random_problem(seed)
        tolerance = (1e-3, 1e-2)[seed % 2]
        scene = parse_scene(scene_json, trajectory.system) if scene_json["obstacles"] else None
        result = correct(trajectory, goal, tolerance, scene=scene, max_iterations=40)
        if result.success:
            assert_verified(result.trajectory, goal, tolerance, scene_json)
        else:
            assert result.trajectory is trajectory and result.message
        stretched_goals += stretched
        reached += stretched and result.success
    assert stretched_goals >= 10 and 3 * reached >= 2 * stretched_goals, (reached,
                                                                           stretched_goals)
