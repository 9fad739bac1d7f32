"""Scene: FCL validity against exact geometry, first collision along trajectories, input errors.

The exact geometry here is independent of FCL: signed distances of oriented rectangles
(separating axes, vertex-edge distances), of a rectangle and a disc (box SDF), and of
points and spheres to boxes and spheres in 3-D.
"""

import copy
import json

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from ompl_spc.core.errors import InputError
from ompl_spc.core.geometry import closed_form
from ompl_spc.core.lie import SE2, SE3
from ompl_spc.core.registry import make_system
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.formats import parse_scene, scene_json

CAR = make_system("car")
SEGWAY = make_system("segway")
NEEDLE = make_system("needle", curvature=0.5)
NEAR = 0.02  # states closer than this to an obstacle boundary are not compared
BOX_ROBOT = {"type": "box", "size": [0.4, 0.2]}


# --- exact geometry -------------------------------------------------------------------------
def box_sdf(local, half):
    """Signed distance from points (in the box frame) to an axis-aligned box."""
    q = np.abs(local) - half
    return np.linalg.norm(np.maximum(q, 0), axis=-1) + np.minimum(q.max(axis=-1), 0)


def rot2(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def corners(center, theta, half):
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    return center[..., None, :] + np.einsum("...ij,kj->...ki", rot2(theta), signs)


def segment_distance(p, a, b):
    """Distances (..., k, e) from points p (..., k, 2) to segments a-b (..., e, 2)."""
    ab = b - a
    ap = p[..., :, None, :] - a[..., None, :, :]
    t = np.clip(np.sum(ap * ab[..., None, :, :], -1) / np.sum(ab * ab, -1)[..., None, :], 0, 1)
    return np.linalg.norm(ap - t[..., None] * ab[..., None, :, :], axis=-1)


def rect_rect_sd(c1, t1, h1, c2, t2, h2):
    """Signed distance between oriented rectangles (batched over the first one)."""
    t2 = np.broadcast_to(t2, np.shape(t1))
    axes = np.concatenate([rot2(t1), rot2(t2)], -1)  # columns: axes of both rectangles
    d = c2 - c1
    sep = []
    for k in range(4):
        a = axes[..., :, k]
        proj1 = sum(h1[i] * np.abs(np.sum(rot2(t1)[..., :, i] * a, -1)) for i in range(2))
        proj2 = sum(h2[i] * np.abs(np.sum(rot2(t2)[..., :, i] * a, -1)) for i in range(2))
        sep.append(np.abs(np.sum(d * a, -1)) - proj1 - proj2)
    penetration = np.max(sep, axis=0)
    k1 = corners(c1, t1, h1)
    k2 = corners(np.broadcast_to(c2, c1.shape), t2, h2)
    dist = np.minimum(segment_distance(k1, k2, np.roll(k2, -1, -2)).min(axis=(-1, -2)),
                      segment_distance(k2, k1, np.roll(k1, -1, -2)).min(axis=(-1, -2)))
    return np.where(penetration > 0, dist, penetration)


def exact_sd_2d(scene, params):
    """Signed distance (N, M) from robot poses (N, 3) to each obstacle, in the plane."""
    pos, theta = params[:, :2], params[:, 2]
    out = []
    for o in scene.obstacles:
        c = np.asarray(o.center)
        if scene.robot.type == "point":
            if o.type == "circle":
                out.append(np.linalg.norm(pos - c, axis=-1) - o.radius)
            else:
                local = (pos - c) @ rot2(o.yaw)
                out.append(box_sdf(local, np.asarray(o.size) / 2))
            continue
        half = np.asarray(scene.robot.size) / 2
        if o.type == "circle":
            local = np.einsum("nji,nj->ni", rot2(theta), c - pos)
            out.append(box_sdf(local, half) - o.radius)
        else:
            out.append(rect_rect_sd(pos, theta, half, c, o.yaw, np.asarray(o.size) / 2))
    return np.stack(out, -1)


def exact_sd_3d(scene, pos):
    r = scene.robot.radius or 0.0
    out = []
    for o in scene.obstacles:
        c = np.asarray(o.center)
        if o.type == "sphere":
            out.append(np.linalg.norm(pos - c, axis=-1) - o.radius - r)
        else:
            rot = Rotation.from_quat(o.orientation, scalar_first=True).as_matrix()
            out.append(box_sdf((pos - c) @ rot, np.asarray(o.size) / 2) - r)
    return np.stack(out, -1)


def exact_sd(scene, fibre):
    if scene.dim == 2:
        return exact_sd_2d(scene, np.atleast_2d(fibre.params)), np.atleast_2d(fibre.params)[:, :2]
    pos = np.asarray(fibre.translation).reshape(-1, 3)
    return exact_sd_3d(scene, pos), pos


def exact_valid(scene, fibre):
    sd, pos = exact_sd(scene, fibre)
    inside = np.all((pos >= scene.bounds_low) & (pos <= scene.bounds_high), axis=1)
    return inside & np.all(sd > 0, axis=1), np.min(np.abs(sd), axis=1)


def exact_margin(scene, fibre):
    """min(distance to the nearest obstacle, distance to the bounds); <= 0 when invalid."""
    sd, pos = exact_sd(scene, fibre)
    bounds = np.minimum(pos - scene.bounds_low, scene.bounds_high - pos).min(axis=1)
    return np.minimum(sd.min(axis=1), bounds)


# --- random scenes --------------------------------------------------------------------------
def random_scene_2d(rng, robot):
    obstacles = []
    for _ in range(rng.integers(1, 9)):
        center = rng.uniform(-4, 4, 2).tolist()
        if rng.random() < 0.5:
            obstacles.append({"type": "circle", "center": center,
                              "radius": float(rng.uniform(0.05, 1.0))})
        else:
            obstacles.append({"type": "box", "center": center,
                              "size": rng.uniform(0.1, 2.0, 2).tolist(),
                              "yaw": float(rng.uniform(-np.pi, np.pi))})
    return parse_scene({"bounds": {"low": [-5, -5], "high": [5, 5]}, "robot": robot,
                            "obstacles": obstacles}, CAR)


def random_scene_3d(rng, robot):
    obstacles = []
    for _ in range(rng.integers(1, 9)):
        center = rng.uniform(-2, 2, 3).tolist()
        if rng.random() < 0.5:
            obstacles.append({"type": "sphere", "center": center,
                              "radius": float(rng.uniform(0.05, 0.8))})
        else:
            obstacles.append({"type": "box", "center": center,
                              "size": rng.uniform(0.1, 1.5, 3).tolist(),
                              "orientation": rng.normal(size=4).tolist()})
    return parse_scene({"bounds": {"low": [-2.5, -2.5, -2.5], "high": [2.5, 2.5, 2.5]},
                            "robot": robot, "obstacles": obstacles}, NEEDLE)


def random_robot(rng, dim):
    if rng.random() < 0.3:
        return {"type": "point"}
    if dim == 2:
        return {"type": "box", "size": [float(rng.uniform(0.1, 0.8)),
                                        float(rng.uniform(0.05, 0.5))]}
    return {"type": "sphere", "radius": float(rng.uniform(0.02, 0.3))}


@pytest.mark.parametrize("dim", [2, 3])
def test_fcl_validity_agrees_with_exact_geometry(dim):
    rng = np.random.default_rng(dim)
    agree = compared = 0
    for _ in range(40):
        robot = random_robot(rng, dim)
        if dim == 2:
            scene = random_scene_2d(rng, robot)
            fibre = SE2(np.column_stack([rng.uniform(-5.5, 5.5, (250, 2)),
                                         rng.uniform(-np.pi, np.pi, 250)]))
        else:
            scene = random_scene_3d(rng, robot)
            fibre = SE3(Rotation.random(250, rng=rng).as_matrix(), rng.uniform(-2.7, 2.7, (250, 3)))
        expected, boundary = exact_valid(scene, fibre)
        far = boundary >= NEAR
        agree += np.sum(scene.valid(fibre)[far] == expected[far])
        compared += np.sum(far)
        # clearance: the exact distance outside obstacles, negative inside
        sd = exact_sd(scene, fibre)[0].min(axis=1)
        clearance = scene.clearance(fibre)
        np.testing.assert_allclose(clearance[sd > NEAR], sd[sd > NEAR], atol=1e-4)
        assert np.all(clearance[sd < -NEAR] < 0)
    print(f"agreement {agree}/{compared} = {agree / compared:.5f}")
    assert compared > 8000
    assert agree / compared >= 0.999


def test_unbatched_and_batched_shapes():
    scene = parse_scene({"bounds": {"low": [-1, -1], "high": [1, 1]}, "robot": BOX_ROBOT,
                             "obstacles": [{"type": "circle", "center": [0.5, 0], "radius": 0.1}]},
                            CAR)
    single = scene.valid(SE2(np.array([0.0, 0.0, 0.0])))
    assert single.shape == () and bool(single)
    assert not scene.valid(SE2(np.array([0.5, 0.0, 1.0])))
    assert scene.valid(SE2(np.zeros((2, 4, 3)))).shape == (2, 4)
    assert not scene.valid(SE2(np.array([1.01, 0.0, 0.0])))  # out of bounds
    assert scene.valid(SE2(np.array([1.0, 0.0, 0.0])))  # bounds are inclusive
    assert scene.clearance(SE2(np.array([0.0, 0.0, 0.0]))) == pytest.approx(0.2, abs=1e-6)
    assert scene.distances(SE2(np.array([0.0, 0.0, 0.0]))) == pytest.approx([0.2], abs=1e-12)
    empty = parse_scene({"bounds": {"low": [-1, -1], "high": [1, 1]}}, CAR)
    assert empty.clearance(SE2(np.zeros(3))) == np.inf
    assert empty.distances(SE2(np.zeros((4, 3)))).shape == (4, 0)
    assert empty.robot.type == "point" and empty.obstacles == []


def test_round_trip():
    obj = {"bounds": {"low": [-10, -10], "high": [10, 10]}, "robot": BOX_ROBOT,
           "obstacles": [{"type": "box", "center": [2, 1], "size": [1, 0.5], "yaw": 0.3},
                         {"type": "circle", "center": [4, -1], "radius": 0.5}]}
    out = scene_json(parse_scene(obj, CAR))
    assert json.loads(json.dumps(out)) == out
    assert scene_json(parse_scene(out, CAR)) == out
    assert out["obstacles"][0] == obj["obstacles"][0]
    needle = {"bounds": {"low": [0, 0, 0], "high": [1, 2, 3]}, "robot": {"type": "sphere",
                                                                       "radius": 0.1},
              "obstacles": [{"type": "box", "center": [0.5, 0.5, 0.5], "size": [0.1, 0.2, 0.3],
                             "orientation": [2, 0, 0, 0]},
                            {"type": "sphere", "center": [0.2, 0.2, 0.2], "radius": 0.05}]}
    out = scene_json(parse_scene(needle, NEEDLE))
    assert out["obstacles"][0]["orientation"] == [1.0, 0.0, 0.0, 0.0]
    assert scene_json(parse_scene(out, NEEDLE)) == out


# --- first collision ------------------------------------------------------------------------
def straight(system, start, speed, duration, accel=0.0):
    return Trajectory.create(system, start, [speed, 0.0], [[accel, 0.0]], [duration])


@pytest.mark.parametrize("obstacle", [{"type": "box", "center": [3, 0], "size": [1, 1]},
                                      {"type": "circle", "center": [3, 0.05], "radius": 0.5},
                                      {"type": "box", "center": [2.55, 0], "size": [0.1, 3]}])
def test_first_collision_straight_into_obstacle(obstacle):
    scene = parse_scene({"bounds": {"low": [-10, -10], "high": [10, 10]},
                             "robot": BOX_ROBOT, "obstacles": [obstacle]}, CAR)
    # front face at x + 0.2 meets the obstacle at x = 2.5 - 0.2
    trajectory = straight(CAR, SE2(np.zeros(3)), 0.5, 6.0, accel=0.5)
    contact = brentq(lambda t: 0.5 * t + 0.25 * t * t - 2.3, 0, 6)
    assert scene.first_collision(trajectory) == pytest.approx(contact, abs=1e-3)
    assert not scene.trajectory_valid(trajectory)
    # passing 1 cm beside the obstacle (or past its end) stays clear
    side = 0.1 + 0.01 + (obstacle.get("radius") or obstacle["size"][1] / 2)
    side += obstacle["center"][1]
    beside = straight(CAR, SE2(np.array([0.0, side, 0.0])), 2.0, 3.0)
    assert scene.first_collision(beside) is None
    assert scene.trajectory_valid(beside)


def test_first_collision_rotating_box():
    """A segway turning in place sweeps its corner into a small circle."""
    scene = parse_scene({"bounds": {"low": [-1, -1], "high": [1, 1]}, "robot": BOX_ROBOT,
                             "obstacles": [{"type": "circle", "center": [0.0, 0.19],
                                            "radius": 0.01}]}, SEGWAY)
    trajectory = Trajectory.create(SEGWAY, SE2(np.zeros(3)), [0.0, 1.5], [[0.0, 0.0]], [2.0])
    q0 = np.array([0.0, 0.19])
    contact = brentq(lambda t: box_sdf(q0 @ rot2(1.5 * t), np.array([0.2, 0.1])) - 0.01, 0, 1)
    assert scene.first_collision(trajectory) == pytest.approx(contact, abs=1e-3)


@pytest.mark.parametrize("depth", [2e-4, -2e-4])
def test_grazing_corner(depth):
    """The corner of a turning box robot grazes a small circle for a few ms: a penetration
    of 0.2 mm is found, a miss by 0.2 mm is not reported."""
    reach = np.hypot(0.2, 0.1) + 0.01 - depth
    center = reach * np.array([np.cos(1.0), np.sin(1.0)])
    scene = parse_scene({"bounds": {"low": [-1, -1], "high": [1, 1]}, "robot": BOX_ROBOT,
                             "obstacles": [{"type": "circle", "center": center.tolist(),
                                            "radius": 0.01}]}, SEGWAY)
    trajectory = Trajectory.create(SEGWAY, SE2(np.zeros(3)), [0.0, 1.5], [[0.0, 0.0]], [1.0])
    found = scene.first_collision(trajectory)
    assert (found is not None) == (depth > 0)
    if found is not None:  # the corner's bearing atan(1/2) turned by 1.5 t reaches 1 rad
        corner = np.arctan2(0.1, 0.2)
        assert abs(corner + 1.5 * found - 1.0) < 0.02


def needle_position(t, speed=1.0, kappa=0.5):
    s = kappa * speed * t
    return np.array([0.0, (np.cos(s) - 1) / kappa, np.sin(s) / kappa])


@pytest.mark.parametrize("robot", [{"type": "point"}, {"type": "sphere", "radius": 0.05}])
def test_needle_first_collision_on_arc(robot):
    """Along the needle's circle of radius 1/curvature, into a 7 cm sphere."""
    r = robot.get("radius", 0.0)
    position = needle_position(2.0)
    for offset, hits in [(0.0, True), (0.071 + r + 0.005, False)]:
        center = position + np.array([offset, 0, 0])
        scene = parse_scene({"bounds": {"low": [-5, -5, -5], "high": [5, 5, 5]},
                                 "robot": robot, "obstacles": [{"type": "sphere",
                                                                "center": center.tolist(),
                                                                "radius": 0.07}]}, NEEDLE)
        trajectory = straight(NEEDLE, SE3.identity(), 1.0, 4.0)
        found = scene.first_collision(trajectory)
        if hits:
            contact = brentq(lambda t, c=center: np.linalg.norm(needle_position(t) - c)
                             - 0.07 - r, 1.0, 2.0)
            assert found == pytest.approx(contact, abs=1e-3)
        else:
            assert found is None


def test_first_collision_out_of_bounds():
    scene = parse_scene({"bounds": {"low": [-1, -1], "high": [1, 1]}}, CAR)
    assert scene.first_collision(straight(CAR, SE2(np.zeros(3)), 0.5, 4.0)) == \
        pytest.approx(2.0, abs=1e-3)
    assert scene.first_collision(straight(CAR, SE2(np.array([2.0, 0, 0])), 0.5, 1.0)) == 0.0


def random_trajectory(rng, system, start):
    n = int(rng.integers(2, 5))
    limits = system.limits
    base = [rng.uniform(0.5, 2.0), rng.uniform(*limits["omega"])]
    controls = np.column_stack([rng.uniform(*limits["a"], n), rng.uniform(*limits["rho"], n)])
    durations = rng.uniform(0.3, 1.5, n)
    # keep v and omega inside their limits by clipping each piece's control
    knots = np.array(base, dtype=float)
    for i in range(n):
        for j, (low, high) in enumerate([limits["v"], limits["omega"]]):
            end = np.clip(knots[j] + controls[i, j] * durations[i], low, high)
            controls[i, j] = (end - knots[j]) / durations[i]
        knots = knots + controls[i] * durations[i]
    return Trajectory.create(system, start, base, controls, durations)


def thin_scene(rng, system, robot):
    if system is NEEDLE:
        obstacles = [{"type": "sphere", "center": rng.uniform(-1.5, 1.5, 3).tolist(),
                      "radius": 0.07} for _ in range(12)]
        bounds = {"low": [-4, -4, -4], "high": [4, 4, 4]}
    else:
        obstacles = [{"type": "box", "center": rng.uniform(-2, 2, 2).tolist(),
                      "size": [float(rng.uniform(0.1, 1.5)), 0.1],
                      "yaw": float(rng.uniform(-np.pi, np.pi))}
                     for _ in range(int(rng.integers(2, 7)))]
        obstacles += [{"type": "circle", "center": rng.uniform(-2, 2, 2).tolist(),
                       "radius": 0.05}]
        bounds = {"low": [-4, -4], "high": [4, 4]}
    return parse_scene({"bounds": bounds, "robot": robot, "obstacles": obstacles}, system)


@pytest.mark.parametrize("system, robot, runs", [
    (CAR, BOX_ROBOT, 100), (SEGWAY, BOX_ROBOT, 50), (CAR, {"type": "point"}, 40),
    (NEEDLE, {"type": "point"}, 40), (NEEDLE, {"type": "sphere", "radius": 0.05}, 30)])
def test_first_collision_matches_dense_exact_sampling(system, robot, runs):
    """Whatever first_collision calls clear has no contact when sampled every 5 ms (as the
    independent checker does); where it reports a contact, the state there touches and
    every earlier sample is clear."""
    rng = np.random.default_rng(len(robot) + runs)
    clear = hit = 0
    for _ in range(runs):
        scene = thin_scene(rng, system, robot)
        if system is NEEDLE:
            start = SE3(Rotation.random(rng=rng).as_matrix(), rng.uniform(-1.5, 1.5, 3))
        else:
            start = SE2(np.append(rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)))
        trajectory = random_trajectory(rng, system, start)
        if not scene.valid(start):
            continue
        found = scene.first_collision(trajectory)
        samples = trajectory.sample(0.005)
        times, fibre = samples.times, samples.fibre
        margin = exact_margin(scene, fibre)
        if found is None:
            clear += 1
            assert margin.min() > -1e-5
        else:
            hit += 1
            assert np.all(margin[times < found - 1e-3] > -1e-5)
            at = exact_margin(scene, trajectory.state_at(found)[0])[0]
            assert -5e-4 < at < 1e-5
            assert not scene.valid(trajectory.state_at(found)[0])
    assert clear >= runs // 10 and hit >= runs // 10, (clear, hit)


