"""Figures of paths, corrections, scenes and planner trees (matplotlib), for the demos.

One style throughout, after the paper: the original plan dashed grey, the projected path
dotted, the corrected path solid blue over a light red band on its stretched segments,
obstacles grey, the scene bounds a thin dark frame, the start a square and the goal a star.
Planar figures are sized to their content with equal axes; 3-D figures get equal scales on
every axis.  A scene figure spans the bounds and every obstacle (none clipped).  Titles are
short; the numbers go in the legend, one short line each.

    from ompl_spc.app import figures
    fig, ax = figures.scene_axes(points, scene)
    figures.draw_path(ax, trajectory, "corrected")
    figures.finish(ax, "title", ["error 1e-9 m"])
    figures.save(fig, "figure.png")
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..core.lie import SE2
from .files import atomic_path

SAMPLE_STEP = 0.02  # s between drawn states
STYLES = {
    "original": dict(ls="--", color="0.45", lw=1.3, label="original plan"),
    "projected": dict(ls=":", color="0.3", lw=1.5, label="projected path"),
    "initial": dict(ls="--", color="0.45", lw=1.3, label="initial path"),
    "corrected": dict(ls="-", color="C0", lw=1.8, label="corrected path", zorder=4),
    "executed": dict(ls="-", color="C2", lw=2.0, label="executed path", zorder=5),
    "solution": dict(ls="-", color="C3", lw=2.4, label="solution", zorder=5),
    "tree": dict(ls="-", color="C0", lw=0.6, alpha=0.45, label="tree (paths of all nodes)"),
    "first": dict(ls="--", color="0.4", lw=1.4, label="first exact path", zorder=4),
    "simplified": dict(ls="-", color="C3", lw=2.4, label="simplified path", zorder=5),
}
STRETCHED = dict(color="C3", lw=7.0, alpha=0.4, solid_capstyle="butt", zorder=3,
                 label="stretched segments")
OBSTACLE = dict(color="0.65", zorder=1)
BOUNDS = dict(ls="-", color="0.2", lw=0.8, label="scene bounds")
EMPTY = dict(color="0.35", ha="center", va="center")
BOUNDS_ZOOM = 1.6  # scene bounds shrinking a figure's content more than this stay out of view


def pyplot():
    import matplotlib

    matplotlib.use("Agg")  # demos save files; no screen is needed
    import matplotlib.pyplot as plt

    return plt


def supported_formats() -> set[str]:
    plt = pyplot()
    figure = plt.figure()
    formats = set(figure.canvas.get_supported_filetypes())
    plt.close(figure)
    return formats


def check_format(path, option="-o/--output"):
    """Refuse a figure file whose suffix matplotlib cannot write, naming the formats."""
    suffix = Path(path).suffix.lstrip(".").lower()
    formats = supported_formats()
    if suffix not in formats:
        given = f"{suffix!r}" if suffix else "a file without a suffix"
        raise InputError(option, f"cannot write a figure as {given}; use one of "
                         f"{', '.join(sorted(formats))}")


def positions(trajectory, step=SAMPLE_STEP):
    """Positions along a trajectory (N, dim) and the piece index of each sample."""
    samples = trajectory.sample(step)
    return np.real(np.asarray(samples.fibre.translation)), samples.piece


# --- axes ---------------------------------------------------------------------------------
def padded_extent(points, dim, margin):
    """Lowest and highest corner of ``points``, widened by ``margin`` of the largest span."""
    points = np.asarray(points, dtype=float).reshape(-1, dim)
    low, high = points.min(0), points.max(0)
    pad = margin * max(float(np.max(high - low)), 1e-6)
    return low - pad, high + pad


def planar_aspect(points, margin=0.08, max_aspect=2.5):
    low, high = padded_extent(points, 2, margin)
    return float(np.clip((high[1] - low[1]) / (high[0] - low[0]), 1 / max_aspect, max_aspect))


def fit_planar(ax, points, margin=0.08, max_aspect=2.5):
    """Equal axes over the extent of ``points``, the short side widened so that the height
    over the width stays within ``max_aspect`` (as ``planar_aspect`` sizes a figure)."""
    low, high = padded_extent(points, 2, margin)
    aspect = planar_aspect(points, margin, max_aspect)
    center, half = (low + high) / 2, (high - low) / 2
    if half[1] / half[0] < aspect:  # widen the short side to keep the axes equal
        half[1] = half[0] * aspect
    else:
        half[0] = half[1] / aspect
    ax.set_xlim(center[0] - half[0], center[0] + half[0])
    ax.set_ylim(center[1] - half[1], center[1] + half[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def fit_spatial(ax, points, margin=0.05, ticks=5):
    """Equal scales on every axis over the extent of ``points``; each axis gets ticks in
    proportion to its length, so the labels of a short axis do not run together."""
    from matplotlib.ticker import MaxNLocator

    low, high = padded_extent(points, 3, margin)
    span = high - low
    for axis, set_lim, lo, hi, length in zip((ax.xaxis, ax.yaxis, ax.zaxis),
                                             (ax.set_xlim, ax.set_ylim, ax.set_zlim),
                                             low, high, span / span.max()):
        set_lim(lo, hi)
        axis.set_major_locator(MaxNLocator(nbins=max(1, int(ticks * length)), steps=[1, 2, 5, 10]))
    ax.set_box_aspect(span)
    ax.tick_params(labelsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def planar_axes(points, width=7.5, margin=0.08, max_aspect=2.5):
    """A figure sized to the extent of ``points`` (equal axes, no empty bands)."""
    plt = pyplot()
    aspect = planar_aspect(points, margin, max_aspect)
    fig, ax = plt.subplots(figsize=(width, width * aspect * 0.92 + 0.6))
    fit_planar(ax, points, margin, max_aspect)
    return fig, ax


def spatial_axes(points, size=7.5, margin=0.05):
    """A 3-D figure with equal scales on every axis over the extent of ``points``."""
    plt = pyplot()
    fig = plt.figure(figsize=(size * 1.3, size * 0.9))  # the legend goes beside the axes
    ax = fig.add_subplot(projection="3d")
    fit_spatial(ax, points, margin)
    return fig, ax


def scene_extent(scene):
    """Points spanning the scene's bounds and every obstacle."""
    return np.vstack([scene.bounds_low, scene.bounds_high, scene_points(scene)])


