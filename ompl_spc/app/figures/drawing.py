"""The drawing every figure shares (after the paper): the original plan dashed grey, the
projected path dotted, the corrected path solid blue over a light red band on its stretched
segments, obstacles grey, the scene bounds a thin dark frame, the start a square and the goal
a star.  Planar figures are sized to their content with equal axes; 3-D figures get equal
scales on every axis.  A scene figure spans the bounds and every obstacle (none clipped).
Titles are short; the numbers go in the legend, one short line each."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...core.errors import InputError
from ...core.lie import SE2
from ..files import atomic_path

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

    from ...core.geometry.meshes import footprint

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


def problem_extent(problem):
    """Points spanning a planning problem's sampling bounds, scene and every obstacle."""
    low, high = problem.sampling_bounds
    points = [np.asarray(low, dtype=float), np.asarray(high, dtype=float)]
    if problem.scene is not None:
        points.append(scene_extent(problem.scene))
    return np.vstack(points)
