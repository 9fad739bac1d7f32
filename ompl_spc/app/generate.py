"""Seeded random problems for tests, benchmarks and demos.

A correction problem is made the way a user meets one: take a plan, perturb it by
stretching some of its pieces, and ask to reach where the perturbed plan ends.  So every
generated goal is reachable by stretching pieces of the given trajectory.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.registry import make_system
from ..core.system import SymmetricSystem as System
from ..core.trajectory import Trajectory


def random_start(system: System, rng, speed=1.0):
    """A random orientation at the origin, the base at rest but for its first variable at
    ``speed`` (within the limits)."""
    base = system.limits.rest()
    low, high = system.limits.base_bounds()
    base[0] = np.clip(speed, low[0], high[0])
    return system.group.random_orientation(rng), base


def random_trajectory(system: System, rng, pieces=20, duration=(0.5, 0.5), control_scale=0.5,
                      start=None) -> Trajectory:
    """Random controls within limits whose base state stays within limits."""
    fibre, base = random_start(system, rng) if start is None else start
    low_u, high_u = system.limits.control_bounds()
    low_z, high_z = system.limits.base_bounds()
    margin = 0.05 * (high_z - low_z)
    controls, durations = [], []
    z = base.copy()
    for _ in range(pieces):
        d = rng.uniform(*duration)
        for _ in range(50):
            u = rng.uniform(control_scale * low_u, control_scale * high_u)
            nz = z + u * d
            if np.all(nz >= low_z + margin) and np.all(nz <= high_z - margin):
                break
        else:
            u = np.zeros(system.m)
            nz = z
        controls.append(u)
        durations.append(d)
        z = nz
    return Trajectory.create(system, fibre, base, np.array(controls), np.array(durations))


class Perturbation(NamedTuple):
    """A goal made by stretching pieces: the end pose, which pieces and by what factors."""

    goal: object  # a fibre element
    indices: np.ndarray
    factors: np.ndarray


def perturbed_goal(trajectory: Trajectory, rng, count=3, factors=(0.7, 1.4)) -> Perturbation:
    """Final fibre pose after stretching ``count`` random pieces (within control limits)."""
    count = min(count, trajectory.n_pieces)
    indices = rng.choice(trajectory.n_pieces, size=count, replace=False)
    low, high = (bound[indices] for bound in trajectory.stretch_bounds())
    low = np.maximum(low, factors[0])
    c = rng.uniform(low, np.maximum(low, np.minimum(high, factors[1])))
    return Perturbation(trajectory.stretched(indices, c).final_fibre, indices, c)


# Built-in parameters that seeded problems vary: per system, parameter -> (low, high) drawn
# from with an rng, and the value without one.
VARIED_PARAMETERS = {"needle": {"curvature": ((0.2, 1.0), 0.5)}}


def system_by_name(name, rng=None, curvature=None):
    """A built-in system, its ``VARIED_PARAMETERS`` drawn from ``rng`` (their default
    without one) unless given (``curvature``: the needle's; systems without it ignore it)."""
    given = {"curvature": curvature}
    params = {}
    for key, (bounds, default) in VARIED_PARAMETERS.get(name, {}).items():
        value = given.get(key)
        params[key] = value if value is not None else default if rng is None else \
            float(rng.uniform(*bounds))
    return make_system(name, **params)


def planning_problem(rng, boxes=10, half_width=10.0, corner=7.0, system="car") -> dict:
    """A Fig. 10-like problem for the car (or segway): start at rest in the centre, goal at
    rest near a corner, ``boxes`` random boxes kept clear of both (JSON for
    ``load_problem``)."""
    sign = rng.choice([-1.0, 1.0], size=2)
    goal = sign * corner
    obstacles = []
    while len(obstacles) < boxes:
        center = rng.uniform(-half_width + 1, half_width - 1, 2)
        if min(np.linalg.norm(center), np.linalg.norm(center - goal)) < 2.5:
            continue
        obstacles.append({"type": "box", "center": center.tolist(),
                          "size": rng.uniform(0.5, 2.0, 2).tolist(),
                          "yaw": float(rng.uniform(-np.pi, np.pi))})
    return _planar_problem(system, half_width, obstacles, [0.0, 0.0],
                           float(rng.uniform(-np.pi, np.pi)), goal,
                           float(rng.uniform(-np.pi, np.pi)))


def _gap_wall(x, centre, gap, half_width, thickness) -> list[dict]:
    """A wall across the plane at ``x`` but for a ``gap`` m opening centred at ``centre``:
    its two boxes, below and above the opening."""
    lower = centre - gap / 2 + half_width
    upper = half_width - centre - gap / 2
    return [{"type": "box", "center": [x, -half_width + lower / 2], "size": [thickness, lower],
             "yaw": 0.0},
            {"type": "box", "center": [x, half_width - upper / 2], "size": [thickness, upper],
             "yaw": 0.0}]


def wall_problem(rng, gap=1.0, half_width=10.0, thickness=0.4) -> dict:
    """A car problem across a wall that spans the plane but for one ``gap`` m wide opening;
    start and goal at rest 6 m either side of it."""
    opening = float(rng.uniform(-half_width + 3, half_width - 3))
    obstacles = _gap_wall(0.0, opening, gap, half_width, thickness)
    start = [-6.0, float(rng.uniform(-half_width + 2, half_width - 2))]
    goal = [6.0, float(rng.uniform(-half_width + 2, half_width - 2))]
    return _planar_problem("car", half_width, obstacles, start,
                           float(rng.uniform(-np.pi, np.pi)), goal,
                           float(rng.uniform(-np.pi, np.pi)))


def passage_problem(rng, walls=1, half_width=10.0, thickness=0.4, clutter=6) -> dict:
    """A car problem through narrow passages (the ``passages`` suite): ``walls`` 0.4-m
    walls span the plane but for one gap each, ``clutter`` boxes (0.5-1.5 m, random yaw)
    lie 2.5 m or more from every wall, 3 m from every gap and 2.5 m from start and goal,
    which are at rest on the two far sides with random headings.

    One wall: at x in [-1, 1] with a 1-m gap centred in the middle half of its length;
    start and goal at |x| = 7 m.  Two walls: at x = -3 and 3 m (within 0.3 m), 1.2-m gaps
    at least 2 m apart in height; start at x = -7.5 m, goal at 7.5 m.  Start and goal y
    in [-6, 6] m.
    """
    if walls == 1:
        xs, gap, far = [float(rng.uniform(-1.0, 1.0))], 1.0, 7.0
    elif walls == 2:
        xs, gap, far = [float(-3.0 + rng.uniform(-0.3, 0.3)),
                        float(3.0 + rng.uniform(-0.3, 0.3))], 1.2, 7.5
    else:
        raise ValueError(f"walls must be 1 or 2, got {walls!r}")
    while True:  # gap centres in the middle half of the walls, apart in height
        gaps = rng.uniform(-half_width / 2, half_width / 2, len(xs))
        if len(gaps) == 1 or abs(gaps[1] - gaps[0]) >= 2.0:
            break
    side = float(rng.choice([-1.0, 1.0])) if walls == 1 else -1.0
    start = np.array([side * far, rng.uniform(-6.0, 6.0)])
    goal = np.array([-side * far, rng.uniform(-6.0, 6.0)])
    obstacles = []
    for x, y in zip(xs, gaps):
        obstacles += _gap_wall(x, y, gap, half_width, thickness)
    boxes = []
    while len(boxes) < clutter:
        center = rng.uniform(-half_width + 1, half_width - 1, 2)
        size = rng.uniform(0.5, 1.5, 2)
        if (min(abs(center[0] - x) for x in xs) < 2.5
                or min(np.hypot(center[0] - x, center[1] - y) for x, y in zip(xs, gaps)) < 3.0
                or min(np.linalg.norm(center - start), np.linalg.norm(center - goal)) < 2.5):
            continue
        boxes.append({"type": "box", "center": center.tolist(), "size": size.tolist(),
                      "yaw": float(rng.uniform(-np.pi, np.pi))})
    return _planar_problem("car", half_width, obstacles + boxes, start,
                           float(rng.uniform(-np.pi, np.pi)), goal,
                           float(rng.uniform(-np.pi, np.pi)))


def _planar_problem(system, half_width, obstacles, start, start_theta, goal, goal_theta):
    rest = {"v": 0.0, "omega": 0.0}
    return {"system": system, "params": {},
            "scene": {"bounds": {"low": [-half_width] * 2, "high": [half_width] * 2},
                      "robot": {"type": "box", "size": [0.4, 0.2]}, "obstacles": obstacles},
            "start": {"x": float(start[0]), "y": float(start[1]), "theta": start_theta, **rest},
            "goal": {"x": float(goal[0]), "y": float(goal[1]), "theta": goal_theta, **rest},
            "tolerance": 0.01}


def needle_problem(rng, spheres=8, size=8.0, curvature=1.0, point_goal=False,
                   radii=(0.3, 0.8)) -> dict:
    """A needle among spheres (``sphere_problem``)."""
    return sphere_problem(rng, "needle", {"curvature": curvature}, spheres, size, point_goal,
                          radii)


def sphere_problem(rng, system="needle", params=None, spheres=8, size=8.0, point_goal=False,
                   radii=(0.3, 0.8)) -> dict:
    """A system with a 3-D position (SE3, R3) in a ``size`` m cube: start at the centre
    (``random_start``'s base), goal 2.5-3.5 m towards a corner (a full pose, or a point
    goal), ``spheres`` spherical obstacles clear of both by 0.5 m.  The goal leaves the
    base free."""
    from ..core.registry import system_from
    from ..formats import state_json

    params = {} if params is None else params
    made = system_from(system, params)
    half = size / 2
    direction = rng.choice([-1.0, 1.0], 3) * rng.uniform(0.6, 1.0, 3)
    goal = direction / np.linalg.norm(direction) * rng.uniform(2.5, 3.5)
    obstacles = []
    while len(obstacles) < spheres:
        center = rng.uniform(-half + 0.5, half - 0.5, 3)
        radius = float(rng.uniform(*radii))
        if min(np.linalg.norm(center), np.linalg.norm(center - goal)) < radius + 0.5:
            continue
        obstacles.append({"type": "sphere", "center": center.tolist(), "radius": radius})
    start_q, goal_q = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
    goal_state = {"position": goal.tolist()}
    if not point_goal and made.group.rotation_dim:
        goal_state["orientation"] = goal_q.tolist()
    start_fibre = made.group.from_fields({"position": [0.0, 0.0, 0.0],
                                          "orientation": start_q})
    _, base = random_start(made, rng)
    return {"system": system, "params": params,
            "scene": {"bounds": {"low": [-half] * 3, "high": [half] * 3},
                      "robot": {"type": "point"}, "obstacles": obstacles},
            "start": state_json(made, start_fibre, base), "goal": goal_state,
            "tolerance": 0.01}


def obstacle_problem(system: System, rng, pieces=20, duration=0.5, offset=0.3, when=0.6):
    """A plan u to a goal, the robot off by ``offset`` at the start, and an obstacle that
    blocks the projected path v (u's controls from the robot's state) but not u.

    Returns (v, u, goal, scene JSON); the obstacle sits on v at ``when`` of its duration.
    Draws again (at most 50 times) while the obstacle would block u too.
    """
    from ..formats import parse_scene

    for _ in range(50):
        v, u, scene = _obstacle_draw(system, rng, pieces, duration, offset, when)
        if parse_scene(scene, system).trajectory_valid(u):
            return v, u, u.final_fibre, scene
    raise RuntimeError("no obstacle problem with a free original plan in 50 draws")


def _obstacle_draw(system, rng, pieces, duration, offset, when):
    u = random_trajectory(system, rng, pieces=pieces, duration=(duration, duration),
                          control_scale=0.4)
    group = system.group
    twist = np.zeros(group.dim)
    twist[group.linear] = rng.normal(size=group.position_dim) * offset / np.sqrt(
        group.position_dim)
    twist[group.angular] = rng.normal(size=group.rotation_dim) * 0.05 / np.sqrt(
        max(group.rotation_dim, 1))
    v = u.with_start(u.start_fibre.compose(group.exp(twist)))
    t = when * u.duration
    on_v = np.reshape(v.state_at(t)[0].translation, -1)
    on_u = np.reshape(u.state_at(t)[0].translation, -1)
    gap = np.linalg.norm(on_v - on_u)
    radius = 0.45 * gap
    obstacle = {"type": "circle" if group.position_dim == 2 else "sphere",
                "center": on_v.tolist(), "radius": radius}
    robot = {"type": "point"}
    positions = np.concatenate([u.sample(0.1).fibre.translation,
                                v.sample(0.1).fibre.translation])
    scene = {"bounds": {"low": (positions.min(0) - 3).tolist(),
                        "high": (positions.max(0) + 3).tolist()},
             "robot": robot, "obstacles": [obstacle]}
    return v, u, scene


def correction_record(trajectory: Trajectory, goal, tolerance=1e-3, scene=None,
                      original: Trajectory | None = None) -> dict:
    """A correction problem as JSON (goal: a fibre element; the base is the final one)."""
    from ..formats import state_json, trajectory_json

    record = {"trajectory": trajectory_json(trajectory),
              "goal": state_json(trajectory.system, goal, trajectory.final_base),
              "tolerance": tolerance}
    if scene is not None:
        record["scene"] = scene
    if original is not None:
        record["original"] = trajectory_json(original)
    return record


def free_correction(name, rng, pieces=12, count=3, factors=(0.6, 1.6)) -> dict:
    """A correction problem whose goal ``count`` stretched pieces reach."""
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=pieces, duration=(0.5, 1.0))
    goal, _, _ = perturbed_goal(trajectory, rng, count=count, factors=factors)
    return correction_record(trajectory, goal)


