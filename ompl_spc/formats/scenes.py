"""Scenes: ``{"bounds": {"low", "high"}, "robot": SHAPE or [SHAPE, ...], "obstacles":
[SHAPE, ...]}``.

A system whose group has a 2-D position (SE2, R2) takes 2-D scenes, one with a 3-D
position (SE3, R3) 3-D scenes; SO3 has no position and no scene.  A box robot needs an
orientation (SE2); an R2 robot is a point or a circle, an R3 robot a point or a sphere, or
any of them a mesh.  A mesh is ``{"type": "mesh", "file", "scale", "pose": {"position",
"orientation"}}`` (a robot's also ``"origin"``: ``"mean"``); its ``file`` is relative to
the problem file (``records.resolve_files``, when the file is read) or to the current folder.  A
list of shapes as the robot needs a system with ``frames``; any robot shape may have an
``"offset"``.
"""

from __future__ import annotations

import numpy as np

from ..core import checks
from ..core.errors import InputError
from ..core.geometry import SHAPES, Scene, Shape, load_mesh
from ..core.system import SymmetricSystem

MESH_FIELDS = ("type", "file", "scale", "pose")


def _shape_fields(kind, role, dim):
    """The fields a shape may have: its type, an obstacle's center, and its measures."""
    if kind == "mesh":
        return (*MESH_FIELDS, "origin", "offset") if role == "robot" else MESH_FIELDS
    own = {"point": (), "circle": ("radius",), "sphere": ("radius",), "box": ("size",)}[kind]
    rotation = ("yaw",) if dim == 2 else ("orientation",)
    if role == "robot":
        return ("type", *own, "offset")
    return ("type", "center", *own, *(rotation if kind == "box" else ()))


def robot_types(system: SymmetricSystem):
    """The robot shapes a system's scene may have."""
    return tuple(t for t in SHAPES[system.position_dim]["robot"]
                 if t != "box" or system.group.rotation_dim)


def parse_scene(obj, system: SymmetricSystem, where: str = "scene") -> Scene:
    dim = system.position_dim
    if dim not in SHAPES:
        raise InputError(where, f"{system.group.name} has no position: a {system.name} problem "
                         "cannot have a scene")
    checks.require_object(obj, where)
    checks.reject_unknown(obj, ("bounds", "robot", "obstacles"), where)
    if not isinstance(obj.get("bounds"), dict):
        raise InputError(f"{where}.bounds", "missing or not an object with low and high")
    checks.reject_unknown(obj["bounds"], ("low", "high"), f"{where}.bounds")
    low = np.array(checks.vector(obj["bounds"], "low", dim, f"{where}.bounds"))
    high = np.array(checks.vector(obj["bounds"], "high", dim, f"{where}.bounds"))
    if np.any(low > high):
        i = int(np.argmax(low > high))
        raise InputError(f"{where}.bounds", f"low[{i}] = {low[i]} exceeds high[{i}] = "
                         f"{high[i]}")
    robot = _robot(obj.get("robot", {"type": "point"}), system, f"{where}.robot")
    obstacles = obj.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise InputError(f"{where}.obstacles", "must be a list")
    return Scene(low, high, robot, [_shape(o, dim, SHAPES[dim]["obstacle"], "obstacle",
                                           system.name, f"{where}.obstacles[{i}]")
                                    for i, o in enumerate(obstacles)],
                 frames=system.frames, rest_base=system.limits.rest())


def _robot(spec, system, where):
    """The robot: one shape, or a list of them, one per part of the system's ``frames``."""
    dim, allowed = system.position_dim, robot_types(system)
    if not isinstance(spec, list):
        return _shape(spec, dim, allowed, "robot", system.name, where)
    frames = system.frames
    parts = system.parts
    if len(spec) != parts:
        raise InputError(where, f"a list of {len(spec)} shapes; the {system.name} has "
                         f"{parts} part{'s' * (parts > 1)}"
                         f"{'' if frames is not None else ' (no frames)'}")
    return [_shape(s, dim, allowed, "robot", system.name, f"{where}[{i}]")
            for i, s in enumerate(spec)]


