"""Triangle meshes from files (SPEC section 7): STL, OBJ, PLY, OFF, GLB/GLTF and COLLADA
through trimesh (pycollada for ``.dae``), and their python-fcl ``BVHModel``.

trimesh is imported on the first load (it takes 0.2 s, which ``import ompl_spc.core`` and a
scene of boxes should not pay).  Files are read with ``process=False``: the vertices stay as
the file lists them (no merging of duplicates), which is what a robot's mean-of-vertices
origin is defined on.  A file is read once per (resolved path, scale) and process, and its
``BVHModel`` built once per ``Mesh``: every scene that uses the file shares both.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

CIRCLE_SIDES = 64  # a circle prism's polygon (circumscribed: distances to it are lower bounds)


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles: ``vertices`` (V, 3) already scaled, ``faces`` (F, 3) indices; ``path`` the
    file they came from (None when made in memory) and the ``scale`` it was read at;
    ``listed`` the vertices as the file lists them (scaled; a COLLADA file's position
    arrays, duplicates kept, which trimesh merges), for a mean-of-vertices origin."""

    vertices: np.ndarray
    faces: np.ndarray
    path: str | None = None
    scale: tuple = (1.0, 1.0, 1.0)
    listed: np.ndarray | None = None

    def __post_init__(self):
        if self.listed is None:
            object.__setattr__(self, "listed", self.vertices)

    @functools.cached_property
    def bvh(self):
        """The python-fcl ``BVHModel`` of the triangles (built on first use)."""
        import fcl

        model = fcl.BVHModel()
        model.beginModel(len(self.vertices), len(self.faces))
        model.addSubModel(self.vertices, self.faces)
        model.endModel()
        return model

    def placed(self, rot, trans) -> np.ndarray:
        """The vertices moved by the rotation ``rot`` (3, 3) and translation ``trans``."""
        return self.vertices @ np.asarray(rot).T + trans


def load_mesh(path, scale=1.0, field="file") -> Mesh:
    """The triangles of a mesh file at ``scale`` (a number or three); bad input (a missing,
    unreadable or empty file, or one without triangles) raises ``InputError`` naming
    ``field``."""
    path = Path(path)
    factors = np.broadcast_to(np.asarray(scale, dtype=float), (3,))
    if not path.is_file():
        raise InputError(field, f"{path}: no such mesh file")
    return _load(str(path.resolve()), tuple(float(f) for f in factors), field)


@functools.lru_cache(maxsize=64)
def _load(path, scale, field) -> Mesh:
    import trimesh

    try:
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as err:  # a reader's own exception: the file is not a readable mesh
        raise InputError(field, f"{path}: cannot read the mesh ({type(err).__name__}: "
                         f"{err})".replace("\n", " ")) from None
    faces = getattr(loaded, "faces", None)
    if not isinstance(loaded, trimesh.Trimesh) or faces is None or not len(faces):
        raise InputError(field, f"{path}: holds no triangles (empty, or not a triangle mesh)")
    vertices = np.asarray(loaded.vertices, dtype=float) * np.array(scale)
    if not np.all(np.isfinite(vertices)):
        raise InputError(field, f"{path}: has vertices that are not finite numbers")
    listed = _collada_positions(path) * np.array(scale) if path.lower().endswith(".dae") \
        else vertices
    return Mesh(vertices, np.asarray(faces, dtype=np.int64), path, scale, listed)


def _collada_positions(path) -> np.ndarray:
    """A COLLADA file's vertex positions as its geometries list them (placed by the scene's
    nodes), duplicates kept."""
    import collada

    document = collada.Collada(path, ignore=[collada.DaeError])
    arrays = [np.asarray(primitive.vertex, dtype=float).reshape(-1, 3)
              for geometry in document.scene.objects("geometry")
              for primitive in geometry.primitives() if primitive.vertex is not None]
    return np.concatenate(arrays) if arrays else np.empty((0, 3))


def collada_up_axis(path, field="file") -> str:
    """A COLLADA file's ``up_axis`` (``"Y_UP"`` when it names none)."""
    import collada

    try:
        return str(collada.Collada(str(path), ignore=[collada.DaeError]).assetInfo.upaxis)
    except Exception as err:  # pycollada's own exceptions: not a COLLADA file it can read
        raise InputError(field, f"{path}: cannot read the COLLADA file "
                         f"({type(err).__name__})") from None


def prism(kind, size, height) -> Mesh:
    """A vertical prism as triangles, centred on z = 0: a ``box`` of ``size`` (2) or a
    ``circle`` of radius ``size``, circumscribed by a polygon of ``CIRCLE_SIDES`` sides."""
    import trimesh

    if kind == "box":
        made = trimesh.creation.box((*size, height))
    else:
        made = trimesh.creation.cylinder(size / np.cos(np.pi / CIRCLE_SIDES), height,
                                         sections=CIRCLE_SIDES)
    return Mesh(np.asarray(made.vertices, float), np.asarray(made.faces, np.int64))


def footprint(mesh: Mesh, rot, trans) -> np.ndarray:
    """The triangles (T, 3, 2) of a mesh placed by ``rot``, ``trans``, seen from above
    (vertical ones, of no area, left out): filled, they draw what a planar robot at any
    height cannot enter, for figures."""
    corners = mesh.placed(rot, trans)[mesh.faces][..., :2]
    edges = corners[:, 1:] - corners[:, :1]
    area = np.abs(edges[:, 0, 0] * edges[:, 1, 1] - edges[:, 0, 1] * edges[:, 1, 0])
    return corners[area > 1e-12 * max(1.0, float(np.ptp(corners)) ** 2)]
