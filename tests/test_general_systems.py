"""General symmetric systems (SPEC section 6): the kinematic car, the unicycle (also one
that can neither stop nor reverse), a car with a trailer and a planar quadrotor
(``examples/custom_system/vehicles.py``).

- integration against DOP853 (rtol = atol = 1e-12) on the full state, written out in
  world coordinates (``benchmarks/general_systems.py``), <= 1e-7 per 10 units of travel;
- a free correction of each system, verified by integrating the output from its controls
  (goal error, control limits, base limits along the path);
- the deformation of a piece keeps its end base, and so the rest of the path;
- ``ompl-spc simulate`` and ``correct`` on files of these systems.

Budgets are work (the correction's iteration count), never seconds.
"""

import json
import sys

import numpy as np
import pytest
from conftest import EXAMPLES, ROOT, run
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(ROOT / "benchmarks"))
import general_systems as gs  # noqa: E402

from ompl_spc.core.errors import InputError  # noqa: E402
from ompl_spc.core.trajectory import Trajectory  # noqa: E402
from ompl_spc.correction import correct  # noqa: E402
from ompl_spc.formats import trajectory_json  # noqa: E402

CUSTOM = EXAMPLES / "custom_system"
FLOOR = 1e-7  # per 10 units of travel
ENV = {"PYTHONPATH": str(CUSTOM)}


# --- the systems as defined -----------------------------------------------------------------
def test_car_trailer_is_specs_definition():
    system = gs.system("trailer")
    assert system.general and system.group.name == "SE2" and system.base == ("beta",)
    assert system.controls == ("v", "steer") and system.parts == 2
    assert system.limits["beta"] == (-0.785, 0.785) and system.limits["v"] == (-0.1, 0.5)
    assert system.limits["steer"] == (-1.047, 1.047)
    z, u = np.array([0.3]), np.array([0.4, 0.2])
    np.testing.assert_allclose(system.twist(z, u), [0.4, 0.0, 0.4 * np.tan(0.2) / 0.25])
    np.testing.assert_allclose(system.rate(z, u),
                               [0.4 * np.tan(0.2) / 0.25 - 0.4 / 0.5 * np.sin(0.3)])
    np.testing.assert_allclose(system.part_frames(z)[0],
                               [-0.5 * np.cos(0.3), 0.5 * np.sin(0.3), -0.3])


def test_planar_quadrotor_hovers_and_falls():
    system = gs.system("quadrotor")
    assert system.group.name == "R2" and system.base == ("theta", "vx", "vz", "omega")
    hover = 0.5 * 0.5 * 9.81
    rest = np.zeros(4)
    np.testing.assert_allclose(system.rate(rest, [hover, hover]), 0.0, atol=1e-12)
    np.testing.assert_allclose(system.rate(rest, [0.0, 0.0]), [0.0, 0.0, -9.81, 0.0])
    np.testing.assert_allclose(system.twist([0.1, 0.7, -0.2, 0.0], [1.0, 1.0]), [0.7, -0.2])
    # one second of free fall from rest: z = -g/2, exactly (the integrator is RK4 on R2)
    trajectory = Trajectory.create(system, system.group.identity(), rest, [[0.0, 0.0]], [1.0])
    np.testing.assert_allclose(np.ravel(trajectory.final_fibre.translation), [0.0, -4.905],
                               atol=1e-12)
    np.testing.assert_allclose(trajectory.final_base, [0.0, 0.0, -9.81, 0.0], atol=1e-12)


# --- accuracy -------------------------------------------------------------------------------
@pytest.mark.parametrize("label", gs.GENERAL)
@settings(max_examples=3)
@given(seed=st.integers(0, 2**31 - 1))
def test_integration_matches_dop853_on_the_full_state(label, seed):
    system = gs.system(label)
    trajectory = gs.travelling(system, np.random.default_rng(seed))
    reference, travel = gs.reference_knots(trajectory)
    assert travel >= 10.0
    position, angle, base = np.array(gs.state_errors(
        system, gs.trajectory_states(trajectory), reference)) * 10.0 / travel
    assert position <= FLOOR and angle <= FLOOR and base <= FLOOR, (position, angle, base)


# --- free correction, verified by re-integration ----------------------------------------------
SOLVED = ["kinematic_car", "unicycle", "unicycle_forward", "trailer"]


@pytest.mark.parametrize("label", SOLVED + [pytest.param("quadrotor", marks=pytest.mark.slow)])
def test_free_correction_is_verified_by_reintegration(label):
    """Every success is verified; most problems are reached (the trailer gets more seeds:
    its hard problems take the retry with windows of two pieces, which a busy machine's
    60-s safety net may cut, so its floor counts only the easy ones)."""
    seeds, floor = (10, 7) if label == "trailer" else (3, 2)
    reached = 0
    for seed in range(seeds):
        rng = np.random.default_rng([seed, 2207])
        trajectory = gs.random_trajectory(gs.system(label), rng)
        goal = gs.moved_goal(trajectory, rng)
        result = correct(trajectory, goal, gs.TOLERANCE)
        if result.success:
            assert gs.verified(trajectory, result.trajectory, goal) == ""
            reached += 1
    assert reached >= floor