def _shape(spec, dim, allowed, role, system_name, where) -> Shape:
    checks.require_object(spec, where)
    kind = spec.get("type")
    if kind not in allowed:
        raise InputError(f"{where}.type", f"must be one of {', '.join(allowed)} for the "
                         f"{system_name}, got {kind!r}")
    fields = _shape_fields(kind, role, dim)
    checks.reject_unknown(spec, fields, where)
    offset = None
    if "offset" in spec:
        offset = np.array(checks.vector(spec, "offset", 3 if dim == 2 else 7, where))
        if dim == 3 and not np.linalg.norm(offset[3:]) > 1e-9:
            raise InputError(f"{where}.offset", "its quaternion must be non-zero")
    if kind == "mesh":
        return _mesh(spec, dim, role, offset, where)
    center = np.array(checks.vector(spec, "center", dim, where)) if role == "obstacle" else None
    if kind == "point":
        return Shape("point", offset=offset)
    if kind != "box":
        return Shape(kind, center, radius=checks.number(spec, "radius", where, positive=True),
                     offset=offset)
    size = np.array(checks.vector(spec, "size", dim, where, positive=True))
    if "orientation" in fields:
        q = _quaternion(spec, "orientation", where)
        return Shape("box", center, size, orientation=q)
    return Shape("box", center, size, yaw=checks.number(spec, "yaw", where, default=0.0),
                 offset=offset)


def _quaternion(spec, key, where):
    q = np.array(checks.vector(spec, key, 4, where) if key in spec else [1.0, 0.0, 0.0, 0.0])
    if not np.linalg.norm(q) > 1e-9:
        raise InputError(f"{where}.{key}", "quaternion must be non-zero")
    return q / np.linalg.norm(q)


def _mesh(spec, dim, role, offset, where) -> Shape:
    """A mesh shape: the file read (once per file and scale), placed by its ``pose``; a
    robot's ``"origin": "mean"`` moves the mean of its placed vertices (height zeroed in a
    planar scene) to the frame's origin."""
    file = spec.get("file")
    if not isinstance(file, str) or not file:
        raise InputError(f"{where}.file", "must name a mesh file")
    origin = spec.get("origin")
    if origin not in (None, "mean"):
        raise InputError(f"{where}.origin", f"must be \"mean\" (or left out: the file's "
                         f"origin), got {origin!r}")
    scale = spec.get("scale", 1.0)
    if checks.is_number(scale):
        scale = [float(scale)] * 3
    scale = checks.vector({"scale": scale}, "scale", 3, where, positive=True)
    mesh = load_mesh(file, scale, f"{where}.file")
    pose = spec.get("pose", {})
    checks.require_object(pose, f"{where}.pose")
    checks.reject_unknown(pose, ("position", "orientation"), f"{where}.pose")
    position = np.array(checks.vector(pose, "position", 3, f"{where}.pose")
                        if "position" in pose else [0.0, 0.0, 0.0])
    orientation = _quaternion(pose, "orientation", f"{where}.pose")
    if origin == "mean":
        shape = Shape("mesh", position, orientation=orientation, mesh=mesh)
        rot, trans = shape.local_transform(3)
        mean = (mesh.listed @ rot.T + trans).mean(axis=0)
        if dim == 2:
            mean[2] = 0.0
        position = position - mean
    return Shape("mesh", position, orientation=orientation, mesh=mesh, offset=offset)


def scene_json(scene: Scene) -> dict:
    def shape(s: Shape, role):
        out = {"type": s.type}
        if s.is_mesh:
            out.update(file=s.mesh.path, scale=list(s.mesh.scale),
                       pose={"position": s.center.tolist(),
                             "orientation": s.orientation.tolist()})
        elif role == "obstacle":
            out["center"] = s.center.tolist()
        if s.type == "box":
            out["size"] = s.size.tolist()
            if role == "obstacle":
                if scene.dim == 2:
                    out["yaw"] = s.yaw
                else:
                    out["orientation"] = s.orientation.tolist()
        elif s.type not in ("point", "mesh"):
            out["radius"] = s.radius
        if s.offset is not None:
            out["offset"] = s.offset.tolist()
        return out

    robot = [shape(s, "robot") for s in scene.parts]
    return {"bounds": {"low": scene.bounds_low.tolist(), "high": scene.bounds_high.tolist()},
            "robot": robot if isinstance(scene.robot, (list, tuple)) else robot[0],
            "obstacles": [shape(o, "obstacle") for o in scene.obstacles]}
