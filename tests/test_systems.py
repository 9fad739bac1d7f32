"""Systems as the extension point (SPEC section 5): robots defined here, in the test file,
through ``ompl_spc.SymmetricSystem`` only, against an independent adaptive integration of
their ODE (scipy's DOP853 on R' = R hat(w), p' = R v, z' = u), and through every layer."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ompl_spc
from ompl_spc.app.generate import perturbed_goal, random_trajectory
from ompl_spc.core.errors import InputError
from ompl_spc.core.registry import make_system, system_from
from ompl_spc.core.trajectory import StretchModel, Trajectory
from ompl_spc.formats import parse_trajectory, trajectory_json


# --- systems defined by users ---------------------------------------------------------------
def spacecraft(params=None):
    """Attitude on SO(3); base = body angular velocity, controls = its rates."""
    w, a = 0.5, 0.2
    names = {"wx": [-w, w], "wy": [-w, w], "wz": [-w, w],
             "ax": [-a, a], "ay": [-a, a], "az": [-a, a]}
    return ompl_spc.SymmetricSystem("spacecraft", "SO3", ["wx", "wy", "wz"],
                                    ["ax", "ay", "az"], names, lambda z: z)


def aircraft(params=None):
    """SE(3): flies along its body x axis at its speed, turns at its pitch and yaw rates."""
    def twist(z):
        speed, pitch, yaw = z[..., 0], z[..., 1], z[..., 2]
        zero = np.zeros_like(speed)
        return np.stack([speed, zero, zero, zero, pitch, yaw], -1)

    limits = {"speed": [0.5, 2.0], "pitch_rate": [-1.0, 1.0], "yaw_rate": [-1.0, 1.0],
              "acceleration": [-0.5, 0.5], "pitch_accel": [-1.0, 1.0],
              "yaw_accel": [-1.0, 1.0]}
    return ompl_spc.SymmetricSystem("aircraft", "SE3", ["speed", "pitch_rate", "yaw_rate"],
                                    ["acceleration", "pitch_accel", "yaw_accel"], limits, twist)


def car_copy(integrator=None):
    """The built-in car, written again as a user would: theta' = omega v."""
    def twist(z):
        v, omega = z[..., 0], z[..., 1]
        return np.stack([v, np.zeros_like(v), omega * v], -1)

    limits = {"v": [-1.0, 2.0], "omega": [-1.0, 1.0], "a": [-1.0, 1.0], "rho": [-1.0, 1.0]}
    return ompl_spc.SymmetricSystem("car-copy", "SE2", ["v", "omega"], ["a", "rho"], limits,
                                    twist, integrator=integrator)


USERS = {"spacecraft": spacecraft, "aircraft": aircraft}


def reference_final(system, trajectory, rtol=1e-11):
    """Final fibre (rotation, position) and base by DOP853 on the matrix ODE, piece by
    piece (the twist is the only thing taken from the system)."""
    group = system.group
    m = system.m
    rotation = np.eye(3)
    position = np.zeros(3)
    start = trajectory.start_fibre.matrix()
    rotation[:3, :3] = start[:3, :3] if group.rotation_dim == 3 else rotation
    if group.position_dim == 3:
        position = start[:3, 3]
    y = np.concatenate([rotation.ravel(), position, trajectory.start_base])
    for u, d in zip(trajectory.controls, trajectory.durations):
        def rhs(_t, y, u=u):
            xi = system.twist(y[12:])
            w = xi[group.angular]
            v = xi[group.linear] if group.position_dim else np.zeros(3)
            r = y[:9].reshape(3, 3)
            hat = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            return np.concatenate([(r @ hat).ravel(), r @ v, u])

        if d > 0:
            y = solve_ivp(rhs, (0.0, d), y, method="DOP853", rtol=rtol, atol=1e-13).y[:, -1]
    return y[:9].reshape(3, 3), y[9:12], y[12:12 + m]


