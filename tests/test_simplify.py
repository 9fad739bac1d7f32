"""The simplifier: shorter exact paths, re-verified, for every kind of system, with and
without obstacles; its OMPL objectives, the corrector's ``simplify``, anytime RRT-Correct,
the command line and the benchmark's progress rows."""

import copy
import io
import json
import sqlite3
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from conftest import EXAMPLES, ROOT, python, run
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz import JSON_VALUES, nodes

import ompl_spc
from ompl_spc.app import benchmark_log
from ompl_spc.app.benchmark import progress_rows
from ompl_spc.app.cli import main
from ompl_spc.app.generate import correction_record, random_trajectory, tracking_problem
from ompl_spc.bridge.spaces import fibre_base_to_state
from ompl_spc.correction import Objective, SimplifyOptions, simplify, verify_path
from ompl_spc.formats import trajectory_json

WORK = 1500  # iterations of one simplification in these tests


def exact_in_scene(system, seed):
    """A problem whose plan ends at its goal exactly, obstacles beside the plan."""
    problem = ompl_spc.load_problem(tracking_problem(np.random.default_rng(seed), system))
    plan = problem.plan
    return problem, plan, ompl_spc.Goal(plan.final_fibre, plan.final_base)


def assert_simplified(result, source, goal, tolerance, scene):
    """Exact (re-integrated), collision free, limits kept, same start, no costlier."""
    assert result.success, result.message
    check = verify_path(source, result.trajectory, goal, tolerance, scene)
    assert check.ok, check.reason
    assert result.cost_after <= result.cost_before
    assert result.cost_after == pytest.approx(Objective(result.objective).cost(
        result.trajectory))
    assert result.iterations <= WORK + 100  # one step's work over, at most
    assert sum(result.gains.values()) == pytest.approx(result.cost_before - result.cost_after)


@pytest.mark.parametrize("system", ["car", "segway", "needle"])
def test_simplified_paths_are_exact_collision_free_and_shorter(system):
    problem, plan, goal = exact_in_scene(system, 3)
    result = simplify(plan, goal, problem.tolerance, scene=problem.scene, max_iterations=WORK)
    assert_simplified(result, plan, goal, problem.tolerance, problem.scene)
    assert result.cost_after < 0.95 * result.cost_before
    assert problem.check(result.trajectory).exact  # the planning problem's own check


def test_same_seed_same_path_other_seed_other_work():
    problem, plan, goal = exact_in_scene("car", 4)
    runs = [simplify(plan, goal, problem.tolerance, scene=problem.scene, max_iterations=WORK,
                     seed=seed) for seed in (1, 1, 2)]
    first, again, other = runs
    assert np.array_equal(first.trajectory.controls, again.trajectory.controls)
    assert np.array_equal(first.trajectory.durations, again.trajectory.durations)
    assert (first.attempts, first.iterations) == (again.attempts, again.iterations)
    assert not np.array_equal(first.trajectory.durations, other.trajectory.durations)


def test_without_a_scene_and_for_a_system_of_ones_own():
    """A boat on SE(2) that slips in turns, defined here, in free space; and the length."""
    def twist(z):
        return np.stack([z[..., 0], 0.2 * z[..., 0] * z[..., 1], z[..., 1]], -1)

    boat = ompl_spc.SymmetricSystem(
        name="simplify-boat", group="SE2", base=["u", "r"], controls=["du", "dr"],
        limits={"u": [0.0, 2.0], "r": [-1.0, 1.0], "du": [-1.0, 1.0], "dr": [-1.0, 1.0]},
        twist=twist)
    path = random_trajectory(boat, np.random.default_rng(2), pieces=16, duration=(0.5, 1.0))
    goal = ompl_spc.Goal(path.final_fibre, path.final_base)
    for objective in ("duration", "length"):
        result = simplify(path, goal, 1e-3, objective=objective, max_iterations=WORK)
        assert_simplified(result, path, goal, 1e-3, None)
        assert result.objective == objective and result.gain > 0.05


def test_a_function_as_objective_and_the_stretches_alone():
    """A cost of one's own (time spent turning) is minimised too; without shortcuts
    (no candidate pairs) the stretch optimisation alone keeps the base curve."""
    problem, plan, goal = exact_in_scene("segway", 5)

    def turning(trajectory):
        turn = np.abs(trajectory.base_knots[:-1, 1]) + np.abs(trajectory.base_knots[1:, 1])
        return float(0.5 * turn @ trajectory.durations)

    result = simplify(plan, goal, problem.tolerance, objective=turning, max_iterations=WORK)
    assert result.success and result.objective == "turning"
    assert turning(result.trajectory) == pytest.approx(result.cost_after)
    assert result.cost_after < result.cost_before
    only = SimplifyOptions(pairs=0)
    result = simplify(plan, goal, problem.tolerance, options=only, max_iterations=WORK)
    assert result.success and result.gains["stretch"] > 0 and result.shortcuts == 0
    assert ompl_spc.correction.same_base_curve(plan, result.trajectory)


