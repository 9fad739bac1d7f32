"""OMPL spaces for a system, and conversions between OMPL states and paths and ours.

The state space is compound (SPEC section 4): component 0 the fibre, in the OMPL space of
its group (``SE2StateSpace``, ``SE3StateSpace``, ``SO3StateSpace`` or
``RealVectorStateSpace(n)``), component 1 a ``RealVectorStateSpace(m)`` for the base.  A
system without a base (first order, SPEC section 6: the kinematic car, the unicycle) has
the fibre space alone as its state space, no zero-dimensional component: every reader and
writer here takes both layouts (``fibre_part``, ``base_part``).  Controls live in a
k-dimensional ``RealVectorControlSpace`` (k = m in the paper's form).  One small adapter
class per group (``FIBRE_SPACES``) knows its OMPL space; nothing else here depends on the
group.
"""

from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import control as oc

from ..core.lie import R2, R3, SE2, SE3, SO3
from ..core.trajectory import Trajectory

# Distance weights of the compound space: the fibre dominates nearest-neighbour queries,
# the base still separates states at one pose with different speeds.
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


# --- one adapter per group ----------------------------------------------------------------
class _SE2Space:
    group = SE2

    @staticmethod
    def make(low, high):
        space = ob.SE2StateSpace()
        space.setBounds(real_bounds(low, high))
        return space

    @staticmethod
    def floats(s):
        return (s.getX(), s.getY()), (s.getYaw(),)

    @staticmethod
    def write(element, s):
        x, y, theta = np.reshape(element.params, 3).tolist()
        s.setXY(x, y)
        s.setYaw(wrap(theta))

    @staticmethod
    def element(position, rotation):
        return SE2(np.array([*position, *rotation]))

    projection_dim = 2
    projection_bounds = None  # the position bounds

    @staticmethod
    def project(s, out):
        out[0], out[1] = s.getX(), s.getY()


def _quaternion(q):
    return q.w, q.x, q.y, q.z


def _set_quaternion(q, values):
    q.w, q.x, q.y, q.z = values


def _rotation_vector(w, x, y, z):
    """Rotation vector of a unit quaternion (plain floats)."""
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 * math.atan2(s, w) / s if s > 1e-12 else 2.0
    return x * scale, y * scale, z * scale


class _SE3Space:
    group = SE3

    @staticmethod
    def make(low, high):
        space = ob.SE3StateSpace()
        space.setBounds(real_bounds(low, high))
        return space

    @staticmethod
    def floats(s):
        return (s.getX(), s.getY(), s.getZ()), _quaternion(s.rotation())

    @staticmethod
    def write(element, s):
        position, quaternion = element.floats()
        s.setXYZ(*position)
        _set_quaternion(s.rotation(), quaternion)

    @staticmethod
    def element(position, rotation):
        return SE3.from_quaternion(rotation, position)

    projection_dim = 3
    projection_bounds = None

    @staticmethod
    def project(s, out):
        out[0], out[1], out[2] = s.getX(), s.getY(), s.getZ()


class _SO3Space:
    group = SO3

    @staticmethod
    def make(low, high):
        return ob.SO3StateSpace()

    @staticmethod
    def floats(s):
        return (), _quaternion(s)

    @staticmethod
    def write(element, s):
        _set_quaternion(s, element.floats()[1])

    @staticmethod
    def element(position, rotation):
        return SO3.from_quaternion(rotation)

    projection_dim = 3
    projection_bounds = (np.full(3, -math.pi), np.full(3, math.pi))  # rotation vectors

    @staticmethod
    def project(s, out):
        out[0], out[1], out[2] = _rotation_vector(*_quaternion(s))


def _translations(group):
    n = group.dim

    class _RnSpace:
        projection_dim = n
        projection_bounds = None

        @staticmethod
        def make(low, high):
            space = ob.RealVectorStateSpace(n)
            space.setBounds(real_bounds(low, high))
            return space

        @staticmethod
        def floats(s):
            return tuple(s[i] for i in range(n)), ()

        @staticmethod
        def write(element, s):
            for i, value in enumerate(np.reshape(element.translation, n).tolist()):
                s[i] = value

        @staticmethod
        def element(position, rotation):
            return group(np.array(position, dtype=float))

        @staticmethod
        def project(s, out):
            for i in range(n):
                out[i] = s[i]

    _RnSpace.group = group
    return _RnSpace


