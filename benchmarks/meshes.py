"""Collision checking among meshes against the same obstacles as boxes, in one run.

The paper's Fig. 10 scenes (``generate.planning_problem``: 10 boxes in 20 x 20 m, a box
car) are checked twice: with their boxes, and with each box a mesh file (its 12 triangles,
written with trimesh, read once through the scene's mesh cache).  Seeded random car paths
through each scene go through ``Scene.first_collision`` in both; the answers must agree
(to the contact precision) and the mesh scenes may take at most ``FLOOR`` times as long
(exit status 1 otherwise).  Both run in the same process, so the ratio holds on any machine.

    python benchmarks/meshes.py [--scenes 5] [--paths 40] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

from ompl_spc.app import generate
from ompl_spc.core.registry import make_system
from ompl_spc.formats import parse_scene

FLOOR = 3.0  # mesh checks may cost at most this many times the box checks


def mesh_twin(scene_json, folder, name):
    """The scene with every box obstacle a mesh file of the same box (as tall as the box
    prism needs to be irrelevant: 1 m, at z = 0)."""
    obstacles = []
    for i, box in enumerate(scene_json["obstacles"]):
        path = Path(folder) / f"{name}-{i}.stl"
        trimesh.creation.box((*box["size"], 1.0)).export(path)
        yaw = box.get("yaw", 0.0)
        obstacles.append({"type": "mesh", "file": str(path),
                          "pose": {"position": [*box["center"], 0.0],
                                   "orientation": [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]}})
    return {**scene_json, "obstacles": obstacles}


def check_all(scene, paths, repeat):
    """(seconds of the fastest repeat, first collision times)."""
    best, found = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        found = [scene.first_collision(p) for p in paths]
        best = min(best, time.perf_counter() - start)
    return best, found


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=5)
    parser.add_argument("--paths", type=int, default=40)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    car = make_system("car")
    boxes = meshes = 0.0
    agree = total = 0
    with tempfile.TemporaryDirectory() as folder:
        for k in range(args.scenes):
            rng = np.random.default_rng(100 + k)
            problem = generate.planning_problem(rng)
            box_scene = parse_scene(problem["scene"], car)
            mesh_scene = parse_scene(mesh_twin(problem["scene"], folder, f"s{k}"), car)
            paths = [generate.random_trajectory(car, rng, pieces=10) for _ in range(args.paths)]
            t_box, hit_box = check_all(box_scene, paths, args.repeat)
            t_mesh, hit_mesh = check_all(mesh_scene, paths, args.repeat)
            boxes, meshes = boxes + t_box, meshes + t_mesh
            for a, b in zip(hit_box, hit_mesh):
                total += 1
                agree += (a is None and b is None) or (a is not None and b is not None
                                                       and abs(a - b) <= 2e-3)
    ratio = meshes / boxes
    print(f"{args.scenes} scenes x {args.paths} paths: boxes {boxes:.3f} s, meshes "
          f"{meshes:.3f} s, ratio {ratio:.2f} (floor {FLOOR:g}); first collisions agree on "
          f"{agree} of {total}")
    return 0 if ratio <= FLOOR and agree == total else 1


if __name__ == "__main__":
    sys.exit(main())
