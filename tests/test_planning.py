"""RRT-Correct, the SPC post-processor and ``ompl-spc plan`` on small car problems."""

import json
import time

import numpy as np
import pytest
from conftest import run
from ompl import control as oc
from ompl import tools as ot
from ompl import util as ou

import ompl_spc
from ompl_spc.app.generate import perturbed_goal, random_trajectory
from ompl_spc.bridge.spaces import fibre_base_to_state, path_to_trajectory, trajectory_to_path

ou.setLogLevel(ou.LogLevel.LOG_WARN)


@pytest.fixture(scope="module", autouse=True)
def seeded():
    ou.RNG.setSeed(7)  # OMPL accepts one seed per process


def small_problem(goal=(4.0, 2.5, 0.8), obstacles=None):
    return {"system": "car", "params": {},
            "scene": {"bounds": {"low": [-6, -6], "high": [6, 6]},
                      "robot": {"type": "box", "size": [0.4, 0.2]},
                      "obstacles": obstacles if obstacles is not None else [
                          {"type": "box", "center": [2.0, -2.5], "size": [1.0, 1.0]},
                          {"type": "circle", "center": [-3.0, 3.0], "radius": 0.7}]},
            "start": {"x": 0, "y": 0, "theta": 0.3, "v": 0, "omega": 0},
            "goal": {"x": goal[0], "y": goal[1], "theta": goal[2], "v": 0, "omega": 0},
            "tolerance": 0.01}


def check_exact(problem, trajectory):
    """Independent of the planner: re-integrated end within tolerance, no collision."""
    check = problem.check(trajectory)
    assert check.exact and check.errors.worst <= problem.tolerance and check.collision_free


def test_rrt_correct_reaches_the_goal_exactly_in_simple_setup():
    problem = ompl_spc.load_problem(small_problem())
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrect(ss.getSpaceInformation(), goal_bias=0.3, seed=2,
                                  max_iterations=300)  # work-bounded; the time a safety net
    ss.setPlanner(planner)
    assert ss.solve(600.0)
    assert ss.haveExactSolutionPath()
    trajectory = path_to_trajectory(problem.system, ss.getSolutionPath())
    check_exact(problem, trajectory)
    assert len(planner.nodes) == len(planner.parents) >= 2
    assert planner.iterations >= 1 and planner.corrections >= 1


def test_rrt_correct_stops_soon_after_the_termination_condition():
    """It checks the condition between extensions, so it stops one extension late at most;
    5 s for a 1 s limit is a safety bound that holds on a busy machine."""
    problem = ompl_spc.load_problem(small_problem(goal=(5.0, -5.0, 2.0)))
    ss = problem.simple_setup()
    ss.setPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation(), goal_bias=0.0))
    ss.setup()
    start = time.perf_counter()
    ss.solve(1.0)
    assert time.perf_counter() - start < 5.0


@pytest.mark.slow  # three RRT runs; PlannerThenSPC's tests (rrt+spc) are the fast ones
def test_corrector_closes_the_gap_of_ompl_rrt():
    """RRT to a coarse goal, then SPC: exact when it says so, and it does on most paths."""
    problem = ompl_spc.load_problem(small_problem(goal=(5.0, -4.5, 2.5)))
    exact = 0
    for _ in range(3):
        ss = problem.simple_setup()
        si = ss.getSpaceInformation()
        ss.setGoalState(problem.goal_state(), 1.0)  # a coarse goal, as RRT users set it
        ss.setPlanner(oc.RRT(si))
        assert ss.solve(20.0)
        before = path_to_trajectory(problem.system, ss.getSolutionPath())
        assert problem.check(before).errors.worst > 0.01
        corrector = ompl_spc.SymmetryPathCorrector(si, tolerance=0.01)
        try:
            fixed = corrector.correct(ss.getSolutionPath(), problem.goal_state())
        except ompl_spc.CorrectionFailed as failure:
            assert failure.reason
            continue
        check_exact(problem, path_to_trajectory(problem.system, fixed))
        exact += 1
    assert exact >= 2


