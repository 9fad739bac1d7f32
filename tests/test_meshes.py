"""Mesh obstacles and robots, robots of several parts: the same answers as the primitives
they stand for, at any height, conservative distances, paths relative to the problem file,
bad mesh files refused naming the field."""

import json
import os

import numpy as np
import pytest
import trimesh
from conftest import python

from ompl_spc.core.errors import InputError
from ompl_spc.core.geometry import Scene, Shape, load_mesh
from ompl_spc.core.lie import SE2
from ompl_spc.core.registry import make_system
from ompl_spc.core.trajectory import Trajectory
from ompl_spc.formats import parse_scene

CAR = make_system("car")
BOUNDS = {"low": [-5, -5], "high": [5, 5]}
ROBOTS = [{"type": "box", "size": [0.6, 0.3]}, {"type": "circle", "radius": 0.3},
          {"type": "point"}]


def random_boxes(rng, count=8):
    return [([*rng.uniform(-4, 4, 2)], [*rng.uniform(0.3, 1.5, 2)], float(rng.uniform(-3, 3)))
            for _ in range(count)]


def twin_scenes(tmp_path, robot, rng, heights=(0.35, 1.35, 2.35, -3.0)):
    """A scene of box obstacles, and the same boxes as mesh files at various heights (a
    planar scene's prisms go through every height)."""
    prims, meshes = [], []
    for i, (centre, size, yaw) in enumerate(random_boxes(rng)):
        prims.append({"type": "box", "center": centre, "size": size, "yaw": yaw})
        trimesh.creation.box((*size, 0.7)).export(tmp_path / f"b{i}.stl")
        meshes.append({"type": "mesh", "file": str(tmp_path / f"b{i}.stl"),
                       "pose": {"position": [*centre, heights[i % len(heights)]],
                                "orientation": [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]}})
    return (parse_scene({"bounds": BOUNDS, "robot": robot, "obstacles": prims}, CAR),
            parse_scene({"bounds": BOUNDS, "robot": robot, "obstacles": meshes}, CAR))


def poses(rng, n):
    return SE2(np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n),
                                rng.uniform(-3, 3, n)]))


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r["type"])
def test_mesh_obstacles_answer_as_their_boxes_at_any_height(tmp_path, robot):
    rng = np.random.default_rng(3)
    boxes, meshes = twin_scenes(tmp_path, robot, rng)
    fibre = poses(rng, 1500)
    valid = boxes.valid(fibre)
    assert 0.3 < valid.mean() < 0.97  # both answers occur
    assert np.array_equal(meshes.valid(fibre), valid)
    exact = boxes.distances(fibre)  # closed forms, held against exact geometry in test_scene
    mesh = meshes.distances(fibre)
    assert np.array_equal(mesh <= 0, exact <= 0)
    apart = exact > 0
    assert np.all(mesh[apart] <= exact[apart] + 1e-6)  # conservative (STL stores float32)
    slack = 4e-4 if robot["type"] == "circle" else 1e-6  # a circle's 64-gon prism
    assert np.all(mesh[apart] >= exact[apart] - slack)
    some = fibre[:150]
    assert np.allclose(meshes.clearance(some), boxes.clearance(some), atol=slack)


def test_a_mesh_above_the_plane_or_inside_the_robot_collides(tmp_path):
    """A small cube at height 0.5 (no triangle crossing z = 0), and one wholly inside the
    box robot's prism: solids, not surfaces, decide."""
    trimesh.creation.box((0.1, 0.1, 0.1)).export(tmp_path / "cube.stl")
    for height in (0.5, 7.0):
        scene = parse_scene({"bounds": BOUNDS, "robot": {"type": "box", "size": [1.0, 0.5]},
                             "obstacles": [{"type": "mesh", "file": str(tmp_path / "cube.stl"),
                                            "pose": {"position": [0, 0, height]}}]}, CAR)
        assert not scene.valid(SE2(np.array([0.1, 0.05, 0.3])))
        assert scene.valid(SE2(np.array([1.0, 0.0, 0.0])))
        assert scene.distances(SE2(np.array([1.0, 0.0, 0.0])))[0] == \
            pytest.approx(0.45, abs=1e-6)


def test_first_collision_among_meshes_as_among_boxes(tmp_path):
    rng = np.random.default_rng(8)
    boxes, meshes = twin_scenes(tmp_path, ROBOTS[0], rng)
    from ompl_spc.app.generate import random_trajectory

    found = 0
    for _ in range(12):
        path = random_trajectory(CAR, rng, pieces=8)
        a, b = boxes.first_collision(path), meshes.first_collision(path)
        assert (a is None) == (b is None)
        if a is not None:
            found += 1
            assert b == pytest.approx(a, abs=2e-3)
    assert found >= 2


