"""OMPL.app problem files: configparser with repeated keys, COLLADA's Z_UP as assimp's Y_UP,
the robot centred on the mean of its vertices, convert to JSON, plan and benchmark a .cfg,
bad files refused with one line naming the file and the field."""

import json
import shutil

import numpy as np
import pytest
from conftest import EXAMPLES, run

import ompl_spc
from ompl_spc.core.lie import SE2
from ompl_spc.formats.cfg import cfg_benchmark, cfg_problem

MESHES = EXAMPLES / "meshes"
PLANNING = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [2, 0, 0], [3, 1, 1], [0, 1, 0]], float)
DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
 <asset><up_axis>Z_UP</up_axis></asset>
 <library_geometries><geometry id="g" name="g"><mesh>
  <source id="p"><float_array id="pa" count="18">{positions}</float_array>
   <technique_common><accessor source="#pa" count="6" stride="3"><param name="X" type="float"/>
    <param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common>
  </source>
  <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
  <triangles count="2"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2 3 4 5</p>
  </triangles></mesh></geometry></library_geometries>
 <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node>
 </visual_scene></library_visual_scenes>
 <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def write_dae(path, planning):
    """Triangles given in OMPL.app's planning frame, written as a Z_UP file would hold them:
    file (x, y, z) = (x', -z', y'), the inverse of assimp's map."""
    file = np.column_stack([planning[:, 0], -planning[:, 2], planning[:, 1]])
    path.write_text(DAE.format(positions=" ".join(f"{v:g}" for v in file.ravel())))


def write_cfg(folder, control="dynamic_car", extra="", world="world.dae"):
    text = (f"[problem]\nname=test\nrobot=robot.dae\nworld={world}\nstart.x=0\nstart.y=-1\n"
            "start.theta=0\nstart.x=-2\ngoal.x=4\ngoal.y=-2\ngoal.theta=0.5\n"
            "volume.min.x=-5\nvolume.min.y=-5\nvolume.max.x=5\nvolume.max.y=5\n"
            f"control={control}\n{extra}\n[benchmark]\ntime_limit=2.5\nrun_count=4\n"
            "run_count=2\n[planner]\nkpiece=\nsst=\nrrt=\n")
    path = folder / "problem.cfg"
    path.write_text(text)
    return path


@pytest.fixture
def folder(tmp_path):
    write_dae(tmp_path / "robot.dae", PLANNING * 0.2)
    shutil.copy(MESHES / "easy.dae", tmp_path / "world.dae")
    return tmp_path


def test_repeated_keys_the_last_wins_and_defaults(folder):
    problem = cfg_problem(write_cfg(folder))
    assert problem["system"] == "dynamic_car"
    assert problem["start"] == {"x": -2.0, "y": -1.0, "theta": 0.0, "v": 0.0, "phi": 0.0}
    assert problem["goal"] == {"x": 4.0, "y": -2.0, "theta": 0.5, "v": 0.0, "phi": 0.0}
    assert problem["tolerance"] == 1e-6  # OMPL.app's threshold when absent
    assert problem["scene"]["bounds"] == {"low": [-5.0, -5.0], "high": [5.0, 5.0]}
    assert cfg_benchmark(folder / "problem.cfg") == {"time": 2.5, "runs": 2,
                                                     "planners": ["kpiece", "sst", "rrt"]}
    kinematic = cfg_problem(write_cfg(folder, "kinematic_car", "threshold=0.05"))
    assert kinematic["system"] == "kinematic_car" and kinematic["tolerance"] == 0.05
    assert set(kinematic["start"]) == {"x", "y", "theta"}  # a first-order car: no base


def test_collada_axes_and_the_robot_origin(folder):
    """The robot's vertices in the planning frame (assimp's Y_UP), less their mean as the
    file lists them (6 corners, duplicates kept: not the 4 distinct points), height zeroed."""
    problem = ompl_spc.load_problem(cfg_problem(write_cfg(folder)))
    robot = problem.scene.parts[0]
    placed = robot.mesh.placed(*robot.local_transform(2))
    listed = PLANNING * 0.2
    mean = listed.mean(axis=0) * [1, 1, 0]
    assert not np.allclose(mean[:2], np.unique(listed, axis=0).mean(axis=0)[:2])
    distinct = np.unique((listed - mean).round(6), axis=0)  # the file holds float32
    assert np.allclose(np.unique((placed + 0.0).round(6), axis=0), distinct, atol=1e-6)
    # the world: easy.dae's wall spans x 2..4, y 2..3 in the planning frame
    world = problem.scene.obstacles[0]
    corners = world.mesh.placed(world.rotation(3), world.center)
    assert corners.min(axis=0)[:2] == pytest.approx([2, 2])
    assert corners.max(axis=0)[:2] == pytest.approx([4, 3])
    assert not problem.scene.valid(SE2(np.array([3.0, 2.0, 0.0])))  # across its face
    assert problem.scene.valid(SE2(np.array([3.0, 1.0, 0.0])))


