"""Writes the mesh worlds of ``examples/meshes/`` and the problems that use them.

Every world is walls extruded from rectangles (trimesh boxes, concatenated):

- ``bugtrap`` (COLLADA, OMPL.app style) and ``bugtrap_dynamic_car.cfg``: a dynamic car out
  of a bug trap; ``bugtrap.stl`` the same walls for JSON problems;
- ``maze`` (COLLADA) and ``maze_kinematic_car.cfg``: a kinematic car through a maze;
- ``garage.obj``: a parking garage (pillars and parked cars) for the car;
- ``tissue.stl``: a 3-D tissue volume, two slabs each with a hole for the needle;
- ``car_robot.dae``: the robot of the .cfg files (a 1 x 0.5 x 0.3 m body, off its file's
  origin: OMPL.app centres it on the mean of its vertices);
- ``easy.dae``, ``easy_dynamic_car.cfg``: one wall beside a short drive (the tests' world);
- ``wall-N.stl`` and ``blocks-N.stl``: the car's worlds of ``ompl_spc.app.generate``'s
  ``wall_problem`` (a wall across the plane with one 1 m gap) and ``planning_problem`` (10
  random blocks), seeded, each box a mesh; with ``tissue.stl`` they make the mesh planning
  floors of ``benchmarks/mesh_planning.py`` (four car problems, three needle goals).

The COLLADA files are written as OMPL.app's are, ``Z_UP``, with the planning plane in the
file's (x, z): assimp (and ompl-spc's importer) turn them into the planning frame by
(x, y, z) -> (x, z, -y).  The suite ``examples/suites/meshes/`` holds JSON planning problems
on these worlds.  Run: ``python examples/meshes/make_meshes.py``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import trimesh

from ompl_spc.app import generate

HERE = Path(__file__).resolve().parent
SUITE = HERE.parent / "suites" / "meshes"
HEIGHT = 1.0  # m, walls of the planar worlds
TO_FILE = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # plan -> file


def walls(rectangles, height=HEIGHT, base=0.0):
    """Boxes ((x0, y0, x1, y1) in the plane) extruded from ``base`` up by ``height``."""
    boxes = []
    for x0, y0, x1, y1 in rectangles:
        box = trimesh.creation.box((x1 - x0, y1 - y0, height))
        box.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, base + height / 2))
        boxes.append(box)
    return trimesh.util.concatenate(boxes)


def write_collada(mesh, path):
    """``mesh`` (planning frame) as an OMPL.app-style COLLADA file: Z_UP, plane in (x, z)."""
    placed = mesh.copy()
    placed.apply_transform(TO_FILE)
    text = trimesh.exchange.dae.export_collada(placed).decode()
    text = re.sub(r"<(created|modified)>[^<]*<", r"<\1>2024-01-01T00:00:00<", text)  # same bytes
    text = re.sub(r'(id|name|url|source|symbol|target)="#?[0-9a-f]{32}', _stable, text)
    path.write_text(text.replace("<up_axis>Y_UP</up_axis>", "<up_axis>Z_UP</up_axis>"))


def _stable(match):
    """trimesh names its one material by a random id: the same name every run."""
    return match.group(0)[:-32] + "material0"


BUGTRAP = [(-6, -6, 6, -5), (-6, 5, 6, 6), (-6, -6, -5, 6),  # bottom, top, back
           (5, -6, 6, -2.5), (5, 2.5, 6, 6)]  # the mouth, 5 m wide, facing +x
MAZE = [(-20, -20, 20, -19), (-20, 19, 20, 20), (-20, -20, -19, 20), (19, -20, 20, 20),
        (-10, -19, -9, 8), (0, -8, 1, 19), (10, -19, 11, 8)]
GARAGE_PILLARS = [(x, y, x + 0.6, y + 0.6) for x in (-6, 0, 6) for y in (-3.3, 2.7)]
GARAGE_CARS = [(-8.5, 4, -6.7, 7.5), (-4.0, 4, -2.2, 7.5), (1.6, 4, 3.4, 7.5),
               (-8.5, -7.5, -6.7, -4), (1.6, -7.5, 3.4, -4), (4.2, -7.5, 6.0, -4)]
GARAGE_WALLS = [(-10, -8, 10, -7.5), (-10, 7.5, 10, 8), (-10, -8, -9.5, 8), (9.5, -8, 10, 8)]


CAR_SEEDS = {"wall": (1, 2), "blocks": (1, 2)}  # seeds of the car's mesh worlds
NEEDLE_GOALS = ([0.3, 0.2, 5.0], [-0.4, 0.5, 5.2], [0.8, -0.3, 4.8])  # beyond both slabs


def boxes_mesh(obstacles, height=HEIGHT):
    """Box obstacles of a planar scene (JSON: centre, size, yaw) as one mesh, ``height``
    tall from z = 0."""
    parts = []
    for box in obstacles:
        part = trimesh.creation.box((*box["size"], height))
        yaw = box.get("yaw", 0.0)
        turn = trimesh.transformations.rotation_matrix(yaw, (0, 0, 1))
        turn[:3, 3] = (*box["center"], height / 2)
        part.apply_transform(turn)
        parts.append(part)
    return trimesh.util.concatenate(parts)


def car_mesh_problems():
    """The generated car problems with their boxes written as one STL each."""
    makers = {"wall": generate.wall_problem, "blocks": generate.planning_problem}
    for kind, seeds in CAR_SEEDS.items():
        for seed in seeds:
            record = makers[kind](np.random.default_rng(seed))
            boxes_mesh(record["scene"]["obstacles"]).export(HERE / f"{kind}-{seed}.stl")
            scene = {**record["scene"], "obstacles": [mesh(f"{kind}-{seed}.stl")]}
            problem(f"{kind}-{seed}-car", "car", scene, record["start"], record["goal"],
                    record["tolerance"])


def tissue():
    """Two slabs across the needle's way (z = 2 and 4), each with a 2 m square hole."""
    slabs = []
    for z, (hx, hy) in ((2.0, (0.0, 0.0)), (4.0, (0.3, 0.2))):
        h = 1.0  # half the hole
        rects = [(-3, -3, 3, hy - h), (-3, hy + h, 3, 3), (-3, hy - h, hx - h, hy + h),
                 (hx + h, hy - h, 3, hy + h)]
        slabs.append(walls(rects, height=0.3, base=z - 0.15))
    return trimesh.util.concatenate(slabs)


