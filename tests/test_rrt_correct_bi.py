"""RRT-Correct in two trees (``rrt-correct-bi``), the samplers for narrow passages and the
``passages`` suite."""

import json

import numpy as np
import pytest
from conftest import EXAMPLES, run
from ompl import util as ou

import ompl_spc
from ompl_spc.app import generate, suites
from ompl_spc.bridge.planners import check_planner_name, make_planner, planner_spec
from ompl_spc.bridge.sampling import SPREAD, Sampler
from ompl_spc.bridge.spaces import path_to_trajectory

ou.setLogLevel(ou.LogLevel.LOG_WARN)


def passage(gap_y=1.0, gap=1.0):
    """A 12 x 12 m scene cut by a wall at x = 0 but for a ``gap`` m opening at ``gap_y``:
    the car starts at rest on one side, its goal at rest on the other."""
    low = gap_y - gap / 2 + 6.0
    high = 6.0 - gap_y - gap / 2
    return {"system": "car", "params": {},
            "scene": {"bounds": {"low": [-6, -6], "high": [6, 6]},
                      "robot": {"type": "box", "size": [0.4, 0.2]},
                      "obstacles": [
                          {"type": "box", "center": [0.0, -6 + low / 2], "size": [0.4, low]},
                          {"type": "box", "center": [0.0, 6 - high / 2], "size": [0.4, high]}]},
            "start": {"x": -4, "y": -2, "theta": 0.3, "v": 0, "omega": 0},
            "goal": {"x": 4, "y": 3, "theta": -0.5, "v": 0, "omega": 0},
            "tolerance": 0.01}


def solve(problem, seed=3, iterations=400, **options):
    """RRT-Correct-Bi in ``SimpleSetup`` with its own seed and a work budget (the time is
    a safety net): (planner, trajectory of the returned path, exact)."""
    ss = problem.simple_setup()
    planner = ompl_spc.RRTCorrectBi(ss.getSpaceInformation(), seed=seed,
                                    max_iterations=iterations, **options)
    ss.setPlanner(planner)
    ss.solve(300.0)
    trajectory = path_to_trajectory(problem.system, ss.getSolutionPath())
    return planner, trajectory, bool(ss.haveExactSolutionPath())


@pytest.fixture(scope="module")
def solved():
    problem = ompl_spc.load_problem(passage())
    return problem, *solve(problem)


def test_two_trees_join_exactly_through_a_gap(solved):
    problem, planner, trajectory, exact = solved
    check = problem.check(trajectory)  # re-integrated from the start, whole path checked
    assert exact and check.exact and check.collision_free
    assert check.errors.worst <= problem.tolerance
    assert planner.joins == 1 and planner.connections >= 1
    assert len(planner.backward_nodes) >= 2 and len(planner.nodes) >= 2
    crossing = np.real(trajectory.sample(0.05).fibre.translation)
    assert crossing[0, 0] < 0 < crossing[-1, 0]  # through the wall's gap


def test_with_an_objective_both_trees_grow_on_and_the_cheapest_is_returned(solved):
    """Same seed: the same first join (the anytime search draws from a stream of its own);
    then both trees grow on for the rest of the work and the cheapest path is returned."""
    problem, first_planner, first_path, _ = solved
    ss = problem.simple_setup()
    si = ss.getSpaceInformation()
    ss.setOptimizationObjective(ompl_spc.make_objective(si, "duration"))
    planner = ompl_spc.RRTCorrectBi(si, seed=3, max_iterations=first_planner.iterations + 40)
    ss.setPlanner(planner)
    ss.solve(600.0)
    best = path_to_trajectory(problem.system, ss.getSolutionPath())
    assert planner.iterations == first_planner.iterations + 40  # grew on after the join
    stats = planner.statistics()
    assert stats["nodes"] + stats["backward_nodes"] > first_planner.statistics()["nodes"] + \
        first_planner.statistics()["backward_nodes"]
    assert np.array_equal(planner.first_exact.durations, first_path.durations)
    assert problem.check(best).exact and best.duration < first_path.duration
    costs = [cost for _, cost in planner.improvements]
    assert costs[0] == pytest.approx(first_path.duration) and costs[-1] == pytest.approx(
        best.duration)


