"""Online estimation of the model error (core/estimation.py) and what the tracker does with
it: corrections integrate the estimate, replans stay within their bound, runs repeat."""

from dataclasses import replace

import numpy as np
import pytest

import ompl_spc
from ompl_spc.app import generate
from ompl_spc.bridge.planners import plan as plan_with
from ompl_spc.bridge.problem import load_problem
from ompl_spc.bridge.tracking import REPLAN_GROWTH, REPLAN_SLACK, TrackingOptions, track
from ompl_spc.core.errors import InputError
from ompl_spc.core.estimation import EstimatorSettings, ModelEstimator
from ompl_spc.core.simulation import Disturbance, Simulation


def problem_for(system, k=0, pieces=12):
    return load_problem(generate.tracking_problem(np.random.default_rng([k, 90]),
                                                  system=system, pieces=pieces))


def estimate_open_loop(problem, disturbance, seed, truth=None, window=0.5, settings=None):
    """Execute the plan's controls on a simulated robot (integrating ``truth``, the
    problem's system by default, under ``disturbance``) and feed the estimator a window
    every ``window`` s, as the tracker does.  Returns (estimator, the run's true model)."""
    plan, step = problem.plan, disturbance.step
    robot = Simulation(truth or problem.system, *problem.start, disturbance,
                       np.random.default_rng(seed))
    estimator = ModelEstimator(problem.system, settings)
    since = window
    for u, duration in zip(plan.controls, plan.durations):
        for _ in range(int(round(duration / step))):
            fibre, base = robot.measure()
            if since >= window - 1e-9:
                estimator.measured(fibre, robot.time)
                since = 0.0
            estimator.moved(base, u, step)
            robot.step(u, step)
            since += step
    estimator.measured(robot.measure()[0], robot.time)
    return estimator, robot.true_model


@pytest.mark.parametrize("truth", [0.9, 1.12])
def test_the_needle_curvature_scale_is_learnt_within_one_percent(truth):
    """Only the model is off, the pose measured with noise: the estimate converges on the
    true curvature scale, and its standard deviation says how well."""
    problem = problem_for("needle")
    quiet = Disturbance.default(problem.system).without_noise()
    disturbance = replace(quiet, pose_noise=(0.003, 0.002))
    settings = EstimatorSettings(position_noise=0.003, angle_noise=0.002)
    estimator, model = estimate_open_loop(
        problem, disturbance, 1, problem.system.with_model(curvature_scale=truth),
        settings=settings)
    assert model == {"curvature_scale": truth}
    final = estimator.history[-1]
    assert estimator.updates == len(estimator.history) - 1 >= 10
    assert abs(final.values["curvature_scale"] - truth) < 0.01 * truth, final
    assert final.std["curvature_scale"] < estimator.history[0].std["curvature_scale"] / 5
    assert abs(final.values["curvature_scale"] - truth) < 4 * final.std["curvature_scale"]
    assert estimator.system.model["curvature_scale"] == final.values["curvature_scale"]


@pytest.mark.parametrize("system", ["car", "segway"])
def test_speed_scale_and_turn_bias_are_learnt_under_the_default_disturbances(system):
    problem = problem_for(system, 1, pieces=20)
    disturbance = Disturbance.default(problem.system, model_error={
        "speed_scale": 0.05, "turn_scale": 0.0, "turn_bias": 0.02})
    estimator, truth = estimate_open_loop(problem, disturbance, seed=4)
    prior, final = estimator.history[0], estimator.history[-1]
    for name in ("speed_scale", "turn_bias"):
        error = abs(final.values[name] - truth[name])
        assert error < abs(prior.values[name] - truth[name]) / 3, (name, final, truth)
        assert final.std[name] < prior.std[name]


