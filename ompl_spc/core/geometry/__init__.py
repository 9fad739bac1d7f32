"""Geometry: robot and obstacle shapes (primitives and triangle meshes), scenes, and
collision checking with python-fcl of states and whole trajectories.

``shapes`` (what a shape is), ``meshes`` (mesh files, read by trimesh on first use),
``closed_form`` (primitive distances in NumPy), ``collision`` (shapes as FCL geometry, the
robot's parts), ``scene`` (``Scene``: validity, clearance, first collision).
"""

from .meshes import Mesh, load_mesh
from .scene import Scene
from .shapes import SHAPES, Shape

__all__ = ["SHAPES", "Mesh", "Scene", "Shape", "load_mesh"]
