"""Figures of paths, corrections, scenes, planner trees and tracking runs (matplotlib), for
the demos and the benchmarks: one module a figure, the drawing they share in ``drawing``.

    from ompl_spc.app import figures
    fig, ax = figures.scene_axes(points, scene)
    figures.draw_path(ax, trajectory, "corrected")
    figures.finish(ax, "title", ["error 1e-9 m"])
    figures.save(fig, "figure.png")
"""

from .attitude import attitude_figure
from .correction import correction_figure, summary
from .drawing import (
    check_format,
    draw_bodies,
    draw_bounds,
    draw_path,
    draw_robot_along,
    draw_scene,
    figure_legend,
    finish,
    fit_planar,
    fit_spatial,
    mark_empty,
    mark_start_goal,
    planar_aspect,
    positions,
    problem_extent,
    pyplot,
    save,
    scene_axes,
)
from .tracking import miss_figure, tracking_animation, tracking_figure
from .tree import tree_figure

__all__ = [
    "attitude_figure", "check_format", "correction_figure",
    "draw_bodies", "draw_bounds", "draw_path", "draw_robot_along",
    "draw_scene", "figure_legend", "finish",
    "fit_planar", "fit_spatial", "mark_empty", "mark_start_goal", "miss_figure",
    "planar_aspect", "positions", "problem_extent", "pyplot",
    "save", "scene_axes", "summary",
    "tracking_animation", "tracking_figure", "tree_figure",
]