def scene_axes(points, scene=None, **size):
    """A figure over ``points`` and, with a scene, over every obstacle (none clipped) and
    the scene bounds, all drawn.  Bounds that would shrink the rest more than
    ``BOUNDS_ZOOM`` times stay out of the view, and the legend says so."""
    dim = np.shape(points)[-1]
    points = np.asarray(points, dtype=float).reshape(-1, dim)
    bounds_shown = True
    if scene is not None:
        points = np.vstack([points, scene_points(scene)])
        with_bounds = np.vstack([points, scene.bounds_low, scene.bounds_high])
        bounds_shown = _span(with_bounds) <= BOUNDS_ZOOM * _span(points)
        if bounds_shown:
            points = with_bounds
    fig, ax = planar_axes(points, **size) if dim == 2 else spatial_axes(points, **size)
    if scene is not None:
        draw_scene(ax, scene, bounds=bounds_shown)
        if not bounds_shown:
            ax.plot(*np.empty((dim, 0)), **{**BOUNDS, "label": "scene bounds: beyond the view"})
    return fig, ax


def _span(points) -> float:
    return float(np.ptp(points, axis=0).max())


def is_spatial(ax) -> bool:
    return hasattr(ax, "get_zlim")


# --- elements -------------------------------------------------------------------------------
def draw_path(ax, trajectory, kind="corrected", step=SAMPLE_STEP, **style):
    points, _ = positions(trajectory, step)
    return ax.plot(*points.T, **{**STYLES[kind], **style})


