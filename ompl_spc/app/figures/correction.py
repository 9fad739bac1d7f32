"""A correction and its result (paper Figs. 7-9, 1 right): the plan, the projected path and
the corrected one over its stretched segments; and the one-line summary the demos print."""

from __future__ import annotations

import numpy as np

from .drawing import (
    draw_path,
    draw_robot,
    draw_stretched,
    finish,
    mark_start_goal,
    positions,
    scene_axes,
)


def summary(result) -> str:
    """One line on a ``CorrectionResult``."""
    if not result.success:
        return f"FAILED ({result.message}) after {1e3 * result.time_s:.1f} ms"
    errors = " / ".join(text for _, text in _errors(result))
    return (f"reached, error {errors}, "
            f"{len(result.stretched)} segments stretched, {1e3 * result.time_s:.1f} ms "
            f"({result.stage} stage)")


def _errors(result) -> list[tuple[str, str]]:
    """The final errors the result's group has: a position error only where there is a
    position (an attitude on SO(3) has none), an orientation error where the goal fixes
    one."""
    errors = []
    if result.trajectory.group.position_dim:
        errors.append(("position", f"{result.errors.position:.1e} m"))
    if result.errors.orientation is not None:
        errors.append(("orientation", f"{result.errors.orientation:.1e} rad"))
    return errors


def correction_details(result) -> list[str]:
    """The numbers of a ``CorrectionResult``, one short line each, for a figure's legend."""
    if not result.success:
        return [f"failed: {result.message}", f"after {1e3 * result.time_s:.1f} ms"]
    lines = [f"{kind} error {text}" for kind, text in _errors(result)]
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
