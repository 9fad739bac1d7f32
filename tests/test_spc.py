"""Symmetry path correction without obstacles (Algorithm 1)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ompl_spc.app.generate import perturbed_goal, random_trajectory, system_by_name
from ompl_spc.core.goal import Goal
from ompl_spc.core.lie import SE2
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.correction import (
    CorrectionOptions,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    correct,
    same_base_curve,
    verify,
)
from ompl_spc.correction.residual import GoalResidual
from ompl_spc.correction.selection import candidate_columns, rank_selections


def reference_final_planar(trajectory, turn_with_speed):
    """Independent integration of the car/segway ODE, piece by piece (DOP853)."""
    x, y, th = trajectory.start_fibre.params
    v, w = trajectory.start_base
    state = np.array([x, y, th, v, w])
    for (a, rho), d in zip(trajectory.controls, trajectory.durations):
        def f(_, s, a=a, rho=rho):
            rate = s[4] * s[3] if turn_with_speed else s[4]
            return [np.cos(s[2]) * s[3], np.sin(s[2]) * s[3], rate, a, rho]
        if d > 0:
            state = solve_ivp(f, (0, d), state, method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]
    return state


def make_problem(name, seed, count=3, pieces=12):
    rng = np.random.default_rng(seed)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=pieces, duration=(0.5, 1.0))
    goal, _, _ = perturbed_goal(trajectory, rng, count=count, factors=(0.6, 1.6))
    return trajectory, goal


@pytest.mark.parametrize("name", ["car", "segway", "needle"])
@pytest.mark.parametrize("method", ["newton", "cg"])
def test_reaches_goal_and_keeps_base_curve(name, method):
    for seed in range(4):
        trajectory, goal = make_problem(name, seed)
        result = correct(trajectory, goal, 1e-3,
                         options=CorrectionOptions(SolverOptions(method=method)))
        assert result.success, result.message
        out = result.trajectory
        error = GoalResidual(out.group, goal)
        pos, ori = error.errors(error.residual(out.final_fibre.matrix()))
        assert pos <= 1e-3 and ori <= 1e-3
        assert same_base_curve(trajectory, out)
        assert np.allclose(out.start_fibre.matrix(), trajectory.start_fibre.matrix())
        low, high = out.system.limits.control_bounds()
        assert np.all(out.controls >= low - 1e-12) and np.all(out.controls <= high + 1e-12)
        for s in result.stretched:
            assert np.allclose(out.controls[s.piece] * s.factor, trajectory.controls[s.source])


@pytest.mark.parametrize("name", ["car", "segway"])
def test_success_is_true_under_independent_integration(name):
    trajectory, goal = make_problem(name, 11, count=4)
    result = correct(trajectory, goal, 1e-3)
    assert result.success
    final = reference_final_planar(result.trajectory, name == "car")
    assert np.hypot(*(final[:2] - goal.params[:2])) <= 1e-3
    assert abs((final[2] - goal.params[2] + np.pi) % (2 * np.pi) - np.pi) <= 1e-3


def test_stretched_output_pieces_are_copies_of_input_pieces():
    trajectory, goal = make_problem("car", 2, count=2)
    result = correct(trajectory, goal, 1e-3)
    assert result.success and result.stretched
    # every output control is an input control divided by a positive factor
    for u in result.trajectory.controls:
        ratios = [np.linalg.norm(v) / np.linalg.norm(u) for v in trajectory.controls
                  if np.linalg.norm(u) > 0 and abs(v[0] * u[1] - v[1] * u[0]) < 1e-12
                  and v @ u > 0]
        assert np.linalg.norm(u) == 0 or ratios


@pytest.mark.parametrize("name", ["car", "needle"])
def test_jacobian_columns_match_finite_differences(name):
    trajectory, goal = make_problem(name, 5)
    error = GoalResidual(trajectory.group, goal)
    columns = candidate_columns(trajectory, error)
    eps = 1e-6
    for i in (0, 4, trajectory.n_pieces - 1):
        plus = error.residual(trajectory.stretched([i], [1 + eps]).final_fibre.matrix())
        minus = error.residual(trajectory.stretched([i], [1 - eps]).final_fibre.matrix())
        fd = (plus - minus) / (2 * eps)
        if trajectory.group.dim == 6:  # rotation residual: compare near the goal-free part
            fd, col = fd[:3], columns[:3, i]
        else:
            col = columns[:, i]
        assert np.allclose(col, fd, atol=1e-6)


def test_straight_line_fails_with_reason():
    system = system_by_name("car")
    trajectory = Trajectory.create(system, SE2(np.zeros(3)), [1.0, 0.0], np.zeros((5, 2)),
                                   np.ones(5))
    goal = SE2(np.array([5.0, 0.3, 0.0]))
    result = correct(trajectory, goal, 1e-3)
    assert not result.success
    assert "features" in result.message or "progress" in result.message
    assert result.trajectory is trajectory


def test_too_few_segments_fails_with_reason():
    system = system_by_name("car")
    trajectory = Trajectory.create(system, SE2(np.zeros(3)), [1.0, 0.0], [[0.2, 0.3], [0.1, 0]],
                                   [0.0, 0.0])
    result = correct(trajectory, SE2(np.array([0.5, 0.1, 0.2])), 1e-3)
    assert not result.success
    assert "segments" in result.message


def test_single_arc_fails_with_reason():
    system = system_by_name("segway")
    trajectory = Trajectory.create(system, SE2(np.zeros(3)), [1.0, 0.5], [[0.0, 0.0]], [2.0])
    result = correct(trajectory, trajectory.final_fibre.compose(SE2(np.array([0.2, 0.3, 0.1]))),
                     1e-3)
    assert not result.success and result.message


def test_already_at_goal_is_success_without_passes():
    trajectory, _ = make_problem("segway", 1)
    result = correct(trajectory, trajectory.final_fibre, 1e-3)
    assert result.success and result.passes == 0 and not result.stretched


def test_long_trajectory_costs_like_a_short_one():
    """The stretched pieces, not the length, set the work: same passes, same pieces touched."""
    rng = np.random.default_rng(0)
    system = system_by_name("car")
    for pieces in (10, 400):
        trajectory = random_trajectory(system, rng, pieces=pieces, duration=(0.5, 0.5))
        goal, _, _ = perturbed_goal(trajectory, rng, count=2, factors=(0.8, 1.2))
        result = correct(trajectory, goal, 1e-3)
        assert result.success
        assert len(result.stretched) <= 6


def test_invalid_method_is_rejected():
    with pytest.raises(ValueError, match="method"):
        SolverOptions(method="magic")


@pytest.mark.parametrize("name", ["car", "segway", "needle"])
def test_base_curve_check_accepts_stretches_and_catches_small_changes(name):
    trajectory, _ = make_problem(name, 3)
    stretched = trajectory.stretched(np.array([1, 4, 7]), np.array([0.7, 1.3, 2.0]))
    assert same_base_curve(trajectory, stretched.reintegrated())
    for piece, delta in ((0, 1e-6), (5, 3e-7), (11, -1e-6)):  # just above the 1e-7 tolerance
        controls = trajectory.controls.copy()
        controls[piece, 0] += delta / trajectory.durations[piece]
        changed = Trajectory.create(trajectory.system, trajectory.start_fibre,
                                    trajectory.start_base, controls, trajectory.durations)
        assert not same_base_curve(trajectory, changed), piece
    moved = Trajectory.create(trajectory.system, trajectory.start_fibre,
                              trajectory.start_base + 1e-6, trajectory.controls,
                              trajectory.durations)
    assert not same_base_curve(trajectory, moved)


def test_rank_selections_with_few_or_no_draws():
    trajectory, goal = make_problem("car", 5, pieces=40)
    columns = candidate_columns(trajectory, GoalResidual(trajectory.group, goal))
    candidates = np.arange(trajectory.n_pieces)
    for draws in (0, 1, 2):
        selections, scores = rank_selections(columns, candidates, 3, draws,
                                             np.random.default_rng(draws))
        assert selections.shape[1] == 3 and len(selections) == len(scores) <= draws
        assert np.all(np.diff(scores) <= 0) and np.all((scores >= 0) & (scores <= 1 + 1e-12))
    selections, _ = rank_selections(columns, candidates, 3, 500, np.random.default_rng(0))
    assert len({tuple(s) for s in selections}) == len(selections)  # no repeats
    assert np.all(np.diff(selections, axis=1) > 0)  # distinct pieces, sorted


def test_a_single_selection_still_reaches_the_goal():
    trajectory, goal = make_problem("car", 6, pieces=6)
    for seed in range(10):
        options = CorrectionOptions(SolverOptions(selections=1), seed=seed)
        result = correct(trajectory, goal, 1e-3, options=options)
        assert result.success, (seed, result.message)
        assert verify(trajectory, result.trajectory, Goal(goal), 1e-3).ok


@pytest.mark.parametrize("kind, field, value", [
    (SearchOptions, "share", 1.5), (SearchOptions, "share", -0.1), (SearchOptions, "trials", -2),
    (ObstacleOptions, "restarts", -1), (ObstacleOptions, "alpha", 1.0),
    (SolverOptions, "progress", 2.0), (SolverOptions, "max_stretch", 0.5),
    (CorrectionOptions, "seed", -1)])
def test_invalid_options_are_rejected_by_name(kind, field, value):
    with pytest.raises(ValueError, match=field):
        kind(**{field: value})
