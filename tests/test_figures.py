"""Figures a reader understands without the log: scene figures show every obstacle whole and
the bounds, 3-D tick labels do not run together, titles are one short line with the numbers
in the legend, empty benchmark boxes say "n/a", and every planner's path can be seen."""

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from conftest import EXAMPLES

import ompl_spc
from ompl_spc.app import benchmark_report, figures
from ompl_spc.app.benchmark_report import RunRow
from ompl_spc.formats import parse_trajectory


@pytest.fixture(autouse=True)
def close_figures():
    yield
    figures.pyplot().close("all")


def obstacle_vertices(ax):
    """Data coordinates of every drawn obstacle's outline."""
    return np.vstack([p.get_patch_transform().transform(p.get_path().vertices)
                      for p in ax.patches])


def assert_inside_view(ax, points):
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    points = np.asarray(points).reshape(-1, 2)
    assert np.all((points[:, 0] >= x0) & (points[:, 0] <= x1)), (ax.get_xlim(), points)
    assert np.all((points[:, 1] >= y0) & (points[:, 1] <= y1)), (ax.get_ylim(), points)


def legend_texts(ax):
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()], legend.get_title().get_text()


def test_a_planning_scene_shows_its_bounds_and_every_obstacle_whole():
    problem = ompl_spc.load_problem(EXAMPLES / "plan_car.json")
    scene = problem.scene
    path = np.array([[0.0, 0.0], [1.0, -1.0]])  # a short path: the scene sets the view
    fig, ax = figures.scene_axes(path, scene)
    assert len(ax.patches) == len(scene.obstacles)
    assert_inside_view(ax, obstacle_vertices(ax))
    assert_inside_view(ax, [scene.bounds_low, scene.bounds_high])
    figures.finish(ax, "title")
    assert "scene bounds" in legend_texts(ax)[0]


def test_far_bounds_stay_out_of_view_and_the_legend_says_so():
    scene = ompl_spc.Scene([-50.0, -50.0], [50.0, 50.0], obstacles=[
        ompl_spc.Shape("circle", center=np.array([3.0, 1.0]), radius=0.5)])
    fig, ax = figures.scene_axes(np.array([[0.0, 0.0], [2.0, 2.0]]), scene)
    assert_inside_view(ax, obstacle_vertices(ax))
    assert np.ptp(ax.get_xlim()) < 10  # the path and the obstacle fill the view
    figures.finish(ax, "title")
    assert "scene bounds: beyond the view" in legend_texts(ax)[0]


@pytest.fixture(scope="module")
def needle_correction():
    problem = ompl_spc.load_correction_problem(EXAMPLES / "correct_needle.json")
    result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance)
    assert result.success
    return problem, result


def test_spatial_tick_labels_do_not_overlap(needle_correction):
    fig = figures.correction_figure(*needle_correction)
    ax = fig.axes[0]
    x_span, y_span = np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim())
    assert x_span < y_span / 4  # a thin axis, where labels used to run together
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for axis, (low, high) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim()),
                              (ax.zaxis, ax.get_zlim())):
        shown = [tick.label1 for tick, loc in zip(axis.get_major_ticks(), axis.get_majorticklocs())
                 if low <= loc <= high and tick.label1.get_text()]
        assert len(shown) >= 2
        boxes = [label.get_window_extent(renderer) for label in shown]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b), [label.get_text() for label in shown]


def test_correction_title_is_one_short_line_and_the_numbers_are_in_the_legend(
        needle_correction):
    problem, result = needle_correction
    ax = figures.correction_figure(problem, result).axes[0]
    title = ax.get_title()
    assert "\n" not in title and len(title) <= 50
    entries, heading = legend_texts(ax)
    assert "corrected path" in entries and "stretched segments" in entries
    assert f"{result.errors.position:.1e} m" in heading
    assert f"{len(result.stretched)} segments stretched" in heading


def run_record(planner, exact=False, trajectory=None, error=1.0, time=1.0):
    return RunRow(problem_name="plan_car", planner=planner, run=0, seed=1,
                     solved=exact, approximate=trajectory is not None and not exact,
                     has_path=trajectory is not None, verified_exact=exact, time=time,
                     errors=None if trajectory is None else {"position": error},
                     spc_calls=0, tree_nodes=1, trajectory=trajectory)


@pytest.fixture(scope="module")
def car_path():
    return json.loads((EXAMPLES / "correct_car.json").read_text())["trajectory"]


def test_empty_boxes_say_na(car_path):
    records = [run_record("exact", True, car_path, 1e-9, 0.5),
               run_record("exact", True, car_path, 1e-8, 0.7),
               run_record("approximate", False, car_path, 0.8),
               run_record("none")]
    planners = ["exact", "approximate", "none"]
    problem = json.loads((EXAMPLES / "plan_car.json").read_text())
    fig = benchmark_report.planners_figure(records, planners, [("plan_car", problem)])
    _, times, errors, *_ = fig.axes

    def marked(ax):
        return sorted(t.get_position()[0] for t in ax.texts if t.get_text() == "n/a")

    assert marked(times) == [2, 3]  # no verified exact run
    assert marked(errors) == [3]  # no path at all