def test_a_path_that_misses_its_goal_is_refused_without_work():
    problem, plan, goal = exact_in_scene("car", 3)
    far = ompl_spc.Goal(plan.final_fibre.compose(ompl_spc.SE2(np.array([1.0, 0.0, 0.0]))),
                        plan.final_base)
    result = simplify(plan, far, 0.01, max_iterations=WORK)
    assert not result.success and result.iterations == 0
    assert "misses the goal" in result.message and result.trajectory is plan
    assert simplify(plan, goal, 0.01, max_iterations=0).cost_after == plan.duration


def test_bad_arguments_name_themselves():
    problem, plan, goal = exact_in_scene("car", 3)
    with pytest.raises(ompl_spc.InputError, match="^objective: must be one of duration"):
        simplify(plan, goal, 0.01, objective="speed")
    with pytest.raises(ompl_spc.InputError, match="^tries: must be"):
        SimplifyOptions(tries=0)
    spacecraft = ompl_spc.SymmetricSystem(
        name="simplify-spacecraft", group="SO3", base=["wx", "wy", "wz"],
        controls=["ax", "ay", "az"], limits={k: [-1.0, 1.0] for k in
                                            ("wx", "wy", "wz", "ax", "ay", "az")},
        twist=lambda z: z)
    turn = random_trajectory(spacecraft, np.random.default_rng(1), pieces=4)
    with pytest.raises(ompl_spc.InputError, match="'length' needs a position"):
        simplify(turn, ompl_spc.Goal(turn.final_fibre), 0.01, objective="length")


# --- OMPL ---------------------------------------------------------------------------------
def test_objectives_are_recognised_by_class():
    from ompl import base as ob

    from ompl_spc.bridge.objectives import problem_objective

    problem = ompl_spc.load_problem(EXAMPLES / "plan_car_free.json")
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    pdef = ss.getProblemDefinition()
    assert problem_objective(pdef, si) is None
    seen = {}
    for name in ("duration", "length"):
        ss.setOptimizationObjective(ompl_spc.make_objective(si, name))
        seen[name] = problem_objective(pdef, si)
    ss.setOptimizationObjective(ob.StateCostIntegralObjective(si, False))
    other = problem_objective(pdef, si)
    assert seen == {"duration": "duration", "length": "length"} and callable(other)
    duration = ompl_spc.DurationObjective(si)
    a, b = problem.start_state(), problem.goal_state()
    gap = np.linalg.norm(problem.goal.position - problem.start[0].translation)
    assert duration.motionCost(a, b).value() == pytest.approx(gap / 2.0)  # at 2 m/s
    del ss


def test_the_corrector_simplifies_an_exact_path_control():
    problem, plan, goal = exact_in_scene("car", 6)
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    corrector = ompl_spc.SymmetryPathCorrector(si, tolerance=0.01, max_iterations=WORK)
    goal_state = fibre_base_to_state(problem.system, goal.fibre, goal.base, si.allocState())
    shorter = corrector.simplify(ompl_spc.trajectory_to_path(si, plan), goal_state)
    found = ompl_spc.path_to_trajectory(problem.system, shorter)
    assert found.duration < plan.duration and problem.check(found).exact
    with pytest.raises(ompl_spc.CorrectionFailed, match="misses the goal"):
        corrector.simplify(ompl_spc.trajectory_to_path(si, plan.prefix(5.0)), goal_state)
    del ss


def test_planner_then_spc_simplifies_with_an_objective():
    from ompl import control as oc
    from ompl import util as ou

    ou.RNG.setSeed(3)
    rest = {"v": 0.0, "omega": 0.0}
    problem = ompl_spc.load_problem({"system": "car", "start": {"x": 0, "y": 0, "theta": 0,
                                                                **rest},
                                     "goal": {"x": 3, "y": 1, "theta": 0.5, **rest}})
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ompl_spc.make_objective(si, "duration"))
    planner = ompl_spc.PlannerThenSPC(si, oc.RRT, max_iterations=WORK)
    ss.setPlanner(planner)
    assert ss.solve(60.0) and planner.corrected
    found = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    (_, before), (_, after) = planner.improvements
    assert problem.check(found).exact and found.duration == pytest.approx(after)
    assert after <= before
    assert planner.simplified.success
    del ss


