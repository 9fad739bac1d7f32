"""The FCL side of a scene: each shape as python-fcl geometry, the robot's parts placed,
and distances of pairs that involve a mesh.

A planar scene without meshes is the z = 0 slice of 3-D shapes centred on z = 0: boxes
are slabs ``fcl.Box(l, w, 1)`` and circles ``fcl.Sphere(r)`` (whose z = 0 slice is the
circle, and whose pairs with boxes and spheres FCL solves in closed form; its GJK distance
between a box and an ``fcl.Cylinder`` slab was off by up to 0.16 m).  With a mesh in a
planar scene, every primitive is a solid prism through every height the scene's meshes
reach (``fcl.Box(l, w, H)``, ``fcl.Cylinder(r, H)``, a point a thin box), so that a mesh
at any height meets it.  Solids, not triangle prisms, decide collisions: a mesh entirely
inside a box robot collides with it.  Distances to a mesh are then FCL's: exact for a box
or triangles against triangles; a cylinder's GJK distance is not, so a circle's distance
to a mesh is that of its circumscribed 64-gon prism (a lower bound, within 0.12 % of r).
FCL has no point primitive: a point robot is a sphere (or prism) of radius 1e-9.  Meshes
are surfaces: a mesh robot wholly inside a closed obstacle mesh does not collide with it
(as in FCL and OMPL.app), but a path that crosses a mesh's surface does, a point robot's
too (``Scene.first_collision``).
"""

from __future__ import annotations

import numpy as np

from .closed_form import ClosedForm
from .meshes import prism
from .shapes import POINT_RADIUS, ROUND, Shape

fcl = None  # python-fcl: imported by the first scene (import_fcl), not at start-up


def import_fcl():
    """Binds ``fcl`` on first use: importing python-fcl takes 0.1 s, which a command that
    never builds a scene should not pay."""
    global fcl
    if fcl is None:
        import fcl
    return fcl


def solid(shape: Shape, dim, height):
    """The FCL geometry of ``shape``: the slice form, or with ``height`` a prism that tall."""
    if shape.is_mesh:
        return shape.mesh.bvh
    if height is None or dim == 3:
        if shape.type == "point":
            return fcl.Sphere(POINT_RADIUS)
        if shape.type == "box":
            return fcl.Box(*shape.size, 1.0) if dim == 2 else fcl.Box(*shape.size)
        return fcl.Sphere(shape.radius)  # circle or sphere
    if shape.type == "point":
        return fcl.Box(2 * POINT_RADIUS, 2 * POINT_RADIUS, height)
    if shape.type == "box":
        return fcl.Box(*shape.size, height)
    return fcl.Cylinder(shape.radius, height)


def hull(shape: Shape, dim, height):
    """The geometry whose FCL distance to a mesh is right (see the module's docstring)."""
    if dim == 2 and shape.type == "circle" and height is not None:
        return prism("circle", shape.radius, height).bvh
    return solid(shape, dim, height)


def bounding(shape: Shape, dim):
    """A ball (a disc in a planar scene: prisms are vertical) holding the shape: its centre
    in the shape's part frame (dim,) and radius."""
    rot, trans = shape.local_transform(dim)
    if not shape.is_mesh:
        radius = POINT_RADIUS if shape.type == "point" else shape.radius if \
            shape.type != "box" else float(np.linalg.norm(shape.size)) / 2
        return trans[:dim], radius
    points = shape.mesh.placed(rot, trans)[:, :dim]
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    return centre, float(np.linalg.norm(points - centre, axis=1).max())


class Part:
    """One rigid shape of the robot, placed in frame ``frame`` (0: the fibre's pose; i >= 1:
    the i-th pose of the system's ``frames``), with its FCL objects and, for a primitive,
    the closed-form distances to the primitive obstacles."""

    def __init__(self, shape: Shape, frame, dim, height, primitives):
        self.shape, self.frame, self.dim = shape, frame, dim
        self.rot, self.trans = shape.local_transform(dim)  # shape -> part frame (3-D)
        self.moved = shape.offset is not None or shape.is_mesh
        self.centre, self.radius = bounding(shape, dim)
        # how far its points are from the fibre origin, for how fast they move when it turns
        # (a round part's shape does not change when it turns about its own centre)
        self.reach = float(np.linalg.norm(self.centre)) + \
            (0.0 if shape.type in ROUND else self.radius)
        # a lower bound of the distance, with a slack making it an upper one: a mesh need not
        # hold its centre
        self.slack = self.radius if shape.is_mesh else 0.0
        self.object = fcl.CollisionObject(solid(shape, dim, height))
        self.hull = fcl.CollisionObject(hull(shape, dim, height)) if height is not None \
            else self.object
        self.closed = ClosedForm(dim, Shape("point") if shape.is_mesh else shape, primitives)
        # the distance it moves per sample in first_collision: its smallest half-size
        self.advance = (float(np.min(shape.size)) / 2 if shape.type == "box" else
                        shape.radius if shape.type != "point" and not shape.is_mesh else
                        float(np.min(np.ptp(shape.mesh.vertices, axis=0)[:dim])) / 2
                        if shape.is_mesh else 0.0)

    def place(self, rot, trans):
        """Moves the FCL objects to the shape's pose ``rot`` (3, 3), ``trans`` (3,)."""
        self.object.setRotation(rot)
        self.object.setTranslation(trans)
        if self.hull is not self.object:
            self.hull.setRotation(rot)
            self.hull.setTranslation(trans)

    def posed(self, rot, trans):
        """Batched: the shape's own pose (N, 3, 3), (N, 3) for the part frame's poses, and
        the centre of its bounding ball (N, dim)."""
        centre = trans[:, :self.dim] + np.einsum("nij,j->ni", rot[:, :self.dim, :self.dim],
                                                 self.centre)
        if not self.moved:
            return rot, trans, centre
        return rot @ self.rot, trans + rot @ self.trans, centre


def frame_poses(frames, base, dim):
    """Rotations (N, p, 3, 3) and translations (N, p, 3) of a system's ``frames(base)``."""
    from ..lie import rotation_from_quaternion

    poses = np.asarray(frames(base), dtype=float)
    n, p = poses.shape[:2]
    if dim == 2:
        rot = np.zeros((n, p, 3, 3))
        c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
        rot[..., 0, 0], rot[..., 0, 1], rot[..., 1, 0], rot[..., 1, 1] = c, -s, s, c
        rot[..., 2, 2] = 1.0
        trans = np.concatenate([poses[..., :2], np.zeros((n, p, 1))], axis=-1)
        return rot, trans
    return rotation_from_quaternion(poses[..., 3:]), poses[..., :3]