def test_every_planner_gets_its_own_panel_and_no_path_is_said(car_path):
    records = [run_record("a", True, car_path, 1e-9), run_record("b", False, car_path, 0.8),
               run_record("c")]
    problem = json.loads((EXAMPLES / "plan_car.json").read_text())
    fig = benchmark_report.paths_figure(records, "plan_car", problem, ["a", "b", "c"])
    panels = {ax.get_title().split(":")[0]: ax for ax in fig.axes}
    assert set(panels) == {"a", "b", "c"}
    assert panels["a"].get_title() == "a: exact" and panels["b"].get_title() == "b: error 0.8"
    drawn = figures.positions(parse_trajectory(car_path))[0]
    for name, label in (("a", "best path, exact"), ("b", "best path, approximate")):
        (line,) = [ln for ln in panels[name].get_lines() if ln.get_label() == label]
        assert np.allclose(np.column_stack(line.get_data()), drawn)
        assert not [t for t in panels[name].texts if t.get_text() == "no path"]
    assert [t.get_text() for t in panels["c"].texts] == ["no path"]
    assert not [ln for ln in panels["c"].get_lines() if ln.get_label().startswith("best path")]
    for ax in fig.axes:
        assert_inside_view(ax, obstacle_vertices(ax))


def test_without_progress_rows_the_sixth_panel_is_hidden(car_path):
    records = [run_record("a", True, car_path, 1e-9)]
    problem = json.loads((EXAMPLES / "plan_car.json").read_text())
    fig = benchmark_report.planners_figure(records, ["a"], [("plan_car", problem)])
    assert [ax.get_visible() for ax in fig.axes] == [True] * 5 + [False]


def test_the_paths_title_says_why_this_problem(car_path):
    records = [run_record("a", True, car_path, 1e-9)]
    problem = json.loads((EXAMPLES / "plan_car.json").read_text())
    alone = benchmark_report.paths_figure(records, "plan_car", problem, ["a"])
    assert alone.get_suptitle() == "plan_car: each planner's best path"
    of_three = benchmark_report.paths_figure(records, "plan_car", problem, ["a"], among=3)
    assert of_three.get_suptitle() == ("plan_car, of 3 problems the one with the most "
                                       "verified exact runs: each planner's best path")


def test_the_showcase_is_the_problem_with_most_exact_runs(car_path):
    records = [run_record("a", True, car_path, 1e-9), run_record("b", False, car_path, 0.8)]
    other = [replace(r, problem_name="other", verified_exact=True) for r in records]
    problems = [("plan_car", {}), ("other", {}), ("third", {})]
    assert benchmark_report._showcase(records + other, problems)[0] == "other"


def test_our_planners_paths_say_when_they_were_not_simplified(car_path):
    planners = ["rrt-correct", "rrt+spc", "rrt"]
    records = [run_record(p, True, car_path, 1e-9) for p in planners]
    problem = json.loads((EXAMPLES / "plan_car.json").read_text())
    note = "not simplified (run with --optimize)"
    for objective, noted in ((None, {"rrt-correct", "rrt+spc"}), ("duration", set())):
        fig = benchmark_report.paths_figure(records, "plan_car", problem, planners,
                                            objective=objective)
        titles = {ax.get_title().split(":")[0]: ax.get_title() for ax in fig.axes}
        assert {p for p, t in titles.items() if note in t} == noted, titles


def test_the_objective_is_read_from_the_planners_common_properties(tmp_path):
    import sqlite3

    def database(objective):
        path = tmp_path / f"{objective}.db"
        with sqlite3.connect(path) as db:
            db.execute("create table plannerConfigs (id integer, name text, settings text)")
            db.execute("insert into plannerConfigs values (1, 'x', ?)",
                       (f"ompl_spc_planner = rrt+spc\noptimization_objective = {objective}",))
        return path

    assert benchmark_report.campaign_objective(database("None")) is None
    assert benchmark_report.campaign_objective(database("length")) == "length"


def test_an_attitude_figure_labels_its_axes_and_gives_no_position_error():
    import sys

    sys.path.insert(0, str(EXAMPLES / "custom_system"))  # mymodels:spacecraft
    try:
        problem = ompl_spc.load_correction_problem(
            EXAMPLES / "custom_system" / "correct_spacecraft.json")
        result = ompl_spc.correct(problem.trajectory, problem.goal, problem.tolerance)
    finally:
        sys.path.remove(str(EXAMPLES / "custom_system"))
    error_ax, sphere_ax = figures.attitude_figure(problem, result).axes
    assert (sphere_ax.get_xlabel(), sphere_ax.get_ylabel(), sphere_ax.get_zlabel()) == (
        "world x", "world y", "world z")
    assert error_ax.get_xlabel() and error_ax.get_ylabel()
    assert "m /" not in figures.summary(result) and " rad" in figures.summary(result)


def test_a_mesh_scene_is_drawn_with_its_footprints():
    from ompl_spc.app.suites import problems

    name, record = next((n, r) for n, r in problems("meshes") if n == "bugtrap-car")
    problem = ompl_spc.load_problem(record)
    fig, ax = figures.scene_axes(np.zeros((1, 2)), problem.scene)
    figures.draw_scene(ax, problem.scene)
    from matplotlib.collections import PolyCollection

    footprints = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert footprints  # the mesh's triangles seen from above
    corners = np.vstack([path.vertices for c in footprints for path in c.get_paths()])
    assert len(corners) > 10
    assert_inside_view(ax, corners)
