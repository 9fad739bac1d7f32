"""OMPL adapters and planning problems: propagation, conversions, goal, input errors, planners."""

import gc
import json

import numpy as np
import pytest
from conftest import EXAMPLES
from ompl import control as oc
from ompl import util as ou
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from ompl_spc.bridge.goal_region import GoalRegion
from ompl_spc.bridge.problem import load_problem
from ompl_spc.bridge.propagator import make_propagator
from ompl_spc.bridge.space_information import SystemSpaceInformation, system_of
from ompl_spc.bridge.spaces import (
    control_values,
    fibre_base_to_state,
    path_to_trajectory,
    state_to_fibre_base,
    trajectory_to_path,
)
from ompl_spc.bridge.validity import make_validity_checker
from ompl_spc.core.errors import InputError
from ompl_spc.core.lie import SE2, SE3, wrap_angle
from ompl_spc.core.registry import make_system
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.formats import parse_scene

PLANAR_START = {"x": 0.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0}
NEEDLE_START = {"position": [0.0, 0.0, 0.0], "orientation": [1.0, 0.0, 0.0, 0.0], "v": 0.5,
                "omega": 0.0}


@pytest.fixture(scope="module", autouse=True)
def seeded():
    """OMPL's RNG can be seeded once per process, before any sampling."""
    ou.RNG.setSeed(7)


def _problem(name, rng, scene=None, tolerance=0.01):
    params = {"curvature": float(rng.uniform(0.2, 1.0))} if name == "needle" else {}
    start = NEEDLE_START if name == "needle" else PLANAR_START
    obj = {"system": name, "params": params, "start": start, "goal": start,
           "tolerance": tolerance}
    if scene is not None:
        obj["scene"] = scene
    return load_problem(obj)


def _random_fibre(system, rng):
    if system.group is SE2:
        return SE2(np.array([*rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi)]))
    return SE3(Rotation.random(random_state=rng).as_matrix(), rng.uniform(-5, 5, 3))


def _random_piece(system, rng):
    (vl, wl), (vh, wh) = system.limits.base_bounds()
    low, high = system.limits.control_bounds()
    base = rng.uniform([vl, wl], [vh, wh])
    return base, rng.uniform(low, high), float(rng.uniform(0.05, 1.2))