def obstacle_correction(name, rng, offset=0.3) -> dict:
    """A correction problem with an obstacle on the projected path (``obstacle_problem``)."""
    system = system_by_name(name, rng)
    v, u, goal, scene = obstacle_problem(system, rng, offset=offset)
    return correction_record(v, goal, scene=scene, original=u)


def tracking_problem(rng, system="segway", pieces=20, duration=0.5, obstacles=(3, 6),
                     gap=(0.4, 1.0)) -> dict:
    """A tracking problem like the paper's Segway runs: a random plan of ``pieces`` pieces
    from rest-speed 1 m/s, small obstacles (circles, boxes) ``gap`` m beside it but clear of
    it, the plan's end as the goal (JSON for ``load_problem``)."""
    from ..formats import parse_scene, state_json, trajectory_json

    made = system_by_name(system, rng)
    planar_body = made.position_dim == 2 and made.group.rotation_dim
    robot = {"type": "box", "size": [0.4, 0.2]} if planar_body else {"type": "point"}
    start = random_start(made, rng)
    plan = random_trajectory(made, rng, pieces=pieces, duration=(duration, duration),
                             control_scale=0.5, start=start)
    points = np.real(plan.sample(0.05).fibre.translation)
    dim = points.shape[1]
    bounds = {"low": (points.min(0) - 5).tolist(), "high": (points.max(0) + 5).tolist()}
    shapes = []
    for _ in range(200):
        if len(shapes) >= rng.integers(*obstacles):
            break
        i = rng.integers(int(0.2 * len(points)), int(0.9 * len(points)))
        side = rng.normal(size=dim)
        side /= np.linalg.norm(side)
        center = points[i] + side * rng.uniform(*gap)
        if dim == 3:
            shape = {"type": "sphere", "center": center.tolist(),
                     "radius": float(rng.uniform(0.1, 0.3))}
        elif rng.random() < 0.5:
            shape = {"type": "circle", "center": center.tolist(),
                     "radius": float(rng.uniform(0.1, 0.15))}
        else:
            shape = {"type": "box", "center": center.tolist(),
                     "size": rng.uniform(0.2, 0.8, 2).tolist(),
                     "yaw": float(rng.uniform(-np.pi, np.pi))}
        scene = {"bounds": bounds, "robot": robot, "obstacles": shapes + [shape]}
        if parse_scene(scene, made).trajectory_valid(plan):
            shapes.append(shape)
    goal = state_json(made, plan.final_fibre, plan.final_base)
    return {"system": system, "params": trajectory_json(plan)["params"],
            "scene": {"bounds": bounds, "robot": robot, "obstacles": shapes},
            "start": state_json(made, *start), "goal": goal, "tolerance": 0.05,
            "plan": trajectory_json(plan)}
