"""A correction of an attitude (SO(3), no position): the angle to the goal over time and
the body axes on the unit sphere."""

from __future__ import annotations

import numpy as np

from .drawing import (
    SAMPLE_STEP,
    STYLES,
    finish,
    pyplot,
)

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
    sphere_ax.set_xlabel("world x")
    sphere_ax.set_ylabel("world y")
    sphere_ax.set_zlabel("world z")
    sphere_ax.set_title("body axes along the path (square: start)", fontsize=10)
    sphere_ax.legend(fontsize=8, loc="upper left")
    error_ax.set_xlabel("time [s]")
    error_ax.set_ylabel("angle to the goal attitude [deg]")
    error_ax.set_ylim(bottom=0)
    finish(error_ax, title or f"{problem.trajectory.system.name}: attitude error")
    return fig
