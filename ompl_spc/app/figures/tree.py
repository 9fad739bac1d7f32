"""RRT-Correct's search (paper Fig. 10): the bouquet of every node's path and the tree."""

from __future__ import annotations

import numpy as np

from .drawing import (
    draw_bounds,
    draw_path,
    draw_scene,
    draw_tree,
    figure_legend,
    finish,
    fit_planar,
    mark_start_goal,
    problem_extent,
    pyplot,
    spatial_axes,
)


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