def _reference(system, fibre, base, control, duration):
    """DOP853 at rtol 1e-12 of the ODEs of SPEC section 1: (fibre, base) at ``duration``."""
    a, rho = control
    if system.group is SE2:
        def rhs(_, s):
            turn = s[4] * s[3] if system.name == "car" else s[4]
            return [np.cos(s[2]) * s[3], np.sin(s[2]) * s[3], turn, a, rho]

        y0 = np.concatenate([fibre.params, base])
        s = solve_ivp(rhs, (0, duration), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        return SE2(s[:3]), s[3:]
    kappa = system.params["curvature"]

    def rhs(_, s):
        rot = s[3:12].reshape(3, 3)
        v, omega = s[12], s[13]
        w = np.array([kappa * v, 0.0, omega])
        hat = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate([rot @ [0, 0, v], (rot @ hat).ravel(), [a, rho]])

    y0 = np.concatenate([fibre.translation, fibre.rotation.ravel(), base])
    s = solve_ivp(rhs, (0, duration), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    return SE3(s[3:12].reshape(3, 3), s[:3]), s[12:]


def _fibre_error(system, f1, f2):
    if system.group is SE2:
        d = f1.params - f2.params
        return max(np.hypot(d[0], d[1]), abs(wrap_angle(d[2])))
    return max(f1.distance(f2))


@pytest.mark.parametrize("name", ["car", "segway", "needle"])
def test_propagator_matches_reference_and_trajectory(name):
    rng = np.random.default_rng(11)
    problem = _problem(name, rng)
    system = problem.system
    si = problem.simple_setup().getSpaceInformation()
    start, result, control = si.allocState(), si.allocState(), si.allocControl()
    worst_ref = worst_traj = 0.0
    for _ in range(15):
        fibre = _random_fibre(system, rng)
        base, u, duration = _random_piece(system, rng)
        fibre_base_to_state(system, fibre, base, start)
        control[0], control[1] = u.tolist()
        si.setPropagationStepSize(duration)  # one C++ step of exactly `duration`
        si.propagate(start, control, 1, result)
        got_fibre, got_base = state_to_fibre_base(system, result)
        ref_fibre, ref_base = _reference(system, fibre, base, u, duration)
        traj = Trajectory.create(system, fibre, base, u[None], [duration])
        worst_ref = max(worst_ref, _fibre_error(system, got_fibre, ref_fibre),
                        *np.abs(got_base - ref_base))
        worst_traj = max(worst_traj, _fibre_error(system, got_fibre, traj.final_fibre),
                         *np.abs(got_base - traj.final_base))
    assert worst_ref < 1e-7
    assert worst_traj < 1e-9


@pytest.mark.parametrize("name", ["car", "needle"])
def test_propagation_in_place_over_steps(name):
    """C++ multi-step propagation writes into its start state: must match one long piece."""
    rng = np.random.default_rng(5)
    problem = _problem(name, rng)
    si = problem.simple_setup().getSpaceInformation()
    system = problem.system
    base, u, _ = _random_piece(system, rng)
    fibre = _random_fibre(system, rng)
    start, result, control = si.allocState(), si.allocState(), si.allocControl()
    fibre_base_to_state(system, fibre, base, start)
    control[0], control[1] = u.tolist()
    si.propagate(start, control, 7, result)
    step = si.getPropagationStepSize()
    expected = Trajectory.create(system, fibre, base, u[None], [7 * step])
    got_fibre, got_base = state_to_fibre_base(system, result)
    assert _fibre_error(system, got_fibre, expected.final_fibre) < 1e-9
    np.testing.assert_allclose(got_base, expected.final_base, atol=1e-12)


FAST = ["car", "segway", "dynamic_car", "kinematic_car", "unicycle", "needle"]


def _builtin(name, slip):
    system = make_system(name, curvature=0.7 if name == "needle" else None)
    if slip:  # model parameters other than nominal reach the fast path too
        system = system.with_model(**{key: 1.0 + 0.1 * (i + 1) for i, key in
                                      enumerate(system.model)})
    dim = system.position_dim
    return system, SystemSpaceInformation(system, None, ([-50.0] * dim, [50.0] * dim))


@pytest.mark.parametrize("slip", [False, True])
@pytest.mark.parametrize("name", FAST)
def test_fast_propagator_agrees_with_the_generic_path(name, slip):
    """The built-ins' fast path integrates by the generic path's rules: the same end state
    to 1e-12 (relative to the distance travelled) over short and long pieces (many
    sub-steps), in place as OMPL propagates (start is result)."""
    system, si = _builtin(name, slip)
    fast, generic = make_propagator(system), make_propagator(system, fast=False)
    rng = np.random.default_rng(4)
    start, expected, control = si.allocState(), si.allocState(), si.allocControl()
    for duration in np.concatenate([rng.uniform(0.01, 0.2, 10), rng.uniform(1.0, 6.0, 10)]):
        fibre = _random_fibre(system, rng)
        base = rng.uniform(*system.limits.base_bounds())
        fibre_base_to_state(system, fibre, base, start)
        for i, value in enumerate(rng.uniform(*system.limits.control_bounds())):
            control[i] = float(value)
        generic(start, control, float(duration), expected)
        fast(start, control, float(duration), start)
        got, want = (state_to_fibre_base(system, s) for s in (start, expected))
        scale = max(1.0, float(np.max(np.abs(want[0].matrix()))))
        np.testing.assert_allclose(got[0].matrix(), want[0].matrix(), rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", FAST)
def test_fast_propagator_does_not_integrate_through_flow(name, monkeypatch):
    """With numba there, the built-ins' propagation never reaches ``SymmetricSystem.flow``
    (the generic path); without it, the first-order ones still do not."""
    from ompl_spc.core import kernels

    system, si = _builtin(name, False)
    if name not in ("kinematic_car", "unicycle") and kernels.compiled_magnus() is None:
        pytest.skip("the compiled fast paths need numba")
    propagate = make_propagator(system)
    monkeypatch.setattr(system, "flow", None)  # any call of it fails
    start, control = si.allocState(), si.allocControl()
    fibre_base_to_state(system, _random_fibre(system, np.random.default_rng(0)),
                        system.limits.rest(), start)
    for i in range(system.k):
        control[i] = 0.0
    propagate(start, control, 0.1, start)


def test_fast_propagator_declines_huge_pieces(monkeypatch):
    """Past the kernel's sub-step bound a piece goes to the generic path (which refuses or
    integrates it as any other part would), not into a long compiled loop."""
    from ompl_spc.core import kernels

    system, si = _builtin("car", False)
    if kernels.compiled_flow("planar") is None:
        pytest.skip("the compiled fast paths need numba")
    calls = []
    flow = system.flow

    def counted(*args):
        calls.append(args)
        return flow(*args)

    propagate = make_propagator(system)
    monkeypatch.setattr(system, "flow", counted)
    start, result, control = si.allocState(), si.allocState(), si.allocControl()
    fibre_base_to_state(system, SE2(np.zeros(3)), np.array([1.0, 1.0]), start)
    control[0], control[1] = 0.0, 0.0
    propagate(start, control, 0.1, result)
    assert not calls
    propagate(start, control, 2.0 * kernels.MAX_FLOW_STEPS * 0.5, result)  # 2x the bound
    assert len(calls) == 1


@pytest.mark.parametrize("name", ["car", "segway", "needle"])
def test_conversions_round_trip(name):
    rng = np.random.default_rng(3)
    problem = _problem(name, rng)
    system = problem.system
    si = problem.space_information()
    state = si.allocState()
    for _ in range(5):
        fibre = _random_fibre(system, rng)
        base = rng.uniform(-1, 1, 2)
        back, back_base = state_to_fibre_base(system, fibre_base_to_state(system, fibre, base,
                                                                          state))
        assert _fibre_error(system, fibre, back) < 1e-12
        np.testing.assert_array_equal(back_base, base)
    control = si.allocControl()
    control[0], control[1] = 0.25, -0.5
    np.testing.assert_array_equal(control_values(problem.system, control), [0.25, -0.5])


@pytest.mark.parametrize("name", ["car", "needle"])
def test_path_round_trip(name):
    rng = np.random.default_rng(4)
    problem = _problem(name, rng)
    system = problem.system
    si = problem.space_information()
    low, high = system.limits.control_bounds()
    traj = Trajectory.create(system, _random_fibre(system, rng), [0.5, 0.1],
                             rng.uniform(low / 4, high / 4, (6, 2)), rng.uniform(0.1, 0.7, 6))
    path = trajectory_to_path(si, traj)
    assert path.getStateCount() == 7 and path.getControlCount() == 6
    for i in (0, 3, 6):
        fibre, base = state_to_fibre_base(system, path.getState(i))
        assert _fibre_error(system, fibre, traj.knots[i]) < 1e-12
        np.testing.assert_allclose(base, traj.base_knots[i], atol=1e-15)
    back = path_to_trajectory(system, path)
    np.testing.assert_array_equal(back.controls, traj.controls)
    np.testing.assert_array_equal(back.durations, traj.durations)
    assert _fibre_error(system, back.final_fibre, traj.final_fibre) < 1e-12


@pytest.mark.parametrize("name", ["car", "needle"])
def test_goal_distance_and_threshold(name):
    rng = np.random.default_rng(8)
    problem = _problem(name, rng, tolerance=0.05)
    system = problem.system
    ss = problem.simple_setup()
    goal = ss.getGoal()
    assert isinstance(goal, GoalRegion) and goal.getThreshold() == 0.05
    state = problem.goal_state()
    assert goal.distanceGoal(state) == pytest.approx(0.0, abs=1e-12)
    assert goal.isSatisfied(state)
    fibre, base = problem.goal.fibre, problem.goal.base
    if system.group is SE2:
        moved = SE2(fibre.params + [0.03, 0.0, 0.0])
    else:  # rotate by 0.03 rad about a random axis
        axis = rng.normal(size=3)
        turn = Rotation.from_rotvec(0.03 * axis / np.linalg.norm(axis)).as_matrix()
        moved = SE3(fibre.rotation @ turn, fibre.translation)
    fibre_base_to_state(system, moved, base, state)
    assert goal.distanceGoal(state) == pytest.approx(0.03, abs=1e-9)
    assert goal.isSatisfied(state)
    fibre_base_to_state(system, moved, base + [0.0, 0.08], state)  # omega off by 0.08
    assert goal.distanceGoal(state) == pytest.approx(0.08, abs=1e-12)
    assert not goal.isSatisfied(state)
    sampled = ss.getSpaceInformation().allocState()
    goal.sampleGoal(sampled)
    assert goal.distanceGoal(sampled) == pytest.approx(0.0, abs=1e-12)
    assert goal.maxSampleCount() == 1


class _HalfPlane:
    """Stand-in scene: valid where x < 1."""

    bounds_low, bounds_high = np.array([-5.0, -5.0]), np.array([5.0, 5.0])

    def valid(self, fibre):
        return np.asarray(fibre.params)[..., 0] < 1.0


def _validity(system, scene, points):
    si = SystemSpaceInformation(system, scene, ([-5.0, -5.0], [5.0, 5.0]))
    checker = make_validity_checker(si.getStateSpace(), system, scene)
    state = si.allocState()
    out = []
    for x, y, v in points:
        fibre_base_to_state(system, SE2(np.array([x, y, 0.0])), [v, 0.0], state)
        out.append(checker(state))
    return out


def test_validity_checker_stand_in_and_real_scene():
    car = make_system("car")
    points = [(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (0.0, 6.0, 0.0), (0.0, 0.0, 3.0)]
    assert _validity(car, _HalfPlane(), points) == [True, False, False, False]
    scene = parse_scene({"bounds": {"low": [-5, -5], "high": [5, 5]},
                             "obstacles": [{"type": "circle", "center": [2, 0], "radius": 0.5}]},
                            car)
    assert _validity(car, scene, points) == [True, False, False, False]
    assert _validity(car, None, points) == [True, True, True, False]  # no scene: free positions


BAD_INPUTS = [
    (lambda p: p.pop("start"), "start"),
    (lambda p: p["start"].pop("v"), "start.v"),
    (lambda p: p["start"].update(theta="north"), "start.theta"),
    (lambda p: p["start"].update(v=5.0), "start.v"),
    (lambda p: p["goal"].update(x=20.0), "goal.x"),
    (lambda p: p.update(tolerance=-1), "tolerance"),
    (lambda p: p.update(system="boat"), "system"),
    (lambda p: p.update(tolerence=0.1), "tolerence"),
    (lambda p: p["params"].update(limits={"a": [1.0, 2.0]}), "params.limits.a"),
    (lambda p: p["goal"].update(thta=1.0), "goal.thta"),
    (lambda p: p["scene"]["obstacles"][0].update(raduis=1.0), "scene.obstacles[0].raduis"),
    (lambda p: p["scene"].update(bounds={"low": [0, 0]}), "scene.bounds.high"),
    (lambda p: p.update(plan={"system": "car", "start": PLANAR_START, "controls": [[0, 0]],
                              "durations": [-1]}), "plan.durations[0]"),
]


@pytest.mark.parametrize("edit, field", BAD_INPUTS)
def test_bad_input_names_field(edit, field):
    obj = json.loads((EXAMPLES / "plan_car.json").read_text())
    edit(obj)
    with pytest.raises(InputError) as err:
        load_problem(obj)
    assert err.value.field == field


def test_load_files_and_defaults(tmp_path):
    problem = load_problem(EXAMPLES / "plan_car.json")
    assert problem.tolerance == 0.01 and len(problem.scene.obstacles) == 10
    free = load_problem(str(EXAMPLES / "plan_car_free.json"))
    assert free.scene is None
    low, high = free.sampling_bounds  # the box round start and goal, 5 m or more beyond
    for point in (free.start[0].translation, free.goal.position):
        assert np.all(point - low >= 5.0) and np.all(high - point >= 5.0)
    needle = load_problem({"system": "needle", "params": {"curvature": 0.5},
                           "start": NEEDLE_START, "goal": {"position": [1, 0, 0],
                                                           "orientation": [2, 0, 0, 0]}})
    assert needle.goal.fixes_orientation and not needle.goal.fixes_base  # v, omega left out
    with pytest.raises(InputError, match="cannot read"):
        load_problem(tmp_path / "missing.json")


def test_setup_keeps_python_objects_alive():
    ss = _problem("car", np.random.default_rng(0)).simple_setup()
    gc.collect()
    si = ss.getSpaceInformation()
    assert isinstance(si, SystemSpaceInformation) and system_of(si).name == "car"
    assert isinstance(ss.getGoal(), GoalRegion)
    assert type(ss.getStateSpace().getDefaultProjection()).__name__ == "FibreProjection"
    with pytest.raises(TypeError):
        system_of(oc.SpaceInformation(si.getStateSpace(), si.getControlSpace()))


EASY_SCENE = {"bounds": {"low": [-5, -5], "high": [5, 5]}, "robot": {"type": "box",
                                                                     "size": [0.4, 0.2]}}


@pytest.mark.parametrize("planner", [oc.RRT, oc.KPIECE1, oc.EST])
def test_ompl_control_planners_solve(planner):
    problem = load_problem({"system": "car", "scene": EASY_SCENE, "start": PLANAR_START,
                            "goal": {"x": 1.5, "y": 0.5, "theta": 0.3, "v": 0.5},
                            "tolerance": 0.5})
    ss = problem.simple_setup()
    ss.setPlanner(planner(ss.getSpaceInformation()))
    assert ss.solve(1.5)
    path = ss.getSolutionPath()
    assert path.getStateCount() >= 2
    system = problem.system
    last = path.getState(path.getStateCount() - 1)
    assert ss.getGoal().distanceGoal(last) < 3.0
    # the path's states are what our integration of its controls gives
    fibre, base = state_to_fibre_base(system, last)
    traj = path_to_trajectory(system, path)
    assert _fibre_error(system, fibre, traj.final_fibre) < 1e-9
    np.testing.assert_allclose(base, traj.final_base, atol=1e-9)


def test_equal_limits_are_accepted():
    """A fixed speed and turn rate (v in [1, 1], a and rho in [0, 0]) still plan: on a circle."""
    limits = {"v": [1.0, 1.0], "a": [0.0, 0.0], "rho": [0.0, 0.0]}
    problem = load_problem({"system": "car", "params": {"limits": limits}, "scene": EASY_SCENE,
                            "start": {**PLANAR_START, "v": 1.0, "omega": 0.5},
                            "goal": {"x": 2 * np.sin(0.5), "y": 2 - 2 * np.cos(0.5), "theta": 0.5,
                                     "v": 1.0, "omega": 0.5},
                            "tolerance": 0.01})
    ss = problem.simple_setup()
    ss.setPlanner(oc.RRT(ss.getSpaceInformation()))
    ss.setup()
    assert ss.solve(10.0) and ss.haveExactSolutionPath()  # found in milliseconds
    bounds = ss.getControlSpace().getBounds()
    assert list(bounds.low)[1] == list(bounds.high)[1] == 0.0
