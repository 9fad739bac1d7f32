"""SPC with obstacles: Algorithm 2, the random re-stretching search, and the work budget."""

import numpy as np
import pytest

from ompl_spc.avoidance import correct_with_obstacles
from ompl_spc.generate import obstacle_problem, system_by_name
from ompl_spc.scene import Scene
from ompl_spc.spc import (
    Budget,
    SPCOptions,
    correct,
    restretch_to_goal,
    same_base_curve,
    stretch_to_goal,
    verify,
)


def blocked_problem(name, seed):
    """A projected path through a ball/disc obstacle, with a free correction that collides."""
    rng = np.random.default_rng(seed)
    system = system_by_name(name, curvature=0.5)
    v, u, goal, scene_json = obstacle_problem(system, rng, offset=0.3)
    return v, u, goal, Scene.from_json(scene_json, system), scene_json


def exactly_free(system, trajectory, scene_json, step=0.005):
    """Dense sampling (every 5 ms) of the point robot against the balls, by plain geometry."""
    fibres = trajectory.sample(step)[1]
    points = np.reshape(system.positions(fibres), (-1, len(scene_json["bounds"]["low"])))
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
    result = correct(v, goal, 1e-3, scene=scene, original=u)
    assert result.success, result.message
    assert verify(v, result.trajectory, goal, 1e-3)[0]
    assert same_base_curve(v, result.trajectory)
    assert exactly_free(v.system, result.trajectory, scene_json)


def test_algorithm2_gets_round_an_obstacle_the_free_correction_hits():
    for seed in range(20):
        v, u, goal, scene, scene_json = blocked_problem("car", seed)
        free, *_ = stretch_to_goal(v, goal, 1e-3, SPCOptions(), np.random.default_rng(0),
                                   Budget(2.0))
        if not scene.trajectory_valid(free):
            break
    else:
        pytest.fail("no generated problem where the free correction collides")
    output, _, message = correct_with_obstacles(v, goal, 1e-3, SPCOptions(),
                                                np.random.default_rng(0), Budget(2.0), scene, u)
    assert verify(v, output, goal, 1e-3)[0], message
    assert scene.trajectory_valid(output)
    assert exactly_free(v.system, output, scene_json)


def test_restretching_returns_only_what_it_accepts():
    v, _, goal, scene, _ = blocked_problem("car", 3)
    seen = []

    def accept(output):
        seen.append(output)
        return len(seen) == 3

    output, _ = restretch_to_goal(v, goal, 1e-3, SPCOptions(), np.random.default_rng(1),
                                  Budget(5.0), accept)
    assert output is seen[-1] and len(seen) == 3
    assert same_base_curve(v, output)  # random stretches keep the base curve
    assert len({tuple(np.round(t.durations, 12)) for t in seen}) == 3  # different samples
    assert restretch_to_goal(v, goal, 1e-3, SPCOptions(), np.random.default_rng(1),
                             Budget(5.0, iterations=0), accept) is None
    calls = []
    never = restretch_to_goal(v, goal, 1e-3, SPCOptions(restretch_trials=3),
                              np.random.default_rng(1), Budget(), lambda o: calls.append(o))
    assert never is None and len(calls) == 3  # bounded by trials without a deadline


def test_start_in_collision_fails_with_reason():
    v, u, goal, scene, scene_json = blocked_problem("car", 3)
    scene_json["obstacles"].append({"type": "circle",
                                    "center": list(v.start_fibre.params[:2]), "radius": 0.2})
    result = correct(v, goal, 1e-3, scene=Scene.from_json(scene_json, v.system), original=u)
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