def draw_stretched(ax, trajectory, stretched, step=SAMPLE_STEP):
    """The stretched pieces of ``trajectory`` (``CorrectionResult.stretched``), bold."""
    points, piece = positions(trajectory, step)
    label = STRETCHED["label"]
    for item in stretched:
        rows = np.nonzero(piece == item.piece)[0]
        if rows.size == 0:
            continue
        rows = np.concatenate([[max(rows[0] - 1, 0)], rows])
        ax.plot(*points[rows].T, **{**STRETCHED, "label": label})
        label = None


def draw_bounds(ax, low, high, **style):
    """A box's edges: the scene bounds (a rectangle in 2-D, 12 edges in 3-D)."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    style = {**BOUNDS, **style}
    if len(low) == 2:
        ax.plot([low[0], high[0], high[0], low[0], low[0]],
                [low[1], low[1], high[1], high[1], low[1]], **style)
        return
    corners = np.array([[(low, high)[(k >> axis) & 1][axis] for axis in range(3)]
                        for k in range(8)])
    for a in range(8):
        for axis in range(3):
            b = a | (1 << axis)
            if b != a:
                ax.plot(*corners[[a, b]].T, **style)
                style["label"] = None


def draw_scene(ax, scene, bounds=True):
    """Obstacles (2-D boxes and circles, 3-D spheres and boxes, meshes: in 2-D their
    triangles seen from above, filled), one legend entry, and the scene bounds."""
    from matplotlib.patches import Circle, Polygon

    label = "obstacles"
    if scene.dim == 2:
        for obstacle in scene.obstacles:
            if obstacle.is_mesh:
                _draw_footprint(ax, obstacle, label)
                label = None
                continue
            if obstacle.type == "circle":
                patch = Circle(obstacle.center, obstacle.radius, **OBSTACLE, label=label)
            else:
                corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * obstacle.size / 2
                pose = SE2(np.array([*obstacle.center, obstacle.yaw]))
                patch = Polygon(pose.act(corners), **OBSTACLE, label=label)
            ax.add_patch(patch)
            label = None
        if bounds:
            draw_bounds(ax, scene.bounds_low, scene.bounds_high)
        return
    u, w = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    for obstacle in scene.obstacles:
        if obstacle.is_mesh:
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection

            corners = obstacle.mesh.placed(obstacle.rotation(3), obstacle.center)
            ax.add_collection3d(Poly3DCollection(corners[obstacle.mesh.faces], color="0.6",
                                                 alpha=0.3, linewidth=0))
            continue
        c = obstacle.center
        r = obstacle.radius if obstacle.type == "sphere" else float(np.max(obstacle.size)) / 2
        ax.plot_surface(c[0] + r * np.cos(u) * np.sin(w), c[1] + r * np.sin(u) * np.sin(w),
                        c[2] + r * np.cos(w), color="0.6", alpha=0.3, linewidth=0)
    if scene.obstacles:  # surfaces make poor legend entries: a proxy marker
        ax.plot([], [], [], "o", color="0.6", ms=9, label=label)
    if bounds:
        draw_bounds(ax, scene.bounds_low, scene.bounds_high)


def _draw_footprint(ax, obstacle, label):
    """A mesh obstacle of a planar scene: its triangles seen from above, filled (one
    collection: fast for thousands of triangles)."""
    from matplotlib.collections import PolyCollection

    from ..core.geometry.meshes import footprint

    triangles = footprint(obstacle.mesh, obstacle.rotation(3), obstacle.center)
    ax.add_collection(PolyCollection(triangles, facecolors=OBSTACLE["color"],
                                     edgecolors=OBSTACLE["color"], linewidths=0.3,
                                     zorder=OBSTACLE["zorder"], label=label))


def scene_points(scene):
    """Points that bound the obstacles, for sizing axes."""
    out = []
    for o in scene.obstacles:
        if o.is_mesh:
            placed = o.mesh.placed(o.rotation(3), o.center)[:, :scene.dim]
            out += [placed.min(axis=0), placed.max(axis=0)]
            continue
        reach = o.radius if o.radius is not None else float(np.linalg.norm(o.size)) / 2
        out += [o.center - reach, o.center + reach]
    return np.array(out).reshape(-1, scene.dim)


def draw_robot(ax, pose, size=(0.4, 0.2), **style):
    """A planar robot as a rectangle (length along the heading) at an SE(2) pose."""
    length, width = size
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * [length / 2, width / 2]
    ax.plot(*pose.act(corners).T, **style)


def _field(shape, name, default=None):
    """A field of a robot shape, given as a ``Shape`` or as its JSON object."""
    value = shape.get(name, default) if isinstance(shape, dict) else getattr(shape, name,
                                                                               default)
    return default if value is None else value


def part_poses(system, fibre, base):
    """SE(2) poses of a planar robot's rigid parts at one state: the fibre pose, then one
    per frame of ``system.frames`` (SPEC section 6), placed by the base."""
    poses = [fibre]
    if system.frames is not None:
        for frame in np.atleast_2d(np.real(system.part_frames(np.asarray(base, float)))):
            poses.append(fibre.compose(SE2(np.asarray(frame, float))))
    return poses


def draw_parts(ax, system, fibre, base, shapes, **style):
    """A planar robot of several parts at one state: shape i (a box, circle or point, with
    its optional ``offset`` [x, y, theta] in its frame) at part i's pose; a single shape is
    the first part's.  Returns the drawn lines."""
    from matplotlib.patches import Circle

    shapes = list(shapes) if isinstance(shapes, (list, tuple)) else [shapes]
    lines = []
    for pose, shape in zip(part_poses(system, fibre, base), shapes):
        offset = np.asarray(_field(shape, "offset", (0.0, 0.0, 0.0)), float)
        placed = pose.compose(SE2(offset))
        kind = _field(shape, "type", "point")
        if kind == "box":
            length, width = np.asarray(_field(shape, "size"), float)[:2]
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) \
                * [length / 2, width / 2]
            lines += ax.plot(*np.real(placed.act(corners)).T, **style)
        elif kind == "circle":
            centre = np.real(np.ravel(placed.translation))
            patch = Circle(centre, float(_field(shape, "radius")), fill=False,
                           **{k: v for k, v in style.items() if k != "ls"})
            ax.add_patch(patch)
            lines.append(patch)
        else:
            lines += ax.plot(*np.real(np.ravel(placed.translation))[:, None], ".", **style)
        style = {**style, "label": None}
    return lines


