"""Demos behind ``ompl-spc demo NAME``: each solves a seeded problem and saves a figure.

The figures follow the paper: the initial path dashed, the corrected path solid, the
stretched segments bold, the goal a dot.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .generate import random_trajectory, system_by_name
from .lie import SE2, SE3
from .spc import CorrectionResult, correct

SAMPLE_STEP = 0.02


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def path_points(trajectory, step=SAMPLE_STEP):
    """Positions along a trajectory and the piece index of each, for drawing."""
    _, fibre, _, piece = trajectory.sample(step)
    return trajectory.system.positions(fibre), piece


def draw_robot(ax, pose: SE2, size=(0.4, 0.2), **style):
    """The car as a rectangle (length along the heading) at an SE(2) pose."""
    length, width = size
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * [length / 2, width / 2]
    pts = pose.act(corners)
    ax.plot(pts[:, 0], pts[:, 1], **style)


def draw_correction(ax, initial, result: CorrectionResult, goal_position):
    """Initial path dashed, corrected path solid, stretched pieces bold, goal dot."""
    pts, _ = path_points(initial)
    ax.plot(*pts.T, "--", color="0.5", lw=1.2, label="initial path")
    out = result.trajectory
    pts, piece = path_points(out)
    ax.plot(*pts.T, "-", color="C0", lw=1.2, label="corrected path")
    bold = {i for i, _, _ in result.stretched}
    for i in sorted(bold):
        sel = np.nonzero(piece == i)[0]
        sel = np.concatenate([[max(sel[0] - 1, 0)], sel])
        ax.plot(*pts[sel].T, "-", color="C3", lw=3.5,
                label="stretched segments" if i == min(bold) else None)
    ax.plot(*np.asarray(goal_position)[:, None], "o", color="k", ms=7, label="goal")


def _free_problem(name, seed, offset):
    """A 12-piece path from the identity, its goal ``offset`` from its end, and the result."""
    rng = np.random.default_rng(seed)
    system = system_by_name(name, curvature=0.5)
    start = (system.group.identity(), np.array([1.0, 0.0]))
    trajectory = random_trajectory(system, rng, pieces=12, duration=(1.0, 1.0), start=start)
    goal = trajectory.final_fibre.compose(offset)
    return trajectory, goal, correct(trajectory, goal, 1e-3)


def car_correction(out: Path, seed=3):
    """Paper Fig. 7: a car path that misses the goal, corrected by stretching 3 segments."""
    trajectory, goal, result = _free_problem("car", seed, SE2(np.array([-0.6, 0.5, 0.25])))
    end = trajectory.final_fibre
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    draw_correction(ax, trajectory, result, goal.translation)
    draw_robot(ax, trajectory.start_fibre, color="k", lw=1.5)
    draw_robot(ax, result.trajectory.final_fibre, color="C0", lw=1.5)
    draw_robot(ax, end, color="0.5", lw=1.0, ls="--")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(_title("car", result))
    ax.legend(loc="best", fontsize=8)
    return _save(fig, out, result)


def needle_correction(out: Path, seed=5):
    """Paper Fig. 8: a needle path in 3-D corrected to reach the goal."""
    offset = SE3.exp(np.array([0.3, -0.4, 0.2, 0.15, -0.1, 0.2]))
    trajectory, goal, result = _free_problem("needle", seed, offset)
    plt = _pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    draw_correction(ax, trajectory, result, goal.translation)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(_title("needle", result))
    ax.legend(loc="best", fontsize=8)
    return _save(fig, out, result)


def draw_scene(ax, scene):
    """Obstacles of a 2-D scene (boxes and circles) and its bounds."""
    from matplotlib.patches import Circle, Polygon

    for obstacle in scene.obstacles:
        if obstacle["type"] == "circle":
            ax.add_patch(Circle(obstacle["center"], obstacle["radius"], color="0.6"))
        else:
            half = np.asarray(obstacle["size"]) / 2
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
            pose = SE2(np.array([*obstacle["center"], obstacle.get("yaw", 0.0)]))
            ax.add_patch(Polygon(pose.act(corners), color="0.6"))
    low, high = scene.bounds_low, scene.bounds_high
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])


def rrt_correct(out: Path, seed=2, time_limit=30.0):
    """Paper Fig. 10: the bouquet of all paths RRT-Correct generated (left) and the tree
    structure, each node joined to the node it was extended from (right)."""
    from ompl import util as ou

    from .generate import planning_problem
    from .planning import plan
    from .problem import load_problem

    ou.RNG.setSeed(seed)
    problem = load_problem(planning_problem(np.random.default_rng(seed)))
    result, planner = plan(problem, "rrt-correct", time_limit)
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.5))
    ends = np.array([planner.system.positions(t.final_fibre) for t in planner.nodes])
    solution = None
    if result["trajectory"] is not None:
        from .io import parse_trajectory

        solution = parse_trajectory(result["trajectory"])
    for ax, title in zip(axes, ("bouquet of generated paths", "tree structure")):
        draw_scene(ax, problem.scene)
        if title.startswith("bouquet"):
            for path in planner.nodes[1:]:
                pts, _ = path_points(path, 0.05)
                ax.plot(*pts.T, "-", color="C0", lw=0.6, alpha=0.5)
        else:
            for child, parent in enumerate(planner.parents):
                if parent >= 0:
                    ax.plot(*ends[[parent, child]].T, "-", color="C0", lw=0.8)
            ax.plot(*ends.T, ".", color="C0", ms=4)
        if solution is not None:
            pts, _ = path_points(solution, 0.05)
            ax.plot(*pts.T, "-", color="C3", lw=2.2, label="accepted path")
        ax.plot(*problem.start[0].translation, "s", color="k", ms=8, label="start")
        ax.plot(*problem.goal[0].translation, "o", color="k", ms=8, label="goal")
        ax.set_aspect("equal")
        ax.set_title(title)
    axes[0].legend(loc="upper left", fontsize=8)
    status = "exact" if result["exact"] else "approximate"
    fig.suptitle(f"RRT-Correct: {status} solution, goal error {result['goal_error']:.1e}, "
                 f"{len(planner.nodes)} nodes, {result['time_s']:.1f} s")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    message = f"{status} solution, goal error {result['goal_error']:.2e}"
    return _DemoOutcome(result["exact"], message)


@dataclass
class _DemoOutcome:
    success: bool
    message: str


def _obstacle_demo(system_name, seed, out, draw, offset):
    from .generate import obstacle_problem
    from .scene import Scene

    rng = np.random.default_rng(seed)
    system = system_by_name(system_name, curvature=0.5)
    v, u, goal, scene_json = obstacle_problem(system, rng, offset=offset)
    scene = Scene.from_json(scene_json, system)
    result = correct(v, goal, 1e-3, scene=scene, original=u)
    plt = _pyplot()
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d") if system_name == "needle" else fig.add_subplot()
    draw(ax, scene)
    for traj, style, label in ((u, "--", "original plan"), (v, ":", "projected path")):
        pts, _ = path_points(traj)
        ax.plot(*pts.T, style, color="0.45", lw=1.3, label=label)
    if result.success:
        pts, _ = path_points(result.trajectory)
        ax.plot(*pts.T, "-", color="C0", lw=1.8, label="corrected path")
    ax.plot(*np.reshape(system.positions(goal), (-1, 1)), "o", color="k", ms=7, label="goal")
    ax.set_title(_title(system_name, result))
    ax.legend(loc="best", fontsize=8)
    return _save(fig, out, result)


def _draw_circles(ax, scene):
    draw_scene(ax, scene)
    ax.set_aspect("equal")


def _draw_spheres(ax, scene):
    for obstacle in scene.obstacles:
        if obstacle["type"] == "sphere":
            u, w = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
            c, r = obstacle["center"], obstacle["radius"]
            ax.plot_surface(c[0] + r * np.cos(u) * np.sin(w), c[1] + r * np.sin(u) * np.sin(w),
                            c[2] + r * np.cos(w), color="0.6", alpha=0.6, linewidth=0)


def car_obstacles(out: Path, seed=4):
    """A car off its plan whose projected path hits an obstacle (Fig. 1 right): the
    correction uses the free space and still reaches the goal exactly."""
    return _obstacle_demo("car", seed, out, _draw_circles, offset=0.8)


def needle_obstacles(out: Path, seed=2):
    """Paper Fig. 9: a needle with an offset start; the projected path collides and misses
    the goal, the corrected path avoids the obstacle and reaches it."""
    return _obstacle_demo("needle", seed, out, _draw_spheres, offset=0.4)


def _title(name, result):
    status = "reached" if result.success else "FAILED"
    stretched = f", {len(result.stretched)} segments stretched" if result.stretched else ""
    return (f"{name}: {status}, error {result.position_error:.1e} m / "
            f"{result.orientation_error:.1e} rad, {1e3 * result.time_s:.1f} ms{stretched}")


def _save(fig, out, result):
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    return result


DEMOS = {
    "car-correction": car_correction,
    "needle-correction": needle_correction,
    "rrt-correct": rrt_correct,
    "car-obstacles": car_obstacles,
    "needle-obstacles": needle_obstacles,
}