def test_convert_writes_a_problem_that_loads_from_anywhere(folder, tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("out")
    code, _, err = run("convert", folder / "problem.cfg" if (folder / "problem.cfg").exists()
                       else write_cfg(folder), "-o", out_dir / "p.json", cwd=out_dir.parent)
    assert code == 0, err
    written = json.loads((out_dir / "p.json").read_text())
    assert not written["scene"]["robot"]["file"].startswith("/")  # relative to the JSON
    problem = ompl_spc.load_problem(out_dir / "p.json")
    assert problem.system.name == "dynamic_car"
    assert problem.tolerance == 1e-6 and problem.scene.obstacles[0].is_mesh
    code, out, _ = run("convert", MESHES / "maze_kinematic_car.cfg")
    assert code == 0 and json.loads(out)["system"] == "kinematic_car"


@pytest.mark.parametrize("change,field", [
    ({"control": "hovercraft"}, "[problem] control"),
    ({"world": None}, "[problem] world"),
    ({"world": "absent.dae"}, "[problem] world"),
    ({"robot_file": b""}, "[problem] robot"),
    ({"robot_file": b"<COLLADA>not a mesh"}, "[problem] robot"),
], ids=["control", "no-world", "missing-world", "empty-robot", "unreadable-robot"])
def test_bad_cfg_one_line_naming_file_and_field(folder, change, field):
    text = write_cfg(folder, change.get("control", "dynamic_car")).read_text()
    if "world" in change:
        text = text.replace("world=world.dae\n", "" if change["world"] is None
                            else f"world={change['world']}\n")
    if "robot_file" in change:
        (folder / "robot.dae").write_bytes(change["robot_file"])
    path = folder / "problem.cfg"
    path.write_text(text)
    for command in ("plan", "convert"):
        code, _, err = run(command, path)
        assert code == 2, err
        assert len(err.strip().splitlines()) == 1 and str(path) in err and field in err, err


def test_benchmark_a_cfg_takes_its_settings_and_skips_unknown_planners(folder, tmp_path):
    """Plumbing only (what runs, what is written), not what the planners find."""
    cfg = write_cfg(folder, extra="threshold=0.01")
    code, out, err = run("benchmark", cfg, "--runs", "1", "--time", "1", "-o",
                         tmp_path / "bench", "-q")
    assert code == 0, err
    assert "[planner] skips sst" in err and len([e for e in err.splitlines() if "skips" in e]) == 1
    runs = [json.loads(line) for line in (tmp_path / "bench" / "runs.jsonl").read_text()
            .splitlines()]
    assert sorted({r["planner"] for r in runs}) == ["kpiece", "rrt", "rrt-correct",
                                                    "rrt-correct-bi"]


@pytest.mark.slow
def test_plan_a_cfg_dynamic_car_finds_an_exact_path(tmp_path):
    """The easy world: one wall beside a 4 m drive from rest to rest, the default planner
    (two trees: most of their iterations grow the backward tree, at no correction); a
    bound on the tree's iterations, not on seconds."""
    code, out, err = run("plan", MESHES / "easy_dynamic_car.cfg", "--seed", "0",
                         "--iterations", "400", "--time", "600", "-q")
    assert code == 0, err
    result = json.loads(out)
    assert result["exact"] and result["collision_free"] and result["goal_error"] <= 0.01


@pytest.mark.parametrize("name, sideways", [("wall-1-car", [0.0, 0.0]),
                                            ("tissue-1-needle", [2.0, 0.0, 0.0])])
def test_the_mesh_suite_problems_load_with_their_meshes(name, sideways):
    """The mesh planning floors' problems (benchmarks/mesh_planning.py): the mesh found next
    to the suite, the start free; the wall blocks the straight way to the goal, the slabs
    block it 2 m beside the holes the straight way goes through."""
    from ompl_spc.app.suites import problems

    problem = ompl_spc.load_problem(dict(problems("meshes"))[name])
    assert problem.scene.obstacles[0].is_mesh
    assert problem.scene.valid(problem.start[0], problem.start[1])
    start = np.real(np.ravel(problem.start[0].translation)) + sideways
    goal = np.real(np.ravel(problem.goal.position)) + sideways
    assert not problem.scene.segment_free(start, goal)