def test_first_collision_after_a_known_free_start():
    """With the start known free up to a time before the first contact, the search from the
    piece running then finds the very same contact (the same samples, fewer of them
    checked); a stretch keeps free what it leaves alone."""
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(60):
        scene = thin_scene(rng, CAR, BOX_ROBOT)
        start = SE2(np.append(rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)))
        trajectory = random_trajectory(rng, CAR, start)
        if not scene.valid(start):
            continue
        whole = scene.first_collision(trajectory)
        known = trajectory.knot_times[1] + 0.5 * trajectory.durations[1]
        if whole is not None and whole <= known:
            continue
        after = scene.first_collision(trajectory, free_until=known)
        assert (after is None) == (whole is None)
        if whole is not None:
            assert after == whole
            compared += 1
        last = trajectory.n_pieces - 1
        stretched = trajectory.stretched([last], [1.2])
        assert trajectory.shared_start(stretched) == trajectory.knot_times[last]
        assert trajectory.shared_start(trajectory.with_start(start.compose(
            SE2(np.array([0.1, 0.0, 0.0]))))) == 0.0
    assert compared >= 5


@pytest.mark.skipif(not closed_form.compiled_available(), reason="numba is missing")
@pytest.mark.parametrize("robot", [BOX_ROBOT, {"type": "point"}, {"type": "circle",
                                                                   "radius": 0.15}])