def cfg(name, world, start, goal, volume, control, threshold=None, planners=("rrt", "kpiece",
                                                                              "sst")):
    lines = ["[problem]", f"name={name}", "robot=car_robot.dae", f"world={world}",
             *(f"start.{k}={v}" for k, v in zip("x y theta".split(), start)),
             *(f"goal.{k}={v}" for k, v in zip("x y theta".split(), goal)),
             f"volume.min.x={volume[0]}", f"volume.min.y={volume[1]}",
             f"volume.max.x={volume[2]}", f"volume.max.y={volume[3]}", f"control={control}",
             *([f"threshold={threshold}"] if threshold is not None else []), "",
             "[benchmark]", "time_limit=30.0", "mem_limit=1000.0", "run_count=3", "",
             "[planner]", *(f"{p}=" for p in planners), ""]
    (HERE / f"{name}.cfg").write_text("\n".join(lines))


def problem(name, system, scene, start, goal, tolerance=0.01, params=None):
    SUITE.mkdir(parents=True, exist_ok=True)
    out = {"system": system, **({"params": params} if params else {}), "scene": scene,
           "start": start, "goal": goal, "tolerance": tolerance}
    (SUITE / f"{name}.json").write_text(json.dumps(out, indent=1) + "\n")


def mesh(file, **extra):
    return {"type": "mesh", "file": f"../../meshes/{file}", **extra}


def main():
    robot = trimesh.creation.box((1.0, 0.5, 0.3))
    robot.apply_translation((2.0, 3.0, 0.15))  # off the file's origin, as OMPL.app's are
    write_collada(robot, HERE / "car_robot.dae")
    write_collada(walls(BUGTRAP), HERE / "bugtrap.dae")
    walls(BUGTRAP).export(HERE / "bugtrap.stl")
    write_collada(walls(MAZE), HERE / "maze.dae")
    write_collada(walls([(2, 2, 4, 3)]), HERE / "easy.dae")
    trimesh.util.concatenate([walls(GARAGE_WALLS), walls(GARAGE_PILLARS, height=3.0),
                              walls(GARAGE_CARS, height=1.4)]).export(HERE / "garage.obj")
    tissue().export(HERE / "tissue.stl")

    cfg("bugtrap_dynamic_car", "bugtrap.dae", (0, 0, 0), (12, 0, 0), (-15, -15, 15, 15),
        "dynamic_car", threshold=0.01)
    cfg("maze_kinematic_car", "maze.dae", (-15, -15, 1.5708), (15, -15, -1.5708),
        (-20, -20, 20, 20), "kinematic_car", threshold=0.01)
    cfg("easy_dynamic_car", "easy.dae", (0, 0, 0), (4, 0, 0), (-3, -3, 8, 3), "dynamic_car",
        threshold=0.01)

    car_robot = {"type": "box", "size": [0.8, 0.4]}
    problem("bugtrap-car", "car", {"bounds": {"low": [-15, -15], "high": [15, 15]},
                                   "robot": car_robot, "obstacles": [mesh("bugtrap.stl")]},
            {"x": 0.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0},
            {"x": 11.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0})
    problem("garage-car", "car", {"bounds": {"low": [-9.5, -7.5], "high": [9.5, 7.5]},
                                  "robot": car_robot, "obstacles": [mesh("garage.obj")]},
            {"x": -7.0, "y": 0.0, "theta": 0.0, "v": 0.0, "omega": 0.0},
            {"x": -3.1, "y": -5.5, "theta": -1.5708, "v": 0.0, "omega": 0.0})
    car_mesh_problems()
    for i, goal in enumerate(NEEDLE_GOALS, 1):
        problem(f"tissue-{i}-needle", "needle",
                {"bounds": {"low": [-3, -3, -1], "high": [3, 3, 6]}, "robot": {"type": "point"},
                 "obstacles": [mesh("tissue.stl")]},
                {"position": [0.0, 0.0, 0.0], "orientation": [1.0, 0.0, 0.0, 0.0], "v": 1.0,
                 "omega": 0.0}, {"position": goal}, params={"curvature": 0.2})


if __name__ == "__main__":
    main()