def test_every_backward_node_reaches_the_goal(solved):
    """A backward node's path, run forward from the node's state, ends at the goal state
    (fibre and base) and is collision free: a backward piece is a forward piece placed by
    the group action so that it ends where the node is."""
    problem, planner, _, _ = solved
    for path, parent in zip(planner.backward_nodes, planner.backward_parents):
        fresh = path.reintegrated()
        errors = problem.goal.errors(fresh.final_fibre, fresh.final_base)
        assert errors.worst < 1e-6
        assert problem.scene.trajectory_valid(fresh)
        if parent >= 0:  # its parent's path, after pieces of its own
            after = planner.backward_nodes[parent]
            assert path.n_pieces > after.n_pieces
            assert np.array_equal(path.controls[path.n_pieces - after.n_pieces:],
                                  after.controls)


def test_two_trees_repeat_for_a_seed(solved):
    problem, planner, trajectory, _ = solved
    again, other, _ = solve(problem)
    assert np.array_equal(other.controls, trajectory.controls)
    assert np.array_equal(other.durations, trajectory.durations)
    assert again.iterations == planner.iterations and again.corrections == planner.corrections


def test_two_trees_reach_a_point_goal():
    """A goal that leaves the orientation and the base free: the backward tree grows from
    states drawn in the goal region."""
    record = passage()
    record["goal"] = {"x": 4, "y": 3}
    problem = ompl_spc.load_problem(record)
    planner, trajectory, exact = solve(problem, seed=5)
    assert exact and problem.check(trajectory).exact
    assert sum(p < 0 for p in planner.backward_parents) >= 2  # several roots


def test_options_are_checked_by_name():
    si = ompl_spc.load_problem(passage()).simple_setup().getSpaceInformation()
    for options, field in (({"connect_distance": 0}, "RRTCorrectBi.connect_distance"),
                           ({"backward_share": 1.5}, "RRTCorrectBi.backward_share"),
                           ({"sampler": "obstacle"}, "RRTCorrect.sampler"),
                           ({"sampler_share": -1}, "RRTCorrect.sampler_share")):
        with pytest.raises(ompl_spc.InputError, match=field):
            ompl_spc.RRTCorrectBi(si, **options)


# --- samplers ---------------------------------------------------------------------------
def scene_of(record):
    return ompl_spc.load_problem(record).scene


def sampler(kind, scene, share=1.0):
    return Sampler(kind, ompl_spc.SE2, (scene.bounds_low, scene.bounds_high), scene, share)


def samples(kind, scene, count=200, seed=1):
    """``count`` draws of the strategy alone (None when it found none, then dropped)."""
    rng = np.random.default_rng(seed)
    draw = sampler(kind, scene)
    found = [draw.near_obstacles(rng) for _ in range(count)] if kind != "uniform" else \
        [draw.sample(rng) for _ in range(count)]
    return ompl_spc.SE2.stack([f for f in found if f is not None])


def test_bridge_samples_lie_between_obstacles():
    """Bridge-test samples are free and close to obstacles (the midpoint of two colliding
    samples), uniform ones mostly far from them; a good share lie in the wall's gap."""
    scene = scene_of(passage())
    bridge = samples("bridge", scene)
    assert len(bridge) > 100 and np.all(scene.valid(bridge))
    near = scene.clearance(bridge)
    assert np.median(near) < 0.25 * np.median(scene.clearance(samples("uniform", scene)))
    assert np.quantile(near, 0.9) < 2 * SPREAD
    in_gap = np.abs(np.real(bridge.translation)[:, 0]) < 0.5
    assert in_gap.mean() > 0.1  # the gap is 0.7 % of the scene


def test_gaussian_samples_lie_along_obstacles():
    scene = scene_of(passage())
    gaussian = samples("gaussian", scene)
    assert len(gaussian) > 150 and np.all(scene.valid(gaussian))
    assert np.median(scene.clearance(gaussian)) < 0.5 * np.median(
        scene.clearance(samples("uniform", scene)))