def anytime(iterations):
    """RRT-Correct with a duration objective, seeded, for ``iterations`` tree iterations."""
    problem = ompl_spc.load_problem(EXAMPLES / "plan_car.json")
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ompl_spc.make_objective(si, "duration"))
    planner = ompl_spc.RRTCorrect(si, seed=4, max_iterations=iterations)
    planner.simplify_iterations = WORK
    ss.setPlanner(planner)
    ss.solve(600.0)  # a safety net: the iterations end the run
    found = ompl_spc.path_to_trajectory(problem.system, ss.getSolutionPath())
    out = problem, found, planner.first_exact, list(planner.improvements)
    del ss
    return out


@pytest.mark.slow
def test_anytime_rrt_correct_improves_with_more_iterations():
    problem, short, first, improvements = anytime(60)
    _, longer, first_again, more = anytime(180)
    assert first is not None and np.array_equal(first.durations, first_again.durations)
    assert [c for _, c in more[:len(improvements)]] == [c for _, c in improvements]
    for found in (short, longer):
        assert problem.check(found).exact
    costs = [c for _, c in more]
    assert costs == sorted(costs, reverse=True) and len(set(costs)) == len(costs)
    assert longer.duration <= short.duration < first.duration


def test_guide_example_simplifies_and_searches_on():
    readme = (ROOT / "docs" / "guide.md").read_text()
    (code,) = [b.split("```")[0] for b in readme.split("```python\n")[1:]
               if "corrector.simplify(" in b]
    proc = python("-c", code, cwd=ROOT)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    simplified, anytime = proc.stdout.splitlines()
    before, after = (float(x) for x in simplified.split(": ")[1].split(" s,")[0].split(" s -> "))
    assert after < before and simplified.endswith("exact")
    first, best = (float(anytime.split(f"{word} ")[1].split(" s")[0])
                   for word in ("first exact", "best"))
    assert best < first and ", exact [" in anytime and "leaked" not in proc.stderr


# --- files, command line, benchmark ---------------------------------------------------
def test_command_line_simplifies_a_correction_problem_and_a_plan_result(tmp_path):
    problem, plan, goal = exact_in_scene("car", 7)
    record = correction_record(plan, goal.fibre, tolerance=0.01,
                               scene=json.loads(json.dumps(tracking_problem(
                                   np.random.default_rng(7), "car")["scene"])))
    path = tmp_path / "correct.json"
    path.write_text(json.dumps(record))
    code, out, err = run("simplify", path, "--iterations", WORK, "-q")
    assert code == 0, err
    result = json.loads(out)
    assert result["success"] and result["status"] == 0
    assert result["cost_after"] < result["cost_before"] == pytest.approx(plan.duration)
    assert result["objective"] == "duration" and result["position_error"] <= 0.01
    planning = tracking_problem(np.random.default_rng(7), "car")
    problem_file = tmp_path / "problem.json"
    problem_file.write_text(json.dumps(planning))
    plan_result = {"solved": True, "approximate": False, "exact": True, "planner": "given",
                   "time_s": 0.0, "trajectory": trajectory_json(plan)}
    result_file = tmp_path / "plan.json"
    result_file.write_text(json.dumps(plan_result))
    code, out, err = run("simplify", result_file, "--problem", problem_file, "--objective",
                         "length", "--iterations", WORK, "-q")
    assert code == 0, err
    assert json.loads(out)["objective"] == "length"
    code, out, err = run("simplify", result_file, "-q")
    assert code == 2 and err.count("\n") == 1 and "--problem: needed for a plan result" in err
    code, out, err = run("simplify", result_file, "--objective", "speed")
    assert code == 2 and err.count("\n") == 1 and "--objective" in err


def test_command_line_anytime_plan_reports_its_improvements():
    """The README's anytime example: bounded by its tree iterations, the time a safety net."""
    code, out, err = run("plan", EXAMPLES / "plan_car.json", "--optimize", "duration",
                         "--iterations", "80", "--time", "600", "-q")
    assert code == 0, err
    result = json.loads(out)
    costs = [step["cost"] for step in result["improvements"]]
    times = [step["time_s"] for step in result["improvements"]]
    assert result["exact"] and result["objective"] == "duration" and len(costs) >= 2
    assert costs == sorted(costs, reverse=True) and times == sorted(times)
    assert costs[-1] == pytest.approx(result["path_duration"], rel=1e-9)


def test_command_line_reports_a_path_that_misses_as_not_solved(tmp_path):
    problem, plan, goal = exact_in_scene("car", 3)
    record = correction_record(plan.prefix(5.0), goal.fibre, tolerance=0.01)
    record["goal"].pop("v"), record["goal"].pop("omega")
    path = tmp_path / "short.json"
    path.write_text(json.dumps(record))
    code, out, err = run("simplify", path)
    assert code == 1 and not json.loads(out)["success"] and "misses the goal" in err