def random_start(system, rng):
    fibre = system.group.random(rng, -1.0, 1.0)
    low, high = system.limits.base_bounds()
    return fibre, low + 0.5 * (high - low)


def user_trajectory(system, rng, pieces=16):
    """About 8 s of random controls within the limits."""
    return random_trajectory(system, rng, pieces=pieces, duration=(0.3, 0.7),
                             control_scale=0.9, start=random_start(system, rng))


# --- definitions ----------------------------------------------------------------------------
@pytest.mark.parametrize("change, field", [
    (dict(group="SE4"), "group"),
    (dict(base=[]), "limits.wx"),  # first order now: the base's limits are unknown names
    (dict(base="wx"), "base"),
    (dict(controls=["ax", "ay"]), "rate"),  # fewer controls than base: the general form
    (dict(rate=lambda z, u: u), "twist"),  # a twist of one argument beside a rate
    (dict(rate=lambda z, u: u[..., :2], twist=lambda z, u: z), "rate"),
    (dict(rate="u", twist=lambda z, u: z), "rate"),
    (dict(frames=lambda z: z), "frames"),  # SO3 has no parts
    (dict(base=["wx", "wx", "wz"]), "base"),
    (dict(base=["orientation", "wy", "wz"]), "base"),
    (dict(limits={"wx": [-1, 1]}), "limits.wy"),
    (dict(limits={**{k: [-1, 1] for k in ("wx", "wy", "wz", "ay", "az")}, "ax": [0.1, 1]}),
     "limits.ax"),
    (dict(limits={**{k: [-1, 1] for k in ("wx", "wy", "wz", "ax", "ay", "az")},
                  "speed": [0, 1]}), "limits.speed"),
    (dict(twist=lambda z: z[..., :2]), "twist"),
    (dict(twist=lambda z: z[0]), "twist"),
    (dict(twist=lambda z: z / 0.0), "twist"),
    (dict(twist=lambda z: 1 / 0), "twist"),
    (dict(twist="z"), "twist"),
])
def test_a_bad_definition_names_the_argument(change, field):
    args = dict(name="s", group="SO3", base=["wx", "wy", "wz"], controls=["ax", "ay", "az"],
                limits={k: [-1, 1] for k in ("wx", "wy", "wz", "ax", "ay", "az")},
                twist=lambda z: z)
    args.update(change)
    with pytest.raises(InputError) as err, np.errstate(all="ignore"):
        ompl_spc.SymmetricSystem(**args)
    assert err.value.field == field


def test_registry_gives_one_system_per_name_and_params():
    ompl_spc.register_system("test-spacecraft", spacecraft)
    a = system_from("test-spacecraft", {})
    assert a is system_from("test-spacecraft", {}) and a.source == "test-spacecraft"
    assert a.group is ompl_spc.SO3 and a.m == 3
    assert system_from("car", {}) is make_system("car")
    assert system_from("needle", {"curvature": 0.5}) is not system_from("needle",
                                                                         {"curvature": 0.6})
    with pytest.raises(InputError, match="built-in"):
        ompl_spc.register_system("car", spacecraft)


@pytest.mark.parametrize("name, message", [
    ("no_such_module_xyz:make", "cannot import"),
    ("json:no_such_factory", "no factory"),
    ("json:loads", "factory failed"),
    ("json:dumps", "returned str"),
    ("unknown-robot", "unknown system"),
])
def test_a_bad_factory_is_an_input_error_naming_the_system(name, message):
    with pytest.raises(InputError, match=message) as err:
        system_from(name, {})
    assert err.value.field == "system"