def test_corrector_raises_with_a_reason():
    problem = ompl_spc.load_problem(small_problem(obstacles=[]))
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    straight = ompl_spc.Trajectory.create(problem.system, problem.start[0], [0.0, 0.0],
                                          [[0.5, 0.0], [-0.5, 0.0]], [1.0, 1.0])
    path = trajectory_to_path(si, straight)  # a straight line cannot turn to the goal
    with pytest.raises(ompl_spc.CorrectionFailed) as failure:
        ompl_spc.SymmetryPathCorrector(si).correct(path, problem.goal_state())
    assert failure.value.reason


def test_corrector_closes_a_small_gap_through_the_path_api():
    """The fast counterpart of the RRT runs above: a path ending a few stretches from the
    goal, corrected by ``correct(path, goal_state)``, reaches it on re-integration."""
    record = small_problem()
    del record["scene"]  # free positions: the random path may leave the scene's bounds
    problem = ompl_spc.load_problem(record)
    si = problem.simple_setup().getSpaceInformation()
    rng = np.random.default_rng(4)
    trajectory = random_trajectory(problem.system, rng, pieces=10, duration=(0.5, 1.0),
                                   start=problem.start)
    goal, _, _ = perturbed_goal(trajectory, rng, count=3, factors=(0.7, 1.4))
    goal_state = fibre_base_to_state(problem.system, goal, trajectory.final_base,
                                     si.allocState())
    assert trajectory.group.distance(trajectory.final_fibre, goal)[0] > 0.01
    corrector = ompl_spc.SymmetryPathCorrector(si, tolerance=0.01)
    fixed = path_to_trajectory(problem.system,
                               corrector.correct(trajectory_to_path(si, trajectory), goal_state))
    position, orientation = fixed.group.distance(fixed.reintegrated().final_fibre, goal)
    assert position <= 0.01 and orientation <= 0.01
    np.testing.assert_allclose(fixed.final_base, trajectory.final_base, atol=1e-9)


def test_planners_run_in_ompl_benchmark(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # Benchmark writes a console log into the working directory
    problem = ompl_spc.load_problem(small_problem(goal=(3.0, 1.5, 0.5)))
    ss = problem.simple_setup()
    benchmark = ot.Benchmark(ss, "small")
    benchmark.addPlanner(ompl_spc.RRTCorrect(ss.getSpaceInformation()))
    benchmark.addPlanner(ompl_spc.PlannerThenSPC(ss.getSpaceInformation(), oc.RRT))
    request = ot.Request(2.0, 1000.0, 1)
    request.displayProgress = False
    benchmark.benchmark(request)
    log = tmp_path / "small.log"
    benchmark.saveResultsToFile(str(log))
    text = log.read_text()
    assert "RRTCorrect" in text and "RRT+SPC" in text
    del benchmark


def run_plan(tmp_path, *args):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(small_problem(goal=(3.0, 1.5, 0.5))))
    return run("plan", path, *args)


def test_plan_command_is_deterministic_for_a_seed(tmp_path):
    runs = [run_plan(tmp_path, "--planner", "rrt-correct", "--time", "20", "--seed", "3")
            for _ in range(2)]
    (code, out, err), (_, out2, _) = runs
    assert code == 0, err
    first, second = json.loads(out), json.loads(out2)
    assert first["exact"] and first["goal_error"] <= 0.01
    for key in ("solved", "exact", "trajectory", "final_state", "goal_error", "time_s"):
        assert key in first
    assert first["trajectory"] == second["trajectory"]


def test_plan_command_rejects_unusable_planner(tmp_path):
    code, out, err = run_plan(tmp_path, "--planner", "sst")
    assert code == 2 and "--planner" in err and "SST" in err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