def draw_robot_along(ax, trajectory, shapes, count=8, **style):
    """The robot (every part; ``draw_parts``) at ``count`` evenly spaced times along a
    planar SE(2) trajectory, the last drawn bolder."""
    times = np.linspace(0.0, trajectory.duration, max(count, 2))
    fibres, bases = trajectory.states_at(times)
    style = {"color": "C3", "lw": 0.9, **style}
    for i in range(len(times)):
        last = i == len(times) - 1
        draw_parts(ax, trajectory.system, fibres[i], bases[i], shapes,
                   **{**style, "lw": style["lw"] * (1.6 if last else 1.0),
                      "label": style.get("label") if i == 0 else None})


def draw_bodies(ax, trajectory, angle_index=0, half_length=0.2, count=12, **style):
    """A planar body whose attitude is a base variable (the planar quadrotor on R2: its
    pitch ``base[angle_index]``) as a bar of ``2 half_length`` across it, at ``count``
    evenly spaced times along the path."""
    times = np.linspace(0.0, trajectory.duration, max(count, 2))
    fibres, bases = trajectory.states_at(times)
    centres = np.real(np.asarray(fibres.translation)).reshape(len(times), -1)[:, :2]
    angle = np.asarray(bases, float)[:, angle_index]
    along = half_length * np.stack([np.cos(angle), np.sin(angle)], -1)
    style = {"color": "C3", "lw": 2.0, **style}
    for i, (centre, arm) in enumerate(zip(centres, along)):
        ax.plot(*np.stack([centre - arm, centre + arm]).T,
                **{**style, "label": style.get("label") if i == 0 else None})