def test_a_mesh_robot_answers_as_its_box(tmp_path):
    """A box robot as a mesh file, off its file's origin and centred by "origin": "mean"."""
    body = trimesh.creation.box((0.6, 0.3, 0.2))
    body.apply_translation((3.0, -2.0, 0.1))
    body.export(tmp_path / "robot.obj")
    rng = np.random.default_rng(5)
    obstacles = [{"type": "box", "center": c, "size": s, "yaw": y}
                 for c, s, y in random_boxes(rng)] + [{"type": "circle", "center": [2, 2],
                                                       "radius": 0.7}]
    box = parse_scene({"bounds": BOUNDS, "robot": ROBOTS[0], "obstacles": obstacles}, CAR)
    mesh = parse_scene({"bounds": BOUNDS, "obstacles": obstacles,
                        "robot": {"type": "mesh", "file": str(tmp_path / "robot.obj"),
                                  "origin": "mean"}}, CAR)
    fibre = poses(rng, 1500)
    assert np.array_equal(mesh.valid(fibre), box.valid(fibre))
    exact, got = box.distances(fibre), mesh.distances(fibre)
    apart = exact > 0
    assert np.array_equal(got <= 0, exact <= 0)
    assert np.all(got[apart] <= exact[apart] + 1e-9)
    assert np.all(got[apart] >= exact[apart] - 0.7 * (1 / np.cos(np.pi / 64) - 1) - 1e-9)


def test_robot_parts_at_their_frames_and_offsets():
    """A car with a trailer (a part one metre behind, turned by the base's omega): an
    obstacle behind the car meets the trailer only; an offset shifts a part."""
    def frames(z):
        return np.stack([np.full(z.shape[:-1], -1.0), np.zeros(z.shape[:-1]), z[..., 1]],
                        -1)[..., None, :]

    body, trailer = Shape("box", size=[0.6, 0.3]), Shape("box", size=[0.8, 0.3])
    obstacle = Shape("box", center=[-1.0, 0.6], size=[0.4, 0.4])
    scene = Scene([-5, -5], [5, 5], [body, trailer], [obstacle], frames=frames)
    at_rest = np.array([0.0, 0.0])
    turned = np.array([0.0, 1.2])  # the trailer turned into the obstacle
    origin = SE2(np.zeros(3))
    assert scene.valid(origin, at_rest)
    assert not scene.valid(origin, turned)
    assert not scene.valid(SE2(np.array([0.0, 0.5, 0.0])), at_rest)  # trailer on it
    assert Scene([-5, -5], [5, 5], body, [obstacle]).valid(SE2(np.array([0.0, 0.5, 0.0])))
    with pytest.raises(InputError, match="base"):
        scene.valid(origin)
    shifted = Scene([-5, -5], [5, 5], Shape("box", size=[0.6, 0.3], offset=[-1, 0.5, 0]),
                    [obstacle])
    assert not shifted.valid(origin)
    # along a path: driving backwards puts the trailer into a box the car never meets
    path = Trajectory.create(CAR, SE2(np.array([2.0, 0.0, 0.0])), np.array([-0.5, 0.0]),
                             np.zeros((1, 2)), np.array([3.0]))
    wall = Shape("box", center=[-0.2, 0.0], size=[0.2, 2.0])
    both = Scene([-5, -5], [5, 5], [body, trailer], [wall], frames=frames)
    # the trailer's rear (at x - 1.4) reaches the wall's face (x = -0.1) at x = 1.3
    assert both.first_collision(path) == pytest.approx(0.7 / 0.5, abs=1e-3)
    assert Scene([-5, -5], [5, 5], body, [wall]).first_collision(path) is None


def test_mesh_paths_relative_to_the_problem_file(tmp_path, monkeypatch):
    folder = tmp_path / "problems"
    (folder / "worlds").mkdir(parents=True)
    trimesh.creation.box((1, 1, 1)).export(folder / "worlds" / "cube.ply")
    problem = {"system": "car", "start": {"x": 0, "y": 0, "theta": 0, "v": 0, "omega": 0},
               "goal": {"x": 3, "y": 0, "theta": 0, "v": 0, "omega": 0},
               "scene": {"bounds": BOUNDS, "obstacles": [
                   {"type": "mesh", "file": "worlds/cube.ply",
                    "pose": {"position": [0, 2, 0]}}]}}
    (folder / "p.json").write_text(json.dumps(problem))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    import ompl_spc

    loaded = ompl_spc.load_problem(folder / "p.json")
    assert not loaded.scene.valid(SE2(np.array([0.0, 2.0, 0.0])))
    with pytest.raises(InputError, match=r"scene.obstacles\[0\].file.*no such mesh file"):
        ompl_spc.load_problem(problem)  # a dict: relative to the current folder
    monkeypatch.chdir(folder)
    assert ompl_spc.load_problem(problem).scene.obstacles[0].is_mesh


