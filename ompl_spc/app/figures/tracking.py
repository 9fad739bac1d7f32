"""Tracking with SPC feedback (paper Fig. 13): the executed path against the plan, the
predicted miss against time, and the run as an animation."""

from __future__ import annotations

import numpy as np

from ..files import atomic_path
from .drawing import (
    STYLES,
    draw_path,
    finish,
    mark_start_goal,
    positions,
    pyplot,
    scene_axes,
)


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