def test_a_factory_module_is_found_in_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "my_test_models.py").write_text(
        "import numpy as np\nimport ompl_spc\n\n"
        "def rover(params):\n"
        "    k = params.get('gain', 1.0)\n"
        "    limits = {'vx': [-1, 1], 'vy': [-1, 1], 'ax': [-1, 1], 'ay': [-1, 1]}\n"
        "    return ompl_spc.SymmetricSystem('rover', 'R2', ['vx', 'vy'], ['ax', 'ay'],\n"
        "                                    limits, lambda z: k * z)\n")
    monkeypatch.chdir(tmp_path)
    system = system_from("my_test_models:rover", {"gain": 2.0})
    assert system.group is ompl_spc.R2 and system.params == {"gain": 2.0}
    trajectory = Trajectory.create(system, ompl_spc.R2(np.zeros(2)), [0.5, 0.0],
                                   [[0.2, 0.4]], [1.0])
    # x' = 2 vx, y' = 2 vy with vx = 0.5 + 0.2 t, vy = 0.4 t: exact quadrature
    np.testing.assert_allclose(trajectory.final_fibre.translation, [1.2, 0.4], atol=1e-12)
    record = trajectory_json(trajectory)
    assert record["system"] == "my_test_models:rover" and record["params"] == {"gain": 2.0}
    again = parse_trajectory(json.loads(json.dumps(record)))
    assert again.system is system


# --- integration ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", USERS)
@pytest.mark.parametrize("seed", range(3))
def test_user_systems_agree_with_an_adaptive_integration(name, seed):
    system = USERS[name]()
    trajectory = user_trajectory(system, np.random.default_rng(seed))
    assert 6.0 < trajectory.duration < 10.0
    rotation, position, base = reference_final(system, trajectory)
    final = trajectory.final_fibre
    np.testing.assert_allclose(final.orientation_matrix(), rotation, atol=1e-7)
    if system.group.position_dim:
        np.testing.assert_allclose(final.translation, position, atol=1e-7)
    np.testing.assert_allclose(trajectory.final_base, base, atol=1e-9)


def test_the_car_defined_by_a_user_is_the_built_in_car():
    rng = np.random.default_rng(4)
    builtin, copy, generic = make_system("car"), car_copy(), car_copy(integrator="magnus")
    for _ in range(5):
        trajectory = random_trajectory(builtin, rng, pieces=20, duration=(0.2, 1.2))
        for other in (copy, generic):
            same = Trajectory.create(other, trajectory.start_fibre, trajectory.start_base,
                                     trajectory.controls, trajectory.durations)
            np.testing.assert_allclose(same.knots.params, trajectory.knots.params, atol=1e-7)
            np.testing.assert_allclose(same.stretch_twists, trajectory.stretch_twists,
                                       atol=1e-6)


@pytest.mark.parametrize("name", USERS)
def test_compiled_and_numpy_magnus_agree(name, monkeypatch):
    from ompl_spc.core import kernels

    if kernels.compiled_magnus() is None:
        pytest.skip("numba is not available")
    system = USERS[name]()
    trajectory = user_trajectory(system, np.random.default_rng(9))
    stretch = np.random.default_rng(10).uniform(0.5, 2.0, trajectory.n_pieces)
    compiled = trajectory.prepared.transforms(stretch, derivative=True)
    monkeypatch.setattr(kernels, "compiled_magnus", lambda: None)
    plain = system.prepare(trajectory.base_knots[:-1], trajectory.controls,
                           trajectory.durations, trajectory.substeps).transforms(stretch, True)
    np.testing.assert_allclose(compiled[0].matrix(), plain[0].matrix(), atol=1e-13)
    np.testing.assert_allclose(compiled[1], plain[1], atol=1e-9)


@pytest.mark.parametrize("name", USERS)
def test_stretch_jacobian_matches_finite_differences(name):
    system = USERS[name]()
    trajectory = user_trajectory(system, np.random.default_rng(5))
    indices = np.array([2, 7, 11])
    model = StretchModel(trajectory, indices)
    c = np.array([0.9, 1.2, 1.05])
    final, columns = model.final_and_jacobian(c)
    group = system.group
    for k in range(3):
        step = np.zeros(3)
        step[k] = 1e-6
        plus, minus = model.final(c + step), model.final(c - step)
        body = group.vee(np.linalg.inv(final) @ (plus - minus) / 2e-6)
        np.testing.assert_allclose(columns[:, k], body, atol=1e-6)


