"""SPC with obstacles: Algorithm 2, the random re-stretching search, and the work budget."""

import numpy as np
import pytest

from ompl_spc.app.generate import obstacle_problem, system_by_name
from ompl_spc.core.goal import Goal
from ompl_spc.correction import (
    Budget,
    ObstacleOptions,
    SearchOptions,
    SolverOptions,
    Status,
    correct,
    same_base_curve,
    verify,
)
from ompl_spc.correction.obstacles import Reference, correct_with_obstacles
from ompl_spc.correction.passes import correct_free
from ompl_spc.correction.plan import Plan
from ompl_spc.correction.residual import GoalResidual
from ompl_spc.correction.search import restretch_search
from ompl_spc.correction.work import Work
from ompl_spc.formats import parse_scene


def work_on(v, goal, budget=None, seed=0):
    """A correction's shared work towards ``goal``: counted work (these problems use a few
    dozen iterations), the same on any machine, with a wall-clock safety net far above it."""
    return Work(GoalResidual(v.group, goal), 1e-3, SolverOptions(), np.random.default_rng(seed),
                Budget(60.0, iterations=1000) if budget is None else budget)


def blocked_problem(name, seed):
    """A projected path through a ball/disc obstacle, with a free correction that collides."""
    rng = np.random.default_rng(seed)
    system = system_by_name(name, curvature=0.5)
    v, u, goal, scene_json = obstacle_problem(system, rng, offset=0.3)
    return v, u, goal, parse_scene(scene_json, system), scene_json


def exactly_free(system, trajectory, scene_json, step=0.005):
    """Dense sampling (every 5 ms) of the point robot against the balls, by plain geometry."""
    fibres = trajectory.sample(step).fibre
    points = np.reshape(fibres.translation, (-1, len(scene_json["bounds"]["low"])))
    for obstacle in scene_json["obstacles"]:
        gaps = np.linalg.norm(points - np.asarray(obstacle["center"]), axis=1)
        if np.any(gaps <= obstacle["radius"]):
            return False
    return True


@pytest.mark.parametrize("name", ["car", "needle"])
@pytest.mark.parametrize("seed", [3, 4])
def test_correction_avoids_the_obstacle_and_reaches_the_goal(name, seed):
    v, u, goal, scene, scene_json = blocked_problem(name, seed)
    assert not scene.trajectory_valid(v)  # the problem needs obstacle handling
    result = correct(v, goal, 1e-3, scene=scene, original=u, time_limit=60, max_iterations=2000)
    assert result.success, result.message
    assert verify(v, result.trajectory, Goal(goal), 1e-3).ok
    assert same_base_curve(v, result.trajectory)
    assert exactly_free(v.system, result.trajectory, scene_json)


def test_algorithm2_gets_round_an_obstacle_the_free_correction_hits():
    for seed in range(20):
        v, u, goal, scene, scene_json = blocked_problem("car", seed)
        free = correct_free(Plan.of(v), work_on(v, goal), v).plan.trajectory
        if not scene.trajectory_valid(free):
            break
    else:
        pytest.fail("no generated problem where the free correction collides")
    outcome = correct_with_obstacles(v, work_on(v, goal), ObstacleOptions(), scene,
                                     Reference(v, u))
    output = outcome.plan.trajectory
    assert verify(v, output, Goal(goal), 1e-3).ok, outcome.message
    assert scene.trajectory_valid(output)
    assert exactly_free(v.system, output, scene_json)


def test_restretching_returns_only_what_it_accepts():
    v, _, goal, scene, _ = blocked_problem("car", 3)
    seen = []

    def accept(plan):
        seen.append(plan)
        return len(seen) == 3

    def search(budget, accept, trials=100):
        return restretch_search(v, work_on(v, goal, budget, seed=1),
                                SearchOptions(trials=trials), accept)

    found = search(None, accept)
    assert found.status == Status.REACHED and found.plan is seen[-1] and len(seen) == 3
    assert same_base_curve(v, found.plan.trajectory)  # random stretches keep the base curve
    assert len({tuple(np.round(p.trajectory.durations, 12)) for p in seen}) == 3  # different
    assert search(Budget(5.0, iterations=0), accept).status == Status.BUDGET_EXHAUSTED
    calls = []
    never = search(Budget(), lambda plan: calls.append(plan), trials=3)
    assert never.status == Status.BLOCKED and len(calls) == 3  # bounded by trials


def test_start_in_collision_fails_with_reason():
    v, u, goal, scene, scene_json = blocked_problem("car", 3)
    scene_json["obstacles"].append({"type": "circle",
                                    "center": list(v.start_fibre.params[:2]), "radius": 0.2})
    result = correct(v, goal, 1e-3, scene=parse_scene(scene_json, v.system), original=u)
    assert not result.success
    assert "collision" in result.message
    assert result.trajectory is v  # never a path that was not verified


def test_budget_portion_counts_towards_the_whole():
    whole = Budget(10.0, iterations=100)
    whole.used = 40
    part = whole.portion(0.5)
    assert part.iterations == 30
    for _ in range(30):
        assert not part.exhausted()
        part.spend()
    assert part.exhausted() and whole.used == 70 and not whole.exhausted()
    assert Budget(10.0).portion(0.25).deadline <= Budget(2.5).deadline + 1e-3
