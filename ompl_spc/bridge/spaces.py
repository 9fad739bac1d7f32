"""OMPL spaces for a system, and conversions between OMPL states and paths and ours.

The state space is compound (SPEC section 4): component 0 the fibre (``SE2StateSpace`` or
``SE3StateSpace``), component 1 a ``RealVectorStateSpace(2)`` for the base (v, omega).
Controls (a, rho) live in a 2-D ``RealVectorControlSpace``.
"""

from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import control as oc

from ..core.lie import SE2, SE3
from ..core.trajectory import Trajectory

# Distance weights of the compound space: the fibre dominates nearest-neighbour queries,
# the base (v, omega) still separates states at one pose with different speeds.
FIBRE_WEIGHT = 1.0
BASE_WEIGHT = 0.5
EMPTY_BOUNDS_SLACK = 1e-9  # a state space needs low < high: equal limits are widened this much
PROJECTION_CELLS = 20  # OMPL infers cell size = projection bounds extent / 20
MAX_CELL_SIZE = 1.0  # so large bounds still give KPIECE1/EST a useful grid

_TWO_PI = 2.0 * math.pi


def wrap(angle):
    """Angle in [-pi, pi) (plain float, as OMPL's SO(2) expects)."""
    return (angle + math.pi) % _TWO_PI - math.pi


def real_bounds(low, high, widen=True):
    """``RealVectorBounds``; a state space rejects zero extent, a control space accepts it."""
    bounds = ob.RealVectorBounds(len(low))
    for i, (lo, hi) in enumerate(zip(low, high, strict=True)):
        lo, hi = float(lo), float(hi)
        if widen and hi <= lo:
            slack = EMPTY_BOUNDS_SLACK * max(1.0, abs(lo))
            lo, hi = lo - slack, hi + slack
        bounds.setLow(i, lo)
        bounds.setHigh(i, hi)
    return bounds


class FibreProjection(ob.ProjectionEvaluator):
    """Fibre position (x, y, and z for SE(3)): the grid KPIECE1 and EST need."""

    def __init__(self, space, low, high):
        super().__init__(space)
        self._dim = len(low)
        # cell sizes are inferred from these bounds (extent / 20): cap the cells at 1 m
        extent = np.minimum(np.asarray(high) - np.asarray(low), PROJECTION_CELLS * MAX_CELL_SIZE)
        self.setBounds(real_bounds(low, np.asarray(low) + extent))

    def getDimension(self):
        return self._dim

    def project(self, state, projection):
        fibre = state[0]
        projection[0] = fibre.getX()
        projection[1] = fibre.getY()
        if self._dim == 3:
            projection[2] = fibre.getZ()


def make_state_space(system, low, high):
    """Compound space (fibre, base): positions sampled within [low, high], the base within
    the system's limits; weights ``FIBRE_WEIGHT`` and ``BASE_WEIGHT``; the default
    projection is the fibre position (C++ keeps the projection alive)."""
    fibre = ob.SE2StateSpace() if system.group is SE2 else ob.SE3StateSpace()
    fibre.setBounds(real_bounds(low, high))
    base = ob.RealVectorStateSpace(2)
    base.setBounds(real_bounds(*system.limits.base_bounds()))
    space = ob.CompoundStateSpace()
    space.addSubspace(fibre, FIBRE_WEIGHT)
    space.addSubspace(base, BASE_WEIGHT)
    space.registerDefaultProjection(FibreProjection(space, low, high))
    return space


def make_control_space(system, state_space):
    """2-D control space (a, rho) bounded by the system's limits."""
    controls = oc.RealVectorControlSpace(state_space, 2)
    controls.setBounds(real_bounds(*system.limits.control_bounds(), widen=False))
    return controls


# --- states --------------------------------------------------------------------------------
def fibre_floats(system, state):
    """(position tuple, theta or unit quaternion (w, x, y, z)) of an OMPL state's fibre."""
    fibre = state[0]
    if system.group is SE2:
        return (fibre.getX(), fibre.getY()), fibre.getYaw()
    r = fibre.rotation()
    return (fibre.getX(), fibre.getY(), fibre.getZ()), (r.w, r.x, r.y, r.z)


def state_to_fibre_base(system, state):
    """(fibre element, base array (v, omega)) of an OMPL compound state."""
    position, rotation = fibre_floats(system, state)
    if system.group is SE2:
        element = SE2(np.array([*position, rotation]))
    else:
        element = SE3.from_quaternion(rotation, position)
    base = state[1]
    return element, np.array([base[0], base[1]])


def fibre_base_to_state(system, fibre, base, state):
    """Write a single fibre element and base (v, omega) into an allocated OMPL state."""
    out = state[0]
    if system.group is SE2:
        x, y, theta = np.reshape(fibre.params, 3).tolist()
        out.setXY(x, y)
        out.setYaw(wrap(theta))
    else:
        out.setXYZ(*np.reshape(fibre.translation, 3).tolist())
        r = out.rotation()
        r.w, r.x, r.y, r.z = np.reshape(fibre.quaternion(), 4).tolist()
    b = state[1]
    b[0], b[1] = float(base[0]), float(base[1])
    return state


def control_values(control):
    """(a, rho) of an OMPL control."""
    return np.array([control[0], control[1]])


# --- paths ---------------------------------------------------------------------------------
def path_to_trajectory(system, path) -> Trajectory:
    """A ``Trajectory`` with the path's start state, controls and durations.

    The intermediate states of the path are not used: the trajectory re-integrates them.
    """
    fibre, base = state_to_fibre_base(system, path.getState(0))
    controls = [control_values(c) for c in path.getControls()]
    return Trajectory.create(system, fibre, base, np.reshape(controls, (-1, 2)),
                             np.array(path.getControlDurations(), dtype=float))


def trajectory_to_path(si, trajectory: Trajectory):
    """An ``oc.PathControl`` through the trajectory's piece boundaries (append copies)."""
    system = trajectory.system
    path = oc.PathControl(si)
    state = si.allocState()
    control = si.allocControl()
    knots, base_knots = trajectory.knots, trajectory.base_knots
    path.append(fibre_base_to_state(system, knots[0], base_knots[0], state))
    for i in range(trajectory.n_pieces):
        fibre_base_to_state(system, knots[i + 1], base_knots[i + 1], state)
        control[0], control[1] = trajectory.controls[i].tolist()
        path.append(state, control, float(trajectory.durations[i]))
    return path