SIMPLIFY_INPUTS = [json.loads((EXAMPLES / "simplify_car.json").read_text()),
                   {"solved": True, "approximate": False, "exact": True, "planner": "given",
                    "trajectory": json.loads((EXAMPLES / "simplify_car.json").read_text())[
                        "trajectory"]}]


@st.composite
def mutated_input(draw):
    """A simplify input with one to three of its values replaced, deleted or added."""
    record = copy.deepcopy(draw(st.sampled_from(SIMPLIFY_INPUTS)))
    for _ in range(draw(st.integers(1, 3))):
        path, _ = draw(st.sampled_from(list(nodes(record))))
        if not path:
            continue
        parent = record
        for key in path[:-1]:
            parent = parent[key]
        operation = draw(st.sampled_from(["replace", "delete", "add"]))
        if operation == "replace":
            parent[path[-1]] = draw(JSON_VALUES)
        elif operation == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=6))] = draw(JSON_VALUES)
    return record


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(mutated_input())
def test_mutated_inputs_get_a_result_or_one_named_error(tmp_path, record):
    """Never a traceback: a verified result (0), the input's failed check (1, one line), or
    bad input (2, one line naming the file)."""
    path = tmp_path / "input.json"
    path.write_text(json.dumps(record))
    tracking = tmp_path / "problem.json"
    tracking.write_text(json.dumps(tracking_problem(np.random.default_rng(12), "car")))
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["simplify", str(path), "--problem", str(tracking), "--iterations", "50",
                     "-q"])
    if code == 2:
        assert err.getvalue().count("\n") == 1 and str(path) in err.getvalue(), err.getvalue()
    else:
        assert code in (0, 1) and err.getvalue().count("\n") == code, (code, err.getvalue())
        assert json.loads(out.getvalue())["success"] == (code == 0)


def test_progress_series_follow_ompls_log_format():
    rows = progress_rows([(0.12, 9.0), (0.31, 7.5)], 0.4, 0.1)
    assert rows == [(0.1, np.inf), (0.2, 9.0), (pytest.approx(0.3), 9.0), (0.4, 7.5)]
    one = ("OMPL version 2.0.1\nExperiment e\n1 seconds per run\n1 runs per planner\n"
           "0.5 seconds spent to collect the data\n1 planners\nA\n0 common properties\n"
           "1 properties for each run\nt REAL\n1 runs\n0.1; \n.\n")
    with_rows = benchmark_log.with_progress(one, ["time REAL", "best cost REAL"], rows[:2])
    assert "2 progress properties for each run\ntime REAL\nbest cost REAL\n1 runs\n" \
        "0.1,inf,;0.2,9.0,;\n.\n" in with_rows
    merged = benchmark_log.merge([with_rows, one])  # the second run has no series
    assert merged.endswith("2 runs\n0.1; \n0.1; \n2 progress properties for each run\n"
                           "time REAL\nbest cost REAL\n2 runs\n0.1,inf,;0.2,9.0,;\n\n.\n")


@pytest.mark.slow
def test_benchmark_writes_cost_against_time_into_the_progress_table(tmp_path):
    out = tmp_path / "out"
    code, _, err = run("benchmark", EXAMPLES / "plan_car.json", "--planners",
                       "rrt-correct,rrt+spc,rrt", "--runs", "1", "--time", "8", "--optimize",
                       "duration", "-o", out, "-q")
    assert code == 0, err
    with sqlite3.connect(out / "benchmark.db") as db:
        columns = {row[1]: row[2] for row in db.execute("pragma table_info(progress)")}
        rows = db.execute(  # the join Planner Arena makes of runs and progress
            "select c.name, p.time, p.best_cost, r.path_duration, r.time_to_exact from "
            "progress p join runs r on r.id = p.runid join plannerConfigs c on "
            "c.id = r.plannerid order by c.name, p.time").fetchall()
        runs = dict(db.execute("select c.name, r.verified_exact from runs r join "
                               "plannerConfigs c on c.id = r.plannerid"))
    assert columns["time"] == "REAL" and columns["best_cost"] == "REAL"
    assert {name for name, *_ in rows} == {"control_RRTCorrect", "control_RRT+SPC"}  # ours
    assert runs["control_RRTCorrect"] == 1 and runs["control_RRT"] == 0
    for name in [n for n in ("control_RRTCorrect", "control_RRT+SPC") if runs[n]]:
        mine = [(t, c, d, first) for n, t, c, d, first in rows if n == name]
        costs = [c for _, c, _, _ in mine if c is not None]
        assert costs == sorted(costs, reverse=True)  # best cost never rises
        assert costs[-1] == pytest.approx(mine[0][2])  # the run's path is the best one
        assert mine[0][3] < mine[-1][0]  # its first exact path came before the end
    summary = (out / "summary.md").read_text()
    assert "median duration" in summary and "median length" in summary