def test_compiled_narrow_phase_agrees_with_numpy(robot):
    """The compiled kernel and the NumPy closed forms find the same first contact (or none)
    on the same paths among boxes and circles."""
    rng = np.random.default_rng(7)
    found = []
    try:
        for _ in range(30):
            scene = random_scene_2d(rng, robot)
            start = SE2(np.append(rng.uniform(-4, 4, 2), rng.uniform(-np.pi, np.pi)))
            if not scene.valid(start):
                continue
            trajectory = random_trajectory(rng, CAR, start)
            answers = []
            for compiled in (True, False):
                closed_form.use_compiled(compiled)
                answers.append((scene.first_collision(trajectory),
                                scene.trajectory_valid(trajectory)))
            (fast, fast_valid), (slow, slow_valid) = answers
            assert fast_valid == slow_valid and (fast is None) == (slow is None)
            if fast is not None:
                assert fast == pytest.approx(slow, abs=1e-9)
            found.append(fast is not None)
    finally:
        closed_form.use_compiled(True)
    assert 3 <= sum(found) <= len(found) - 3, found


# --- bad input ------------------------------------------------------------------------------
GOOD_2D = {"bounds": {"low": [-10, -10], "high": [10, 10]}, "robot": BOX_ROBOT,
           "obstacles": [{"type": "box", "center": [2, 1], "size": [1, 0.5], "yaw": 0.3},
                         {"type": "circle", "center": [4, -1], "radius": 0.5}]}
