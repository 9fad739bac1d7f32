"""Closed-loop tracking (paper section 7): the simulator, the Tracker and ``ompl-spc track``."""

import json

import numpy as np
import pytest
from conftest import EXAMPLES, run

from ompl_spc.app import generate
from ompl_spc.bridge.problem import load_problem
from ompl_spc.bridge.tracking import Tracker, TrackingOptions, track
from ompl_spc.core.errors import InputError
from ompl_spc.core.simulation import Disturbance, Simulation

TRACK_SEGWAY = EXAMPLES / "track_segway.json"


def problem_for(system, k=0):
    return load_problem(generate.tracking_problem(np.random.default_rng([k, 90]),
                                                  system=system, pieces=12))


@pytest.mark.parametrize("system", ["segway", "car", "needle"])
def test_without_disturbance_the_plan_executes_as_planned(system):
    problem = problem_for(system)
    plan = problem.plan
    robot = Simulation(problem.system, plan.start_fibre, plan.start_base,
                       Disturbance.default(problem.system).without_noise(),
                       np.random.default_rng(0))
    for u, d in zip(plan.controls, plan.durations):
        robot.step(u, d)
    end = plan.final_fibre
    assert np.allclose(np.real(robot.fibre.translation), np.real(end.translation), atol=1e-6)
    assert np.allclose(robot.base, plan.final_base, atol=1e-9)


def test_open_loop_with_the_default_disturbances_misses_by_decimetres():
    misses = [track(problem_for("segway", k), seed=s, options=TrackingOptions(open_loop=True))
              .errors.position for k in range(3) for s in range(2)]
    assert 0.1 <= np.median(misses) <= 1.5, misses


@pytest.mark.parametrize("system, gain", [("segway", 4), ("car", 4), ("needle", 4)])
def test_closed_loop_ends_nearer_the_goal_than_open_loop_and_never_collides(system, gain):
    """Nearer by ``gain`` at least: the needle too, whose per-run curvature error the
    corrections learn (the online estimate)."""
    closed, opened = [], []
    for seed in range(3):
        problem = problem_for(system, seed)
        result = track(problem, seed=seed)
        assert result.collision_free
        assert result.corrections > 0 and result.cycle_times
        closed.append(result.errors.position)
        opened.append(track(problem, seed=seed, options=TrackingOptions(open_loop=True))
                      .errors.position)
    assert np.median(closed) * gain < np.median(opened), (closed, opened)
    assert np.median(closed) <= 0.1, closed


@pytest.mark.parametrize("system", ["car", "needle"])
def test_a_cycle_spends_at_most_its_counted_work(system):
    """Each cycle's solver iterations stay within the budget its options name (its goals
    share the cycle's iterations, each tried with and without the clearance; after failed
    cycles up to ``escalation`` times that), and some cycles work."""
    problem = problem_for(system, 1)
    budget = 40 if system == "car" else 20
    for escalation in (1, 3):
        options = TrackingOptions(planar_iterations=40, spatial_iterations=20,
                                  escalation=escalation)
        result = track(problem, seed=1, options=options)
        assert result.cycle_iterations
        assert max(result.cycle_iterations) <= 2 * budget * escalation
        assert sum(result.cycle_iterations) > 0


def test_a_seed_repeats_a_run_exactly():
    problem = problem_for("segway", 1)
    first, second = track(problem, seed=5), track(problem, seed=5)
    assert first.errors.position == second.errors.position
    assert first.corrections == second.corrections
    other = track(problem, seed=6)
    assert other.errors.position != first.errors.position


def test_tracker_driven_step_by_step_from_ones_own_loop():
    """A user's loop: measurement in, controls out; corrections come every period."""
    problem = problem_for("segway", 2)
    options = TrackingOptions(period=0.4)
    tracker = Tracker(problem, problem.plan, options)
    robot = Simulation(problem.system, *problem.start, Disturbance.default(problem.system),
                       np.random.default_rng(3))
    low, high = problem.system.limits.control_bounds()
    steps = 0
    while not tracker.done:
        u = tracker.controls(*robot.measure(), 0.05)
        assert u.shape == (2,) and np.all(u >= low - 1e-9) and np.all(u <= high + 1e-9)
        robot.step(u, 0.05)
        steps += 1
    assert len(tracker.cycles) >= int(problem.plan.duration / options.period) - 1
    assert problem.goal.errors(robot.fibre, robot.base).position < 0.15
    assert tracker.time == pytest.approx(steps * 0.05)


def test_track_command_writes_the_contract(tmp_path):
    out = tmp_path / "track.json"
    code, _, err = run("track", TRACK_SEGWAY, "--seed", "2", "-o", out)
    result = json.loads(out.read_text())
    assert code == (0 if result["reached"] else 1), err
    for key in ("reached", "final_state", "position_error", "executed", "corrections",
                "replans", "replan_log", "model", "cycle_times_s", "cycle_cpu_times_s",
                "cycle_iterations"):
        assert key in result
    model = result["model"]
    assert set(model["true"]) == set(model["estimate"]) == set(model["std"]) == {
        "turn_scale", "speed_scale", "turn_bias"}
    assert len(model["estimates"]) >= 2 and model["estimates"][-1]["values"] == model["estimate"]
    assert result["replans"] == sum(r["outcome"] != "none" for r in result["replan_log"])
    assert result["corrections"] > 0 and len(result["cycle_times_s"]) >= result["corrections"]
    assert len(result["cycle_iterations"]) == len(result["cycle_times_s"])
    final = result["executed"][-1]
    assert final == result["final_state"]
    goal = json.loads(TRACK_SEGWAY.read_text())["goal"]
    gap = np.hypot(final["x"] - goal["x"], final["y"] - goal["y"])
    assert gap == pytest.approx(result["position_error"], abs=1e-9)
    code, _, _ = run("track", TRACK_SEGWAY, "--seed", "2", "--open-loop", "-o", out)
    opened = json.loads(out.read_text())
    assert opened["corrections"] == 0 and opened["cycle_times_s"] == []
    assert opened["model"]["estimate"] is None and opened["model"]["true"] == model["true"]
    assert opened["position_error"] > result["position_error"]


@pytest.mark.parametrize("field", ["planar_iterations", "spatial_iterations", "escalation",
                                   "correction_iterations", "position_horizon"])
def test_bad_tracking_option_names_the_field(field):
    with pytest.raises(InputError, match=field):
        TrackingOptions(**{field: 0})


@pytest.mark.parametrize("change, field", [
    ({"disturbance": {"drfit": 0.1}}, "drift"),
    ({"disturbance": {"pose_noise": [0.01, -1]}}, "pose_noise"),
    ({"disturbance": {"step": 5}}, "step"),
])
def test_bad_disturbance_is_one_line_naming_the_field(tmp_path, change, field):
    problem = json.loads(TRACK_SEGWAY.read_text()) | change
    path = tmp_path / "p.json"
    path.write_text(json.dumps(problem))
    code, _, err = run("track", path)
    assert code == 2 and "Traceback" not in err and len(err.splitlines()) == 1
    assert field in err


def test_plan_from_elsewhere_is_refused(tmp_path):
    problem = json.loads(TRACK_SEGWAY.read_text())
    problem["plan"]["start"]["x"] += 1.0
    path = tmp_path / "p.json"
    path.write_text(json.dumps(problem))
    code, _, err = run("track", path)
    assert code == 2 and "plan.start" in err