def test_a_user_system_gets_a_twist_scale_estimated():
    def twist(z):
        v, omega = z[..., 0], z[..., 1]
        return np.stack([v, np.zeros_like(v), omega * v], -1)

    limits = {"v": [-1.0, 2.0], "omega": [-1.0, 1.0], "a": [-1.0, 1.0], "rho": [-1.0, 1.0]}
    system = ompl_spc.SymmetricSystem("car-copy", "SE2", ["v", "omega"], ["a", "rho"], limits,
                                      twist)
    assert set(system.model) == {"twist_scale"}
    estimator = ModelEstimator(system)
    truth = system.with_model(twist_scale=1.08)
    robot = Simulation(truth, system.group.identity(), np.array([1.0, 0.3]),
                       Disturbance.default(system).without_noise(), np.random.default_rng(0))
    estimator.measured(robot.fibre, 0.0)
    for _ in range(4):  # windows of 0.5 s, measured exactly (but the filter assumes noise)
        for _ in range(10):
            estimator.moved(robot.base, np.zeros(2), 0.05)
            robot.step(np.zeros(2), 0.05)
        estimator.measured(robot.fibre, robot.time)
    assert estimator.updates == 4
    assert estimator.history[-1].values["twist_scale"] == pytest.approx(1.08, abs=5e-3)


@pytest.mark.parametrize("settings, field", [
    ({"prior": {"curvature": 0.1}}, "estimator.prior"),
    ({"prior": -1.0}, "estimator.prior"),
    ({"position_noise": -0.1}, "estimator.position_noise"),
])
def test_bad_estimator_settings_name_the_field(settings, field):
    problem = problem_for("needle")
    with pytest.raises(InputError) as err:
        ModelEstimator(problem.system, EstimatorSettings(**settings))
    assert err.value.field.startswith(field)


def test_a_needle_run_estimates_the_true_curvature_within_two_percent_and_corrects_with_it():
    """The Must show's estimate mark, on one seeded scene: and every cycle's projected path
    integrates the model estimated up to then (the prior's before the first window)."""
    problem = problem_for("needle", 2, pieces=20)
    result = track(problem, seed=1)
    truth = result.true_model["curvature_scale"]
    assert truth != 1.0
    final = result.estimate.values["curvature_scale"]
    assert abs(final - truth) < 0.02 * truth, (final, truth)
    assert abs(final - truth) < abs(1.0 - truth) / 3
    by_time = {round(e.time, 6): e for e in result.estimates}
    for cycle in result.cycles:
        used = cycle.projected.system.model["curvature_scale"]
        assert used == by_time[round(cycle.time, 6)].values["curvature_scale"]
    nominal = track(problem, seed=1, options=TrackingOptions(estimate=False))
    assert nominal.estimates == [] and nominal.estimate is None
    assert all(c.projected.system.model == problem.system.model for c in nominal.cycles)


def test_rrt_correct_max_duration_bounds_the_plan():
    """Seed 3 finds, within 300 tree iterations (the work, the same on any machine; 60 s
    is a safety net), a plan and, bounded to 0.8 of its duration, a shorter exact one."""
    problem = problem_for("car", 0)
    free = plan_with(problem, "rrt-correct", 60.0, seed=3, max_iterations=300)
    assert free.exact
    bound = 0.8 * free.trajectory.duration
    bounded = plan_with(problem, "rrt-correct", 60.0, seed=3, max_iterations=300,
                        max_duration=bound)
    assert bounded.exact
    assert bounded.trajectory.duration <= bound + 1e-9
    with pytest.raises(InputError):
        plan_with(problem, "rrt-correct", 1.0, seed=3, max_iterations=1, max_duration=-1.0)


@pytest.mark.slow
def test_replans_are_logged_with_their_reason_and_stay_within_the_bound():
    """A tight replan trigger (one failure) on a scene with obstacles: every replan says
    why and what came of it, and an adopted one lasts no longer than the bound."""
    logged = []
    for seed in range(3):
        result = track(problem_for("car", 0, pieces=20), seed=seed,
                       options=TrackingOptions(replan_after=1))
        logged += result.replan_log
        assert result.replans == sum(r.outcome != "none" for r in result.replan_log)
    assert logged, "no replan in these runs"
    for replan in logged:
        assert replan.reason in ("blocked", "failures")
        assert replan.outcome in ("spc", "rrt-correct", "none")
        assert replan.bound == pytest.approx(REPLAN_GROWTH * replan.remaining + REPLAN_SLACK)
        if replan.outcome == "none":
            assert replan.duration is None
        else:
            assert replan.duration <= replan.bound + 1e-9


def test_a_seed_repeats_the_estimate_exactly():
    problem = problem_for("needle", 1)
    first, second = track(problem, seed=3), track(problem, seed=3)
    assert first.estimates == second.estimates and first.true_model == second.true_model
    assert first.errors.position == second.errors.position