GOOD_3D = {"bounds": {"low": [0, 0, 0], "high": [1, 1, 1]}, "robot": {"type": "sphere",
                                                                    "radius": 0.1},
           "obstacles": [{"type": "box", "center": [0.5, 0.5, 0.5], "size": [0.1, 0.2, 0.3]},
                         {"type": "sphere", "center": [0.2, 0.2, 0.2], "radius": 0.05}]}


def _set(obj, path, value):
    *head, last = path
    for key in head:
        obj = obj[key]
    if value is KeyError:
        del obj[last]
    else:
        obj[last] = value


@pytest.mark.parametrize("good, system, path, value, field", [
    (GOOD_2D, CAR, ["bounds"], KeyError, "scene.bounds"),
    (GOOD_2D, CAR, ["bounds", "low"], [0, 0, 0], "scene.bounds.low"),
    (GOOD_2D, CAR, ["bounds", "high"], [10, float("nan")], "scene.bounds.high[1]"),
    (GOOD_2D, CAR, ["bounds", "high"], [10, -11], "scene.bounds"),
    (GOOD_2D, CAR, ["bounds", "low"], [True, 0], "scene.bounds.low[0]"),
    (GOOD_2D, CAR, ["robot", "type"], "sphere", "scene.robot.type"),
    (GOOD_2D, CAR, ["robot", "size"], [0.4, -0.2], "scene.robot.size[1]"),
    (GOOD_2D, CAR, ["robot"], "box", "scene.robot"),
    (GOOD_2D, CAR, ["obstacles"], {}, "scene.obstacles"),
    (GOOD_2D, CAR, ["obstacles", 1, "radius"], 0, "scene.obstacles[1].radius"),
    (GOOD_2D, CAR, ["obstacles", 1, "radius"], KeyError, "scene.obstacles[1].radius"),
    (GOOD_2D, CAR, ["obstacles", 0, "center"], KeyError, "scene.obstacles[0].center"),
    (GOOD_2D, CAR, ["obstacles", 0, "yaw"], "0.3", "scene.obstacles[0].yaw"),
    (GOOD_2D, CAR, ["obstacles", 0, "type"], KeyError, "scene.obstacles[0].type"),
    (GOOD_2D, CAR, ["obstacles", 0, "size"], [1, 0.5, 1], "scene.obstacles[0].size"),
    (GOOD_3D, NEEDLE, ["obstacles", 0, "orientation"], [0, 0, 0, 0],
     "scene.obstacles[0].orientation"),
    (GOOD_3D, NEEDLE, ["obstacles", 0, "size"], [1, 1], "scene.obstacles[0].size"),
    (GOOD_3D, NEEDLE, ["obstacles", 1, "type"], "circle", "scene.obstacles[1].type"),
    (GOOD_3D, NEEDLE, ["robot", "type"], "box", "scene.robot.type"),
    (GOOD_3D, NEEDLE, ["robot", "radius"], float("inf"), "scene.robot.radius"),
    (GOOD_3D, NEEDLE, ["obstacles", 1, "center"], [0, 0], "scene.obstacles[1].center"),
])
def test_bad_input_names_the_field(good, system, path, value, field):
    obj = copy.deepcopy(good)
    parse_scene(obj, system)
    _set(obj, path, value)
    with pytest.raises(InputError) as error:
        parse_scene(obj, system)
    assert error.value.field == field


