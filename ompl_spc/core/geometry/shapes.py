"""Robot and obstacle shapes (SPEC sections 2, 6 and 7): primitives and triangle meshes.

A shape is plain data, checked on construction; ``collision`` makes FCL objects of it and
``closed_form`` computes distances between primitives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import checks
from ..errors import InputError
from ..lie import rotation_from_quaternion
from .meshes import Mesh

SHAPES = {  # position dimension -> role -> allowed types (a box robot needs an orientation)
    2: {"robot": ("point", "box", "circle", "mesh"), "obstacle": ("box", "circle", "mesh")},
    3: {"robot": ("point", "sphere", "mesh"), "obstacle": ("box", "sphere", "mesh")},
}
POINT_RADIUS = 1e-9  # FCL has no point: a point robot is a ball (or prism) this small
ROUND = ("circle", "sphere", "point")  # shapes a turn about their centre leaves unchanged


@dataclass(frozen=True, eq=False)
class Shape:
    """A robot or obstacle: ``point``, ``box`` (``size``: length along the heading and width
    in 2-D, three edges in 3-D), ``circle`` or ``sphere`` (``radius``), or ``mesh`` (a
    ``Mesh``, triangles in 3-D whatever the scene).

    Obstacles have a ``center`` and boxes a rotation: ``yaw`` in 2-D, a unit ``orientation``
    quaternion (w, x, y, z) in 3-D.  A mesh obstacle's pose is its ``center`` (3 numbers)
    and ``orientation`` in every scene; a mesh robot's ``center``/``orientation`` place the
    mesh in its part's frame (``formats`` takes a file's ``origin`` off the centre).  A
    robot shape's ``offset`` is its pose in its frame: (x, y, theta) in 2-D, (x, y, z, qw,
    qx, qy, qz) in 3-D; None for centred on the frame's origin.
    """

    type: str
    center: np.ndarray | None = None
    size: np.ndarray | None = None
    radius: float | None = None
    yaw: float = 0.0
    orientation: np.ndarray | None = None
    mesh: Mesh | None = None
    offset: np.ndarray | None = None

    def __post_init__(self):
        """Arguments checked (``InputError`` naming the wrong one); arrays made float."""
        kinds = sorted({k for roles in SHAPES.values() for t in roles.values() for k in t})
        if self.type not in kinds:
            raise InputError("Shape.type", f"must be one of {', '.join(kinds)}, got "
                             f"{self.type!r}")
        for name in ("center", "size", "orientation", "offset"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, vector(value, f"Shape.{name}"))
        if self.type == "box":
            if self.size is None or not np.all(self.size > 0):
                raise InputError("Shape.size", "a box needs edge lengths > 0, got "
                                 f"{None if self.size is None else self.size.tolist()}")
        elif self.type == "mesh":
            checks.instance(self.mesh, Mesh, "Shape.mesh", "a Mesh (geometry.load_mesh)")
        elif self.type != "point" and not (checks.is_number(self.radius) and self.radius > 0):
            raise InputError("Shape.radius", f"a {self.type} needs a radius > 0, got "
                             f"{self.radius!r}")
        checks.finite(self.yaw, "Shape.yaw")
        if self.orientation is not None:
            object.__setattr__(self, "orientation", unit_quaternion(self.orientation,
                                                                    "Shape.orientation"))
        if self.offset is not None and len(self.offset) not in (3, 7):
            raise InputError("Shape.offset", "must be [x, y, theta] (2-D) or [x, y, z, qw, qx, "
                             f"qy, qz] (3-D), got {self.offset.tolist()}")

    @property
    def is_mesh(self) -> bool:
        return self.type == "mesh"

    def rotation(self, dim) -> np.ndarray:
        """The shape's rotation (dim, dim) in its frame (meshes: always 3-D)."""
        if dim == 2 and not self.is_mesh:
            return rot2(self.yaw)
        return rotation_from_quaternion(self.orientation) if self.orientation is not None \
            else np.eye(3)

    def local_transform(self, dim):
        """(R, t) (3-D) from the shape's own coordinates to its part's frame: its ``offset``,
        then, for a mesh, its pose in that frame."""
        rot, trans = offset_transform(self.offset, dim)
        if self.is_mesh:
            center = self.center if self.center is not None else np.zeros(3)
            trans = trans + rot @ center
            rot = rot @ self.rotation(3)
        return rot, trans


def vector(value, name) -> np.ndarray:
    """A 1-D array of finite floats, or ``InputError`` naming ``name``."""
    try:
        out = np.array(value, dtype=float)
    except (TypeError, ValueError):
        out = None
    if out is None or out.ndim != 1 or not np.all(np.isfinite(out)):
        raise InputError(name, f"must be a list of finite numbers, got {value!r}")
    return out


def unit_quaternion(q, name) -> np.ndarray:
    q = vector(q, name)
    norm = float(np.linalg.norm(q))
    if q.shape != (4,) or not norm > 1e-9:
        raise InputError(name, f"must be a non-zero quaternion (w, x, y, z), got {q.tolist()}")
    return q / norm


def rot2(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def offset_transform(offset, dim):
    """(R, t) in 3-D of an ``offset`` ([x, y, theta] or [x, y, z, qw, qx, qy, qz])."""
    rot, trans = np.eye(3), np.zeros(3)
    if offset is None:
        return rot, trans
    if dim == 2:
        rot[:2, :2] = rot2(offset[2])
        trans[:2] = offset[:2]
        return rot, trans
    return rotation_from_quaternion(offset[3:]), offset[:3].copy()


def check_shape(shape, name, role, dim):
    """A ``Shape`` that a ``dim``-D scene can hold in ``role``, with vectors of ``dim``."""
    checks.instance(shape, Shape, name, "a Shape")
    allowed = SHAPES[dim][role]
    if shape.type not in allowed:
        raise InputError(f"{name}.type", f"a {dim}-D scene's {role} is one of "
                         f"{', '.join(allowed)}, got {shape.type!r}")
    if role == "obstacle" and shape.center is None:
        raise InputError(f"{name}.center", "an obstacle needs a center")
    size = 3 if shape.is_mesh else dim
    for field, want in (("center", size), ("size", dim), ("offset", 3 if dim == 2 else 7)):
        value = getattr(shape, field)
        if value is not None and len(value) != want:
            raise InputError(f"{name}.{field}", f"must have {want} numbers in a {dim}-D "
                             f"scene, got {value.tolist()}")
    if role == "obstacle" and shape.offset is not None:
        raise InputError(f"{name}.offset", "only robot shapes have an offset")