def test_forward_unicycle_correction_keeps_its_speed_limits():
    rng = np.random.default_rng([0, 2207])
    trajectory = gs.random_trajectory(gs.system("unicycle_forward"), rng)
    goal = gs.moved_goal(trajectory, rng)
    result = correct(trajectory, goal, gs.TOLERANCE)
    assert result.success
    speeds = result.trajectory.controls[:, 0]
    assert np.all(speeds >= 0.25 - 1e-9) and np.all(speeds <= 0.5 + 1e-9)


# --- the deformation keeps the end base -----------------------------------------------------
@pytest.mark.parametrize("label", ["trailer", "kinematic_car", "unicycle_forward"])
def test_deformation_keeps_each_pieces_end_base(label):
    rng = np.random.default_rng(5)
    trajectory = gs.random_trajectory(gs.system(label), rng, pieces=10)
    low, high = trajectory.stretch_bounds()
    indices = np.array([1, 4, 7])
    assert np.all(low[indices] < 1.0) and np.all(high[indices] > 1.0)
    factors = np.where(rng.random(3) < 0.5, 1.0 + 0.5 * (high[indices] - 1.0),
                       1.0 - 0.5 * (1.0 - low[indices]))
    moved = trajectory.stretched(indices, factors)
    fresh = Trajectory.create(trajectory.system, trajectory.start_fibre,
                              trajectory.start_base, moved.controls, moved.durations)
    # at the piece's own sub-steps the end base is kept to the restoration's tolerance;
    # integrated afresh (new sub-step counts) to the integrator's accuracy
    np.testing.assert_allclose(moved.base_knots, trajectory.base_knots, atol=1e-10)
    np.testing.assert_allclose(fresh.base_knots, trajectory.base_knots, atol=1e-6)
    assert gs.verified(trajectory, fresh, _goal(fresh)) == ""  # within every limit
    changed = np.any(np.abs(moved.controls - trajectory.controls) > 1e-9, axis=1) | (
        np.abs(moved.durations - trajectory.durations) > 1e-9)
    np.testing.assert_array_equal(np.nonzero(changed)[0], indices)
    error = trajectory.final_fibre.inverse().compose(fresh.final_fibre).log()
    assert np.linalg.norm(np.real(np.asarray(error))) > 1e-4  # and the end really moves


def test_reversing_trailer_piece_near_its_speed_limit_still_deforms():
    """A driftless robot's speed and duration trade freely: the deformation of a piece
    reversing just above the speed limit changes what has room (its steering, its
    duration), so its bounds stay wide, and the deformed path keeps every limit."""
    system = gs.system("trailer")
    trajectory = Trajectory.create(system, system.group.identity(), [0.2],
                                   np.array([[0.3, 0.2], [-0.095, 0.3], [0.3, -0.2]]),
                                   np.full(3, 0.5))
    low, high = trajectory.stretch_bounds()
    assert low[1] < 0.6 and high[1] > 1.5  # the speed has 0.005 m/s of room
    for factor in (1.0 - 0.9 * (1.0 - low[1]), 1.0 + 0.9 * (high[1] - 1.0)):
        moved = trajectory.stretched(np.array([1]), np.array([factor]))
        fresh = Trajectory.create(system, trajectory.start_fibre, trajectory.start_base,
                                  moved.controls, moved.durations)
        np.testing.assert_allclose(fresh.base_knots, trajectory.base_knots, atol=1e-6)
        assert gs.verified(trajectory, fresh, _goal(fresh)) == ""


def test_with_window_changes_pieces_together():
    system = gs.system("trailer")
    wide = system.with_window(2)
    assert (system.window, wide.window) == (1, 2)
    trajectory = gs.random_trajectory(wide, np.random.default_rng(1), pieces=6)
    np.testing.assert_array_equal(trajectory.window_starts(), [0, 2, 4])
    with pytest.raises(InputError, match="window"):
        gs.system("quadrotor").with_window(1)  # its own window is 2


def _goal(trajectory):
    from ompl_spc.core.goal import Goal

    return Goal(trajectory.final_fibre)


# --- command line ---------------------------------------------------------------------------
@pytest.mark.parametrize("label", ["trailer", "quadrotor", "kinematic_car"])
def test_simulate_command_on_a_general_trajectory(tmp_path, label):
    trajectory = gs.random_trajectory(gs.system(label), np.random.default_rng(3), pieces=6)
    path = tmp_path / "trajectory.json"
    path.write_text(json.dumps(trajectory_json(trajectory)))
    code, out, err = run("simulate", path, env=ENV)
    assert code == 0, err
    result = json.loads(out)
    assert len(result["states"]) == trajectory.n_pieces + 1
    reference, _ = gs.reference_knots(trajectory)
    final = result["final_state"]
    names = trajectory.system.base
    if trajectory.group.name == "SE2":
        got = [final["x"], final["y"], final["theta"], *(final[n] for n in names)]
        got[2] = reference[-1, 2] + np.angle(np.exp(1j * (got[2] - reference[-1, 2])))
    else:
        got = [*final["position"], *(final[n] for n in names)]
    np.testing.assert_allclose(got, reference[-1], atol=1e-8)


def test_correct_command_on_the_trailer_file(tmp_path):
    out = tmp_path / "result.json"
    code, _, err = run("correct", CUSTOM / "correct_trailer.json", "-o", out, env=ENV)
    assert code == 0, err
    result = json.loads(out.read_text())
    assert result["success"] and result["trajectory"]["system"] == "vehicles:car_trailer"
    assert result["position_error"] <= 1e-3 and result["orientation_error"] <= 1e-3