def test_error_prefix_and_non_object():
    with pytest.raises(InputError) as error:
        parse_scene([], CAR, where="problem.scene")
    assert error.value.field == "problem.scene"
    obj = copy.deepcopy(GOOD_2D)
    obj["obstacles"][1]["radius"] = -1
    with pytest.raises(InputError, match=r"problem\.scene\.obstacles\[1\]\.radius"):
        parse_scene(obj, CAR, where="problem.scene")


@pytest.mark.parametrize("dim, robot", [(2, {"type": "point"}), (2, BOX_ROBOT),
                                        (3, {"type": "point"}), (3, {"type": "sphere",
                                                                    "radius": 0.15})])
def test_closed_form_distances_agree_with_fcl(dim, robot):
    """The batched closed forms of trajectory checks against FCL, state by state."""
    rng = np.random.default_rng(dim * 10 + len(robot))
    system = CAR if dim == 2 else NEEDLE
    obstacles = []
    for _ in range(6):
        center = rng.uniform(-2, 2, dim).tolist()
        if rng.random() < 0.5:
            obstacles.append({"type": "circle" if dim == 2 else "sphere", "center": center,
                              "radius": float(rng.uniform(0.1, 0.6))})
        elif dim == 2:
            obstacles.append({"type": "box", "center": center,
                              "size": rng.uniform(0.1, 1.5, 2).tolist(),
                              "yaw": float(rng.uniform(-3, 3))})
        else:
            q = rng.normal(size=4)
            obstacles.append({"type": "box", "center": center,
                              "size": rng.uniform(0.1, 1.5, 3).tolist(),
                              "orientation": (q / np.linalg.norm(q)).tolist()})
    scene = parse_scene({"bounds": {"low": [-5] * dim, "high": [5] * dim}, "robot": robot,
                         "obstacles": obstacles}, system)
    if dim == 2:
        fibres = SE2(np.column_stack([rng.uniform(-2.5, 2.5, (300, 2)),
                                      rng.uniform(-3, 3, 300)]))
    else:
        fibres = SE3(Rotation.random(300, random_state=rng).as_matrix(),
                     rng.uniform(-2.5, 2.5, (300, 3)))
    distances = scene.distances(fibres)
    assert distances.shape == (300, 6) and scene.distances(fibres[0]).shape == (6,)
    closed = distances.min(axis=1)
    fcl_clearance = scene.clearance(fibres)
    hits = fcl_clearance < 0
    assert 5 < hits.sum() < 295  # both kinds of state are tested
    assert np.all(closed[hits] <= 1e-9)
    assert np.allclose(closed[~hits], fcl_clearance[~hits], atol=2e-6)
