"""Planning, OMPL and tracking for systems of the general form (SPEC section 6): the
unicycle and the kinematic car (first order, no base), a car with a trailer (a base that
follows the motion).  Every path is verified by integrating its controls afresh."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import ROOT
from ompl import base as ob
from ompl import control as oc
from ompl import util as ou

import ompl_spc
from ompl_spc.bridge.general_extend import GeneralLibrary
from ompl_spc.bridge.planners import plan
from ompl_spc.bridge.problem import Problem
from ompl_spc.bridge.propagator import make_propagator
from ompl_spc.bridge.space_information import SystemSpaceInformation
from ompl_spc.bridge.spaces import fibre_base_to_state, state_to_fibre_base
from ompl_spc.bridge.tracking import track
from ompl_spc.core.base_control import base_path_within, reach_base
from ompl_spc.core.geometry import Scene, Shape
from ompl_spc.core.goal import Goal
from ompl_spc.core.lie import SE2
from ompl_spc.core.registry import system_from
from ompl_spc.core.trajectory import Trajectory

sys.path.insert(0, str(ROOT / "examples" / "custom_system"))
from vehicles import car_trailer  # noqa: E402 (the user-code example, SPEC section 6)

TOLERANCE = 0.02
ROBOT = Shape("box", size=np.array([0.5, 0.25]))


def boxes(*specs):
    return [Shape("box", center=np.array(c, float), size=np.array(s, float)) for c, s in specs]


def few_boxes():
    """A 6 x 4 m room with three boxes between start and goal."""
    return Scene([0.0, 0.0], [6.0, 4.0], ROBOT,
                 boxes(([2.0, 1.2], [0.4, 1.6]), ([3.2, 2.8], [0.4, 1.6]),
                       ([4.4, 1.0], [0.6, 0.6])))


def problem(system, scene, start, goal, base=None, goal_base=None):
    base = np.zeros(system.m) if base is None else np.asarray(base, float)
    goal_base = np.zeros(system.m) if goal_base is None else np.asarray(goal_base, float)
    return Problem(system, scene, (SE2(np.array(start, float)), base),
                   Goal(SE2(np.array(goal, float)), goal_base), TOLERANCE)


def assert_exact(problem, result):
    """The returned controls, integrated afresh, reach the goal within the tolerance,
    stay within the control and base limits and collide with nothing."""
    assert result.has_path and result.exact, result
    path = result.trajectory
    fresh = Trajectory.create(problem.system, path.start_fibre, path.start_base, path.controls,
                              path.durations)
    errors = problem.goal.errors(fresh.final_fibre, fresh.final_base)
    assert errors.within(TOLERANCE), errors
    low, high = problem.system.limits.control_bounds()
    assert np.all(fresh.controls >= low - 1e-9) and np.all(fresh.controls <= high + 1e-9)
    assert np.all(fresh.durations >= 0)
    assert base_path_within(fresh)
    if problem.scene is not None:
        assert problem.scene.trajectory_valid(fresh)
    return fresh


# --- OMPL layout and propagation -------------------------------------------------------------
def test_a_system_without_a_base_has_the_fibre_space_alone():
    system = system_from("unicycle", {"limits": {"v": [0.25, 0.5]}})
    si = SystemSpaceInformation(system, None, ([-5.0, -5.0], [5.0, 5.0]))
    space = si.getStateSpace()
    assert isinstance(space, ob.SE2StateSpace)
    assert space.getDimension() == 3
    controls = si.getControlSpace()
    assert controls.getDimension() == 2
    bounds = controls.getBounds()
    assert (bounds.low[0], bounds.high[0]) == (0.25, 0.5)
    assert (bounds.low[1], bounds.high[1]) == (-0.5, 0.5)
    state = si.allocState()
    fibre_base_to_state(system, SE2(np.array([1.0, -2.0, 0.5])), np.zeros(0), state)
    fibre, base = state_to_fibre_base(system, state)
    assert np.allclose(fibre.params, [1.0, -2.0, 0.5]) and base.shape == (0,)
    assert si.isValid(state)


def test_the_goal_region_and_validity_read_a_fibre_only_state():
    system = system_from("unicycle")
    scene = few_boxes()
    pr = problem(system, scene, [0.5, 0.5, 0.0], [5.5, 3.0, 0.0])
    ss = pr.simple_setup()
    si = ss.getSpaceInformation()
    goal = ss.getGoal()
    state = si.allocState()
    fibre_base_to_state(system, SE2(np.array([5.5, 3.01, 0.0])), np.zeros(0), state)
    assert goal.isSatisfied(state) and abs(goal.distanceGoal(state) - 0.01) < 1e-12
    fibre_base_to_state(system, SE2(np.array([2.0, 1.2, 0.0])), np.zeros(0), state)
    assert not si.isValid(state)  # inside a box
    fibre_base_to_state(system, SE2(np.array([1.0, 3.5, 0.0])), np.zeros(0), state)
    assert si.isValid(state)


@pytest.mark.parametrize("name", ["unicycle", "kinematic_car", "trailer", "car"])
def test_the_propagator_agrees_with_trajectory_integration(name):
    system = car_trailer({}) if name == "trailer" else system_from(name)
    si = SystemSpaceInformation(system, None, ([-50.0, -50.0], [50.0, 50.0]))
    propagate = make_propagator(system)
    rng = np.random.default_rng(1)
    low, high = system.limits.control_bounds()
    start, result, control = si.allocState(), si.allocState(), si.allocControl()
    for _ in range(20):
        fibre = SE2(np.array([*rng.uniform(-3, 3, 2), rng.uniform(-3, 3)]))
        base = rng.uniform(*system.limits.base_bounds()) * 0.5
        u = rng.uniform(low, high)
        duration = float(rng.uniform(0.01, 2.0))
        fibre_base_to_state(system, fibre, base, start)
        for i, value in enumerate(u):
            control[i] = float(value)
        propagate(start, control, duration, result)
        got, got_base = state_to_fibre_base(system, result)
        reference = Trajectory.create(system, fibre, base, u[None], [duration])
        assert np.allclose(got.matrix(), reference.final_fibre.matrix(), atol=1e-9)
        assert np.allclose(got_base, reference.final_base, atol=1e-9)


def test_reach_base_brings_the_hitch_angle_exactly_where_asked():
    system = car_trailer({})
    rng = np.random.default_rng(0)
    for z0, z1 in [(0.3, 0.0), (-0.5, 0.6), (0.7, -0.7)]:
        found = reach_base(system, [z0], [z1], rng, unit_duration=2.0)
        assert found is not None
        path = Trajectory.create(system, SE2(np.zeros(3)), [z0], *found)
        assert abs(path.final_base[0] - z1) < 1e-6 and base_path_within(path)


def test_library_pieces_grow_with_a_large_world_only():
    """A library piece covers 1 m at the top speed in a dynobench-sized room (the 6 m room's
    diagonal is 8.5 m) and a tenth of the diagonal of a larger world (the 40 m maze's)."""
    system = system_from("kinematic_car")  # top speed 5 m/s
    room = GeneralLibrary.build(system, np.random.default_rng(0), 24, 2, extent=6 * 2 ** 0.5)
    maze = GeneralLibrary.build(system, np.random.default_rng(0), 24, 2, extent=40 * 2 ** 0.5)
    plain = GeneralLibrary.build(system, np.random.default_rng(0), 24, 2)
    assert room.unit == pytest.approx(1.0 / 5.0) and plain.unit == room.unit
    assert maze.unit == pytest.approx(4 * 2 ** 0.5 / 5.0)
    assert np.allclose(maze.durations, room.durations * maze.unit / room.unit)
    assert np.array_equal(maze.controls, room.controls)


# --- RRT-Correct, one tree and two ------------------------------------------------------------
@pytest.mark.parametrize("name", ["unicycle", "kinematic_car"])
def test_rrt_correct_bi_finds_exact_paths_among_boxes(name):
    system = system_from(name)
    pr = problem(system, few_boxes(), [0.6, 0.6, 0.0], [5.4, 3.2, 0.0])
    result = plan(pr, "rrt-correct-bi", 120.0, seed=1, max_iterations=400)
    assert_exact(pr, result)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unicycle", "kinematic_car"])
def test_rrt_correct_finds_an_exact_path_past_a_box(name):
    """The single tree, in 2 of 3 seeds (measured on the unicycle: seeds 2 and 3 exact
    within 50 iterations, seed 1 not within 600)."""
    system = system_from(name)
    scene = Scene([0.0, 0.0], [6.0, 4.0], ROBOT, boxes(([2.0, 1.2], [0.4, 1.6])))
    pr = problem(system, scene, [0.6, 0.6, 0.0], [3.2, 1.0, 0.0])
    results = [plan(pr, "rrt-correct", 120.0, seed=seed, max_iterations=200)
               for seed in (1, 2, 3)]
    exact = [r for r in results if r.has_path and r.exact]
    assert len(exact) >= 2, results
    for result in exact:
        assert_exact(pr, result)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unicycle", "kinematic_car"])
def test_rrt_correct_finds_exact_paths_among_boxes(name):
    system = system_from(name)
    pr = problem(system, few_boxes(), [0.6, 0.6, 0.0], [5.4, 3.2, 0.0])
    result = plan(pr, "rrt-correct", 240.0, seed=1, max_iterations=600)
    assert_exact(pr, result)


def test_a_unicycle_that_cannot_stop_or_reverse():
    system = system_from("unicycle", {"limits": {"v": [0.25, 0.5]}})
    pr = problem(system, few_boxes(), [0.6, 0.6, 0.0], [5.4, 3.2, 0.0])
    result = plan(pr, "rrt-correct-bi", 120.0, seed=2, max_iterations=400)
    fresh = assert_exact(pr, result)
    assert np.all(fresh.controls[:, 0] >= 0.25 - 1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["rrt-correct", "rrt-correct-bi"])
def test_the_car_with_a_trailer_in_free_space(planner):
    system = car_trailer({})
    pr = problem(system, None, [0.0, 0.0, 0.0], [2.0, 0.6, 0.0], base=[0.0], goal_base=[0.0])
    result = plan(pr, planner, 300.0, seed=1, max_iterations=600)
    fresh = assert_exact(pr, result)
    assert abs(fresh.final_base[0]) <= TOLERANCE


# --- OMPL's planners and the post-processor -----------------------------------------------------
def test_ompl_rrt_then_spc_on_the_kinematic_car():
    ou.RNG.setSeed(3)
    system = system_from("kinematic_car")
    pr = problem(system, None, [0.0, 0.0, 0.0], [4.0, 2.0, 1.0])
    result = plan(pr, "rrt+spc", 20.0)
    assert_exact(pr, result)


def test_ompl_planners_run_on_a_system_without_a_base():
    ou.RNG.setSeed(4)
    system = system_from("unicycle")
    pr = problem(system, few_boxes(), [0.6, 0.6, 0.0], [1.6, 3.2, 0.0])
    for planner in (oc.RRT, oc.KPIECE1, oc.EST):
        ss = pr.simple_setup()
        ss.setPlanner(planner(ss.getSpaceInformation()))
        ss.solve(1.0)
        assert ss.haveSolutionPath()
        path = ss.getSolutionPath()
        assert path.getStateCount() >= 1
        assert all(ss.getSpaceInformation().isValid(path.getState(i))
                   for i in range(path.getStateCount()))


def test_the_post_processor_corrects_an_ompl_path_of_the_trailer():
    system = car_trailer({})
    pr = problem(system, None, [0.0, 0.0, 0.0], [2.0, 0.5, 0.3], base=[0.0], goal_base=[0.0])
    ss = pr.simple_setup()
    si = ss.getSpaceInformation()
    rough = Trajectory.create(system, pr.start[0], pr.start[1],
                              [[0.5, 0.2], [0.5, -0.2], [0.5, 0.1], [0.5, 0.0]],
                              [1.2, 1.2, 1.5, 1.0])
    from ompl_spc.bridge.spaces import trajectory_to_path

    corrector = ompl_spc.SymmetryPathCorrector(si, tolerance=TOLERANCE)
    fixed = corrector.correct(trajectory_to_path(si, rough), pr.goal_state())
    from ompl_spc.bridge.spaces import path_to_trajectory

    fresh = path_to_trajectory(system, fixed).reintegrated()
    assert pr.goal.errors(fresh.final_fibre, fresh.final_base).within(TOLERANCE)
    assert base_path_within(fresh)


# --- tracking -------------------------------------------------------------------------------
def test_tracking_the_unicycle_closes_the_loop_better_than_open_loop():
    from ompl_spc.bridge.tracking import TrackingOptions

    system = system_from("unicycle")
    pr = problem(system, None, [0.0, 0.0, 0.0], [3.0, 1.0, 0.5])
    planned = plan(pr, "rrt-correct", 60.0, seed=1, max_iterations=300)
    assert planned.exact
    closed = track(pr, planned.trajectory, seed=3)
    opened = track(pr, planned.trajectory, seed=3, options=TrackingOptions(open_loop=True))
    assert closed.corrections > 0
    assert closed.errors.position < 0.5 * opened.errors.position
    assert closed.errors.position < 0.1