def test_samplers_share_repeat_and_fall_back_to_uniform():
    scene = scene_of(passage())
    rng = np.random.default_rng(2)
    mixed = sampler("bridge", scene, share=0.5)
    first = ompl_spc.SE2.stack([mixed.sample(rng) for _ in range(200)])
    rng = np.random.default_rng(2)
    second = ompl_spc.SE2.stack([mixed.sample(rng) for _ in range(200)])
    assert np.array_equal(first.params, second.params)
    near = scene.clearance(first) < 0.5
    assert 0.3 < near.mean() < 0.8  # about half from the bridge test, the rest anywhere
    empty = scene_of({**passage(), "scene": {**passage()["scene"], "obstacles": []}})
    assert sampler("bridge", empty).near_obstacles(rng) is None  # nothing to bridge
    assert empty.valid(sampler("bridge", empty).sample(rng))  # so a uniform sample


def test_rrt_correct_samples_through_its_sampler():
    """RRT-Correct's own samples: uniform by default, the very draws of the group's
    ``random`` (so its runs are those of before the option), near obstacles with
    ``sampler="bridge"``."""
    problem = ompl_spc.load_problem(passage())
    si = problem.simple_setup().getSpaceInformation()
    plain = ompl_spc.RRTCorrect(si, seed=1)
    rng, again = np.random.default_rng(4), np.random.default_rng(4)
    drawn = ompl_spc.SE2.stack([plain._sample(rng).fibre for _ in range(50)])
    expected = ompl_spc.SE2.stack([ompl_spc.SE2.random(again, *si.sampling_bounds)
                                   for _ in range(50)])
    assert np.array_equal(drawn.params, expected.params)
    near = ompl_spc.RRTCorrect(si, seed=1, sampler="bridge", sampler_share=1.0)
    bridged = ompl_spc.SE2.stack([near._sample(rng).fibre for _ in range(100)])
    assert np.median(problem.scene.clearance(bridged)) < 0.25 * np.median(
        problem.scene.clearance(drawn))


# --- by name, and the suite -------------------------------------------------------------
def test_planner_settings_by_name():
    si = ompl_spc.load_problem(passage()).simple_setup().getSpaceInformation()
    planner = make_planner("rrt-correct-bi:sampler=bridge:goal_bias=0.3", si)
    assert isinstance(planner, ompl_spc.RRTCorrectBi)
    assert planner.sampler == "bridge" and planner.goal_bias == 0.3
    assert planner.getName() == "RRTCorrectBi(sampler=bridge:goal_bias=0.3)"
    assert planner_spec("rrt-correct:sampler_share=0.25") == ("rrt-correct",
                                                              {"sampler_share": 0.25})
    for bad, words in (("rrt:goal_bias=0.3", "only rrt-correct"),
                       ("rrt-correct-bi:bias=0.3", "not OPTION=VALUE"),
                       ("rrt-correct-bi:sampler=obstacle", "RRTCorrect.sampler")):
        with pytest.raises(ompl_spc.InputError, match=words):
            check_planner_name(bad)


def test_plan_command_refuses_bad_settings_in_one_line():
    code, out, err = run("plan", EXAMPLES / "plan_car.json", "--planner",
                         "rrt-correct-bi:sampler=obstacle")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--planner" in err and "sampler" in err and "Traceback" not in err


def test_passages_suite_holds_both_kinds():
    found = dict(suites.problems("passages"))
    kinds = {"1wall": (8, 7.0), "2walls": (10, 7.5)}  # obstacles, |x| of start and goal
    assert {name.split("-")[1] for name in found} == set(kinds)
    for name, record in found.items():
        problem = ompl_spc.load_problem(record)
        obstacles, far = kinds[name.split("-")[1]]
        assert len(problem.scene.obstacles) == obstacles
        assert abs(record["start"]["x"]) == far == abs(record["goal"]["x"])
        assert record["start"]["x"] * record["goal"]["x"] < 0
    seed = int(name.split("-")[-1])
    walls = 1 if "1wall" in name else 2
    assert record == json.loads(json.dumps(
        generate.passage_problem(np.random.default_rng(seed), walls=walls)))


@pytest.mark.slow  # six scenes of the family, two trees each
def test_two_trees_solve_the_passages_suite():
    for name, record in suites.problems("passages"):
        problem = ompl_spc.load_problem(record)
        _, trajectory, exact = solve(problem, seed=1, iterations=3000)
        assert exact and problem.check(trajectory).exact, name