def mark_start_goal(ax, start_position, goal_position):
    start, goal = np.ravel(start_position), np.ravel(goal_position)
    ax.plot(*start[:, None], "s", color="k", ms=8, label="start", zorder=6)
    ax.plot(*goal[:, None], "*", color="k", ms=14, label="goal", zorder=6)


def draw_tree(ax, nodes, step=0.05):
    """RRT-Correct's tree: every node's whole path from the root (the paper's bouquet)."""
    label = STYLES["tree"]["label"]
    for path in nodes:
        if path.n_pieces:
            draw_path(ax, path, "tree", step=step, label=label)
            label = None


def mark_empty(ax, text="n/a", x=None):
    """Say that a panel (``x`` None) or the place at data ``x`` of a panel has nothing to
    show; returns the text artist."""
    if x is not None:
        return ax.text(x, 0.5, text, transform=ax.get_xaxis_transform(), fontsize=9, **EMPTY)
    place = ax.text2D if is_spatial(ax) else ax.text
    return place(0.5, 0.5, text, transform=ax.transAxes, fontsize=13, **EMPTY)


def finish(ax, title, details=(), legend_loc=None):
    """A short title; ``details`` (the numbers, one short line each) head the legend, which
    sits off the data in 2-D and beside 3-D axes (inside, it would hide tick labels)."""
    ax.set_title(title, fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    place = {"loc": legend_loc or "best"}
    if is_spatial(ax) and legend_loc is None:
        place = {"loc": "upper left", "bbox_to_anchor": (1.0, 0.95)}
    ax.legend(unique.values(), unique.keys(), fontsize=8, **place,
              title="\n".join(details) or None, title_fontsize=8, alignment="left")


def save(fig, path, dpi=120):
    """Save atomically (a temporary file beside ``path``, then renamed)."""
    path = Path(path)
    check_format(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    with atomic_path(path) as temporary:
        fig.savefig(temporary, dpi=dpi, format=path.suffix.lstrip(".").lower())
    pyplot().close(fig)
    return str(path)


# --- whole figures --------------------------------------------------------------------------
def summary(result) -> str:
    """One line on a ``CorrectionResult``."""
    if not result.success:
        return f"FAILED ({result.message}) after {1e3 * result.time_s:.1f} ms"
    orientation = ("" if result.errors.orientation is None
                   else f" / {result.errors.orientation:.1e} rad")
    return (f"reached, error {result.errors.position:.1e} m{orientation}, "
            f"{len(result.stretched)} segments stretched, {1e3 * result.time_s:.1f} ms "
            f"({result.stage} stage)")


def correction_details(result) -> list[str]:
    """The numbers of a ``CorrectionResult``, one short line each, for a figure's legend."""
    if not result.success:
        return [f"failed: {result.message}", f"after {1e3 * result.time_s:.1f} ms"]
    lines = [f"position error {result.errors.position:.1e} m"]
    if result.errors.orientation is not None:
        lines.append(f"orientation error {result.errors.orientation:.1e} rad")
    return lines + [f"{len(result.stretched)} segments stretched",
                    f"{1e3 * result.time_s:.1f} ms ({result.stage} stage)"]


def correction_figure(problem, result, name=None):
    """A correction problem and its result: the scene, the original plan and the projected
    path (or the initial path), the corrected path over its stretched segments, start and
    goal."""
    trajectory = problem.trajectory
    original = problem.original
    paths = [trajectory] + ([original] if original is not None else [])
    if result.success:
        paths.append(result.trajectory)
    planar = trajectory.group.position_dim == 2
    fig, ax = scene_axes(np.concatenate([positions(p)[0] for p in paths]), problem.scene)
    if original is not None:
        draw_path(ax, original, "original")
        draw_path(ax, trajectory, "projected")
    else:
        draw_path(ax, trajectory, "initial")
    if result.success:
        draw_stretched(ax, result.trajectory, result.stretched)
        draw_path(ax, result.trajectory, "corrected")
    mark_start_goal(ax, trajectory.start_fibre.translation, problem.goal.position)
    if planar and trajectory.group.rotation_dim:
        draw_robot(ax, trajectory.start_fibre, color="k", lw=1.2)
        if result.success:
            draw_robot(ax, result.trajectory.final_fibre, color="C0", lw=1.2)
    verdict = "path corrected to its goal" if result.success else "correction failed"
    finish(ax, f"{name or trajectory.system.name}: {verdict}", correction_details(result))
    return fig


def problem_extent(problem):
    """Points spanning a planning problem's sampling bounds, scene and every obstacle."""
    low, high = problem.sampling_bounds
    points = [np.asarray(low, dtype=float), np.asarray(high, dtype=float)]
    if problem.scene is not None:
        points.append(scene_extent(problem.scene))
    return np.vstack(points)


def tree_figure(problem, nodes, parents, solution=None, title="", details=(),
                simplified=None):
    """RRT-Correct's search (paper Fig. 10): left, every node's whole path from the root
    (the bouquet); right, the tree, each node's end joined to the node it was extended
    from.  In 3-D one view of the bouquet and the tree's nodes.  ``details`` (short lines)
    head the legend, below the panels in 2-D (inside, it would hide the tree).  With
    ``simplified`` the solution is drawn as the first exact path, dashed, and the
    simplified one over it."""
    if problem.system.position_dim != 2:
        return _spatial_tree_figure(problem, nodes, solution, title, details, simplified)
    plt = pyplot()
    scene = problem.scene
    fig, axes = plt.subplots(1, 2, figsize=(13, 7.2), layout="constrained")
    ends = np.array([np.real(np.ravel(t.final_fibre.translation)) for t in nodes])
    extent = problem_extent(problem)
    for ax, panel in zip(axes, ("bouquet", "tree")):
        if scene is not None:
            draw_scene(ax, scene)
        else:
            draw_bounds(ax, *problem.sampling_bounds, label="sampling bounds")
        if panel == "bouquet":
            draw_tree(ax, nodes)
        else:
            label = "tree edges"
            for child, parent in enumerate(parents):
                if parent >= 0:
                    ax.plot(*ends[[parent, child]].T, "-", color="C0", lw=0.8, label=label)
                    label = None
            ax.plot(*ends.T, ".", color="C0", ms=4, label=f"nodes ({len(nodes)})")
        _draw_solutions(ax, solution, simplified)
        mark_start_goal(ax, problem.start[0].translation, problem.goal.position)
        fit_planar(ax, extent, margin=0.02)
        ax.set_title("paths of all nodes (bouquet)" if panel == "bouquet" else "tree structure",
                     fontsize=10)
    figure_legend(fig, details)
    fig.suptitle(title)
    return fig


def figure_legend(fig, details=(), columns=5):
    """One legend for all panels of ``fig`` (each label once), below them; ``details``
    (short lines) joined as its title.  Needs a figure with ``layout="constrained"``."""
    unique = {}
    for ax in fig.axes:
        handles, labels = ax.get_legend_handles_labels()
        unique.update(zip(labels, handles))
    fig.get_layout_engine().set(h_pad=0.1)  # the default pad lets it touch the x labels
    return fig.legend(unique.values(), unique.keys(), loc="outside lower center", fontsize=9,
                      ncol=min(len(unique), columns), title="; ".join(details) or None,
                      title_fontsize=9)


def _draw_solutions(ax, solution, simplified):
    if solution is not None:
        draw_path(ax, solution, "solution" if simplified is None else "first", step=0.05)
    if simplified is not None:
        draw_path(ax, simplified, "simplified", step=0.05)


def _spatial_tree_figure(problem, nodes, solution, title, details, simplified=None):
    fig, ax = spatial_axes(problem_extent(problem))
    if problem.scene is not None:
        draw_scene(ax, problem.scene)
    else:
        draw_bounds(ax, *problem.sampling_bounds, label="sampling bounds")
    draw_tree(ax, nodes)
    ends = np.array([np.real(np.ravel(t.final_fibre.translation)) for t in nodes])
    ax.plot(*ends.T, ".", color="C0", ms=3, label=f"nodes ({len(nodes)})")
    _draw_solutions(ax, solution, simplified)
    mark_start_goal(ax, problem.start[0].translation, problem.goal.position)
    finish(ax, title, details)
    return fig


def tracking_figure(problem, closed, open_loop=None, cycles_shown=4):
    """Paper Fig. 13: the original plan, a projected path and its correction at a few
    cycles, the executed path (closed loop, and open loop when given), obstacles."""
    executed = np.array([np.real(np.ravel(f.translation)) for _, f, _ in closed.executed])
    points = [executed, positions(closed.plan)[0]]
    if open_loop is not None:
        points.append(np.array([np.real(np.ravel(f.translation))
                                for _, f, _ in open_loop.executed]))
    fig, ax = scene_axes(np.concatenate(points), problem.scene)
    draw_path(ax, closed.plan, "original")
    shown = [c for c in closed.cycles if c.corrected is not None]
    pick = shown[::max(1, len(shown) // cycles_shown)][:cycles_shown]
    for i, cycle in enumerate(pick):
        label = {} if i == 0 else {"label": None}
        draw_path(ax, cycle.projected, "projected", **label)
        draw_path(ax, cycle.corrected, "corrected", lw=1.0, alpha=0.8, **label)
    if open_loop is not None:
        ax.plot(*points[2].T, "-", color="C1", lw=1.6, label="executed, open loop")
    ax.plot(*executed.T, **{**STYLES["executed"], "label": "executed, closed loop (SPC)"})
    mark_start_goal(ax, problem.start[0].translation, problem.goal.position)
    lines = [f"closed loop ends {closed.errors.position:.3f} m from the goal"]
    if open_loop is not None:
        lines.append(f"open loop ends {open_loop.errors.position:.3f} m from it")
    lines.append(f"{closed.corrections} corrections, {closed.replans} replans")
    lines += estimate_lines(closed)
    finish(ax, f"{problem.system.name}: tracking with SPC feedback", lines)
    return fig


def estimate_lines(run) -> list[str]:
    """The run's final model estimate, one line a parameter: value, standard deviation and
    the simulated truth."""
    final = run.estimate
    if final is None:
        return []
    truth = run.true_model or {}
    return ["model estimate \u00b1 std (true):"] + [
        f"  {name} {value:.3f} \u00b1 {final.std[name]:.3f}"
        + (f" ({truth[name]:.3f})" if name in truth else "")
        for name, value in final.values.items()]


def miss_figure(closed, open_loop):
    """Where the rest of the plan would end (distance to the goal) against time, closed
    against open loop."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for run, label, color in ((open_loop, "open loop", "C1"), (closed, "closed loop (SPC)",
                                                                "C2")):
        t, miss = np.array(run.misses).T
        ax.plot(t, np.maximum(miss, 1e-4), "o-", ms=3, color=color, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("predicted miss at the goal [m]")
    finish(ax, "where the rest of the plan ends, from the true state")
    return fig


def tracking_animation(problem, closed, path, period, fps=8):
    """An animated GIF of a closed-loop run: the executed path growing, the current plan
    (each correction as it is adopted) and the robot."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    executed = np.array([np.real(np.ravel(f.translation)) for _, f, _ in closed.executed])
    times = np.array([t for t, _, _ in closed.executed])
    planar = problem.system.position_dim == 2
    stack = np.concatenate([executed, positions(closed.plan)[0]])
    size = {"width": 6.0} if planar else {"size": 6.0}
    fig, ax = scene_axes(stack, problem.scene, **size)
    draw_path(ax, closed.plan, "original")
    mark_start_goal(ax, problem.start[0].translation, problem.goal.position)
    trail, = ax.plot(*executed[:1].T, **STYLES["executed"])
    current, = ax.plot(*executed[:1].T, **{**STYLES["corrected"], "label": "current plan"})
    finish(ax, f"{problem.system.name}: SPC feedback every {period:g} s")
    plans = [(c.time, positions(c.corrected)[0]) for c in closed.cycles
             if c.corrected is not None]
    frames = np.linspace(0, len(times) - 1, min(len(times), 60)).astype(int)

    def draw(k):
        now = times[k]
        trail.set_data(*executed[:k + 1, :2].T)
        if not planar:
            trail.set_3d_properties(executed[:k + 1, 2])
        shown = [p for t, p in plans if t <= now]
        if shown:
            current.set_data(*shown[-1][:, :2].T)
            if not planar:
                current.set_3d_properties(shown[-1][:, 2])
        return trail, current

    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    with atomic_path(path) as temporary:
        animation.save(temporary, writer=PillowWriter(fps=fps))
    pyplot().close(fig)
    return str(path)


# --- attitude (SO(3): no position) ----------------------------------------------------------
AXIS_COLOURS = ("C3", "C2", "C0")  # body x, y, z


def attitude_figure(problem, result, title=""):
    """A correction of an attitude: left, the angle to the goal's attitude over time, the
    initial path dashed and the corrected solid; right, the body axes' tips on the unit
    sphere along the corrected path (the initial path's dashed), the goal's axes marked."""
    plt = pyplot()
    fig = plt.figure(figsize=(13, 5.4))
    error_ax = fig.add_subplot(1, 2, 1)
    sphere_ax = fig.add_subplot(1, 2, 2, projection="3d")
    goal = problem.goal.fibre.orientation_matrix()
    paths = [("initial", problem.trajectory)]
    if result.success:
        paths.append(("corrected", result.trajectory))
    for kind, trajectory in paths:
        samples = trajectory.sample(SAMPLE_STEP)
        rotations = np.real(samples.fibre.orientation_matrix())
        relative = np.swapaxes(rotations, -1, -2) @ goal
        cos = np.clip((np.trace(relative, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
        error_ax.plot(samples.times, np.degrees(np.arccos(cos)),
                      **{**STYLES[kind], "label": f"{STYLES[kind]['label']}"})
        for axis, colour in enumerate(AXIS_COLOURS):
            style = dict(color=colour, lw=1.8 if kind == "corrected" else 1.0,
                         ls="-" if kind == "corrected" else "--")
            sphere_ax.plot(*rotations[:, :, axis].T, **style)
    for axis, (colour, name) in enumerate(zip(AXIS_COLOURS, "xyz")):
        sphere_ax.scatter(*goal[:, axis], color=colour, marker="*", s=160, depthshade=False,
                          label=f"goal body {name} axis")
        sphere_ax.scatter(*np.real(problem.trajectory.start_fibre.orientation_matrix())[:, axis],
                          color=colour, marker="s", s=40, depthshade=False)
    grid = np.linspace(0, 2 * np.pi, 40)
    for angle in np.linspace(0, np.pi, 7)[1:-1]:  # a light wire sphere
        sphere_ax.plot(np.sin(angle) * np.cos(grid), np.sin(angle) * np.sin(grid),
                       np.full_like(grid, np.cos(angle)), color="0.85", lw=0.6)
    sphere_ax.set_box_aspect((1, 1, 1))
    for set_lim, set_ticks in ((sphere_ax.set_xlim, sphere_ax.set_xticks),
                               (sphere_ax.set_ylim, sphere_ax.set_yticks),
                               (sphere_ax.set_zlim, sphere_ax.set_zticks)):
        set_lim(-1.05, 1.05)
        set_ticks([-1, 0, 1])
    sphere_ax.set_title("body axes along the path (square: start)", fontsize=10)
    sphere_ax.legend(fontsize=8, loc="upper left")
    error_ax.set_xlabel("time [s]")
    error_ax.set_ylabel("angle to the goal attitude [deg]")
    error_ax.set_ylim(bottom=0)
    finish(error_ax, title or f"{problem.trajectory.system.name}: attitude error")
    return fig