FIBRE_SPACES = {space.group.name: space for space in
                (_SE2Space, _SE3Space, _SO3Space, _translations(R2), _translations(R3))}


def fibre_space(system):
    """The adapter of a system's group."""
    return FIBRE_SPACES[system.group.name]


class FibreProjection(ob.ProjectionEvaluator):
    """The fibre's position (or, for SO(3), its rotation vector): the grid KPIECE1 and EST
    need."""

    def __init__(self, space, adapter, low, high, compound=True):
        super().__init__(space)
        self._adapter = adapter
        self._compound = compound
        if adapter.projection_bounds is not None:
            low, high = adapter.projection_bounds
        # cell sizes are inferred from these bounds (extent / 20): cap the cells at 1 m
        extent = np.minimum(np.asarray(high) - np.asarray(low), PROJECTION_CELLS * MAX_CELL_SIZE)
        self.setBounds(real_bounds(low, np.asarray(low) + extent))

    def getDimension(self):
        return self._adapter.projection_dim

    def project(self, state, projection):
        self._adapter.project(state[0] if self._compound else state, projection)


def make_state_space(system, low, high):
    """Compound space (fibre, base): positions sampled within [low, high], the base within
    the system's limits; weights ``FIBRE_WEIGHT`` and ``BASE_WEIGHT``; the default
    projection is ``FibreProjection`` (C++ keeps it alive).  Without a base, the fibre's
    space alone."""
    adapter = fibre_space(system)
    if not system.m:
        space = adapter.make(low, high)
        space.registerDefaultProjection(FibreProjection(space, adapter, low, high, False))
        return space
    base = ob.RealVectorStateSpace(system.m)
    base.setBounds(real_bounds(*system.limits.base_bounds()))
    space = ob.CompoundStateSpace()
    space.addSubspace(adapter.make(low, high), FIBRE_WEIGHT)
    space.addSubspace(base, BASE_WEIGHT)
    space.registerDefaultProjection(FibreProjection(space, adapter, low, high))
    return space


def make_control_space(system, state_space):
    """k-dimensional control space bounded by the system's limits (which need not contain 0
    in the general form)."""
    controls = oc.RealVectorControlSpace(state_space, system.k)
    controls.setBounds(real_bounds(*system.limits.control_bounds(), widen=False))
    return controls


# --- states --------------------------------------------------------------------------------
def fibre_part(system, state):
    """The fibre component of an OMPL state (the state itself without a base)."""
    return state[0] if system.m else state


def base_part(system, state):
    """The base component of an OMPL state (None without a base)."""
    return state[1] if system.m else None


def fibre_floats(system, state):
    """(position tuple, rotation tuple) of an OMPL state's fibre, as the group's ``floats``."""
    return fibre_space(system).floats(fibre_part(system, state))


def base_values(system, state) -> np.ndarray:
    if not system.m:
        return np.zeros(0)
    base = state[1]
    return np.array([base[i] for i in range(system.m)])


def state_to_fibre_base(system, state):
    """(fibre element, base array) of an OMPL state (compound, or the fibre alone)."""
    adapter = fibre_space(system)
    return (adapter.element(*adapter.floats(fibre_part(system, state))),
            base_values(system, state))


def fibre_base_to_state(system, fibre, base, state):
    """Write a single fibre element and base into an allocated OMPL state."""
    fibre_space(system).write(fibre, fibre_part(system, state))
    if system.m:
        out = state[1]
        for i, value in enumerate(np.reshape(base, system.m).tolist()):
            out[i] = float(value)
    return state


def control_values(system, control):
    """The controls of an OMPL control, as an array (k,)."""
    return np.array([control[i] for i in range(system.k)])


# --- paths ---------------------------------------------------------------------------------
def path_to_trajectory(system, path) -> Trajectory:
    """A ``Trajectory`` with the path's start state, controls and durations.

    The intermediate states of the path are not used: the trajectory re-integrates them.
    """
    fibre, base = state_to_fibre_base(system, path.getState(0))
    controls = [control_values(system, c) for c in path.getControls()]
    return Trajectory.create(system, fibre, base, np.reshape(controls, (-1, system.k)),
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
        for k, value in enumerate(trajectory.controls[i].tolist()):
            control[k] = value
        path.append(state, control, float(trajectory.durations[i]))
    return path