# --- correction -----------------------------------------------------------------------------
def reachable_problems(system, count, seed):
    """Goals where stretched copies of random trajectories end (so SPC can reach them)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        trajectory = user_trajectory(system, rng, pieces=12)
        goal, _, _ = perturbed_goal(trajectory, rng, count=system.group.dim, factors=(0.7, 1.4))
        out.append((trajectory, goal))
    return out


@pytest.mark.parametrize("name", USERS)
def test_spc_reaches_random_reachable_goals_of_user_systems(name):
    system = USERS[name]()
    problems = reachable_problems(system, 35, seed=11)
    reached = 0
    for trajectory, goal in problems:
        result = ompl_spc.correct(trajectory, goal, 1e-4)
        if not result.success:
            continue
        out = result.trajectory
        rotation, position, base = reference_final(system, out)
        target = goal.matrix()
        assert np.abs(rotation - target[:3, :3]).max() < 3e-4
        if system.group.position_dim:
            assert np.linalg.norm(position - target[:3, 3]) < 2e-4
        np.testing.assert_allclose(base, trajectory.final_base, atol=1e-9)
        reached += 1
    assert reached >= 0.97 * len(problems)


# --- the command line, with a system from the user's own module ------------------------------
CUSTOM = Path(__file__).resolve().parents[1] / "examples" / "custom_system"


def run_with_models(*args, cwd):
    env = {**os.environ, "PYTHONPATH": str(CUSTOM), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "ompl_spc", *map(str, args)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=600)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("name", ["aircraft", "spacecraft"])
def test_correct_command_with_a_system_of_a_user_module(name, tmp_path):
    code, out, err = run_with_models("correct", CUSTOM / f"correct_{name}.json", cwd=tmp_path)
    assert code == 0, err
    result = json.loads(out)
    assert result["success"] and result["trajectory"]["system"] == f"mymodels:{name}"
    assert result["orientation_error"] <= 1e-4 and "orientation" in result["final_state"]


def test_a_missing_user_module_is_one_line(tmp_path):
    record = json.loads((CUSTOM / "correct_aircraft.json").read_text())
    record["trajectory"]["system"] = "no_such_models:aircraft"
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(record))
    code, out, err = run_with_models("correct", path, cwd=tmp_path)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "trajectory.system" in err, err


@pytest.mark.slow
def test_plan_command_with_a_system_of_a_user_module(tmp_path):
    code, out, err = run_with_models("plan", CUSTOM / "plan_aircraft.json", "--time", "120",
                                     "--seed", "1", cwd=tmp_path)
    result = json.loads(out)
    assert code == 0 and result["exact"] and result["collision_free"], err
    assert result["trajectory"]["system"] == "mymodels:aircraft"


@pytest.mark.parametrize("change, field", [
    (dict(rate=lambda z, u: u[..., :1]), "rate"),  # a first-order system with a rate
    (dict(twist=lambda z: np.stack([z[..., 0]] * 3, -1)), "twist"),  # needs (z, u)
    (dict(frames=lambda z: np.zeros(z.shape[:-1] + (1, 2))), "frames"),
    (dict(frames=lambda z: np.zeros(z.shape[:-1] + (3,))), "frames"),
    (dict(limits={"v": [0.2, 0.1], "omega": [-1, 1]}), "limits.v"),
])
def test_a_bad_general_definition_names_the_argument(change, field):
    args = dict(name="s", group="SE2", base=[], controls=["v", "omega"],
                limits={"v": [0.25, 0.5], "omega": [-1, 1]},  # need not contain 0
                twist=lambda z, u: np.stack([u[..., 0], 0 * u[..., 0], u[..., 1]], -1))
    ompl_spc.SymmetricSystem(**args)  # the unchanged definition is valid
    args.update(change)
    with pytest.raises(InputError) as err, np.errstate(all="ignore"):
        ompl_spc.SymmetricSystem(**args)
    assert err.value.field == field