def test_a_file_is_read_once_and_its_bvh_built_once(tmp_path):
    trimesh.creation.box((1, 1, 1)).export(tmp_path / "cube.stl")
    first = load_mesh(tmp_path / "cube.stl", 2.0)
    assert load_mesh(str(tmp_path / "." / "cube.stl"), [2, 2, 2]) is first
    assert first.bvh is first.bvh
    assert np.ptp(first.vertices, axis=0) == pytest.approx([2, 2, 2])
    assert load_mesh(tmp_path / "cube.stl", 1.0) is not first


@pytest.mark.parametrize("content,reason", [
    (None, "no such mesh file"), (b"", "no triangles|cannot read"),
    (b"\x00\xff garbage \x13" * 40, "cannot read|no triangles"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no triangles")], ids=["missing", "empty", "unreadable",
                                                            "no-faces"])
def test_bad_mesh_files_name_the_field(tmp_path, content, reason):
    suffix = ".obj" if content and content.startswith(b"v ") else ".stl"
    path = tmp_path / f"bad{suffix}"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(InputError, match=rf"scene.obstacles\[0\].file: .*({reason})") as err:
        parse_scene({"bounds": BOUNDS, "obstacles": [{"type": "mesh", "file": str(path)}]},
                    CAR, "scene")
    assert "\n" not in str(err.value)


def test_mesh_field_errors():
    for spec, field in [({"type": "mesh"}, "file"), ({"type": "mesh", "file": "x.stl",
                                                      "origin": "centre"}, "origin")]:
        with pytest.raises(InputError, match=field):
            parse_scene({"bounds": BOUNDS, "robot": spec}, CAR)
    with pytest.raises(InputError, match="robot.*2 shapes"):
        parse_scene({"bounds": BOUNDS, "robot": [{"type": "point"}, {"type": "point"}]}, CAR)


def test_core_and_a_box_scene_do_not_import_trimesh():
    code = ("import sys, ompl_spc.core, ompl_spc.formats\n"
            "from ompl_spc.core.registry import make_system\n"
            "from ompl_spc.formats import parse_scene\n"
            "parse_scene({'bounds': {'low': [0, 0], 'high': [1, 1]}, 'obstacles': [{'type': "
            "'box', 'center': [0.5, 0.5], 'size': [0.1, 0.1]}]}, make_system('car'))\n"
            "assert 'trimesh' not in sys.modules and 'collada' not in sys.modules\n")
    proc = python("-c", code, env={"PYTHONPATH": os.pathsep.join(
        filter(None, [str(os.path.dirname(os.path.dirname(__file__))),
                      os.environ.get("PYTHONPATH")]))})
    assert proc.returncode == 0, proc.stderr


def test_a_point_robot_crossing_a_closed_mesh_collides(tmp_path):
    """A needle (a point robot in 3-D) whose arc passes through a slab collides at the
    slab's face, although every state inside the slab is off its triangles (meshes are
    surfaces); the same arc through the slab's hole, and one that stops short, are free."""
    rects = [(-3, -3, 3, -1), (-3, 1, 3, 3), (-3, -1, -1, 1), (1, -1, 3, 1)]  # a 2 m hole
    boxes = []
    for x0, y0, x1, y1 in rects:
        box = trimesh.creation.box((x1 - x0, y1 - y0, 0.3))
        box.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, 2.0))
        boxes.append(box)
    trimesh.util.concatenate(boxes).export(tmp_path / "slab.stl")
    needle = make_system("needle", curvature=0.2)
    scene = parse_scene({"bounds": {"low": [-3, -3, -1], "high": [3, 3, 6]},
                         "robot": {"type": "point"},
                         "obstacles": [{"type": "mesh", "file": str(tmp_path / "slab.stl")}]},
                        needle)
    group = needle.group

    def arc(x, duration):
        start = group.from_quaternion(np.array([1.0, 0, 0, 0]), np.array([x, 0.0, 0.0]))
        return Trajectory.create(needle, start, np.array([1.0, 0.0]), np.zeros((1, 2)),
                                 np.array([duration]))

    through_slab = arc(1.5, 3.0)
    inside = np.real(through_slab.sample(0.01).fibre.translation)[:, 2]
    assert np.any((inside > 1.9) & (inside < 2.1))  # it does pass through the slab
    hit = scene.first_collision(through_slab)
    assert hit is not None and 1.8 < hit < 1.95  # at the slab's lower face, z = 1.85
    assert not scene.trajectory_valid(through_slab)
    assert scene.trajectory_valid(arc(0.0, 3.0))  # through the hole
    assert scene.trajectory_valid(arc(1.5, 1.5))  # stops below the slab
