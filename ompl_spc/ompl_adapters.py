"""OMPL-facing pieces: spaces, propagator, validity checker, goal and path conversions.

The state space is compound (SPEC section 4): component 0 the fibre (``SE2StateSpace`` or
``SE3StateSpace``), component 1 a ``RealVectorStateSpace(2)`` for the base (v, omega).
Controls (a, rho) live in a 2-D ``RealVectorControlSpace``.

Lifetimes with the nanobind bindings of ``ompl`` 2.0.1: an object made in Python and handed
to C++ as a shared pointer (space information, projection, goal) is kept alive by C++ with
its Python attributes, and C++ hands back that same Python object (so
``ss.getSpaceInformation().system`` works); callables (propagator, validity checker) are
held by C++ as well.  No extra references are needed, but nothing C++ holds may refer back
to the space information: such a cycle runs through C++, is never collected and shows up
as "nanobind: leaked" at exit.  That is why the validity checker uses the state space.
"""

from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import control as oc

from .integration import GL_NODES, GL_WEIGHTS, NEEDLE_TURN_PER_STEP, PLANAR_TURN_PER_STEP
from .lie import SE2, SE3
from .trajectory import Trajectory

# Distance weights of the compound space: the fibre dominates nearest-neighbour queries,
# the base (v, omega) still separates states at one pose with different speeds.
FIBRE_WEIGHT = 1.0
BASE_WEIGHT = 0.5
DEFAULT_HALF_WIDTH = 100.0  # position bounds (+-) without a scene
PROPAGATION_STEP = 0.1  # s
MIN_CONTROL_STEPS, MAX_CONTROL_STEPS = 1, 10
EMPTY_BOUNDS_SLACK = 1e-9  # a state space needs low < high: equal limits are widened this much
PROJECTION_CELLS = 20  # OMPL infers cell size = projection bounds extent / 20
MAX_CELL_SIZE = 1.0  # so large or default bounds still give KPIECE1/EST a useful grid

_TWO_PI = 2.0 * math.pi
_NODES = tuple(zip(GL_NODES.tolist(), GL_WEIGHTS.tolist(), strict=True))


def _wrap(angle):
    """Angle in [-pi, pi) (plain float, as OMPL's SO(2) expects)."""
    return (angle + math.pi) % _TWO_PI - math.pi


def _is_planar(system):
    return system.group is SE2


def _real_bounds(low, high, widen=True):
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


def _position_bounds(system, scene):
    dim = 2 if _is_planar(system) else 3
    if scene is None:
        return np.full(dim, -DEFAULT_HALF_WIDTH), np.full(dim, DEFAULT_HALF_WIDTH)
    return np.asarray(scene.bounds_low, float), np.asarray(scene.bounds_high, float)


class FibreProjection(ob.ProjectionEvaluator):
    """Fibre position (x, y, and z for SE(3)): the grid KPIECE1 and EST need."""

    def __init__(self, space, low, high):
        super().__init__(space)
        self._dim = len(low)
        # cell sizes are inferred from these bounds (extent / 20): cap the cells at 1 m
        extent = np.minimum(np.asarray(high) - np.asarray(low), PROJECTION_CELLS * MAX_CELL_SIZE)
        self.setBounds(_real_bounds(low, np.asarray(low) + extent))

    def getDimension(self):
        return self._dim

    def project(self, state, projection):
        fibre = state[0]
        projection[0] = fibre.getX()
        projection[1] = fibre.getY()
        if self._dim == 3:
            projection[2] = fibre.getZ()


def make_state_space(system, scene=None):
    """Compound space (fibre, base) with bounds from the scene and the system's limits.

    Weights ``FIBRE_WEIGHT`` and ``BASE_WEIGHT``; the default projection is the fibre
    position (C++ keeps the projection alive).
    """
    low, high = _position_bounds(system, scene)
    fibre = ob.SE2StateSpace() if _is_planar(system) else ob.SE3StateSpace()
    fibre.setBounds(_real_bounds(low, high))
    base = ob.RealVectorStateSpace(2)
    base.setBounds(_real_bounds(*system.limits.base_bounds()))
    space = ob.CompoundStateSpace()
    space.addSubspace(fibre, FIBRE_WEIGHT)
    space.addSubspace(base, BASE_WEIGHT)
    space.registerDefaultProjection(FibreProjection(space, low, high))
    return space


def make_control_space(system, state_space):
    """2-D control space (a, rho) bounded by the system's limits."""
    controls = oc.RealVectorControlSpace(state_space, 2)
    controls.setBounds(_real_bounds(*system.limits.control_bounds(), widen=False))
    return controls


# --- conversions ---------------------------------------------------------------------------
def state_to_fibre_base(system, state):
    """(fibre element, base array (v, omega)) of an OMPL compound state."""
    fibre, base = state[0], state[1]
    if _is_planar(system):
        element = SE2(np.array([fibre.getX(), fibre.getY(), fibre.getYaw()]))
    else:
        r = fibre.rotation()
        element = SE3.from_quaternion([r.w, r.x, r.y, r.z],
                                      [fibre.getX(), fibre.getY(), fibre.getZ()])
    return element, np.array([base[0], base[1]])


def fibre_base_to_state(system, fibre, base, state):
    """Write a single fibre element and base (v, omega) into an allocated OMPL state."""
    out = state[0]
    if _is_planar(system):
        x, y, theta = np.reshape(fibre.params, 3).tolist()
        out.setXY(x, y)
        out.setYaw(_wrap(theta))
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


# --- propagation ---------------------------------------------------------------------------
def make_propagator(system):
    """``propagate(start, control, duration, result)`` integrating exactly ``duration``.

    OMPL propagates in place (``start`` is ``result``) for multi-step motions, so the start
    is read completely before the result is written.
    """
    if _is_planar(system):
        return _planar_propagator(system.turn_with_speed)
    return _needle_propagator(system.curvature)


def _planar_propagator(turn_with_speed):
    """Car/segway in plain float math: the same composite Gauss-Legendre rule, sub-step count
    and heading polynomial as ``integration.PlanarPieces`` (about 10x faster on one piece)."""
    cos, sin, ceil = math.cos, math.sin, math.ceil
    nodes = _NODES
    step_turn = PLANAR_TURN_PER_STEP

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        x, y, theta = fibre.getX(), fibre.getY(), fibre.getYaw()
        v0, w0 = base[0], base[1]
        a, rho = control[0], control[1]
        d = duration
        v1, w1 = v0 + a * d, w0 + rho * d
        rate = max(abs(w0), abs(w1))
        if turn_with_speed:  # theta' = omega v
            rate *= max(abs(v0), abs(v1))
            c1, c2, c3 = w0 * v0, 0.5 * (w0 * a + rho * v0), rho * a / 3.0
        else:  # theta' = omega
            c1, c2, c3 = w0, 0.5 * rho, 0.0
        n = max(1, ceil(rate * d / step_turn))
        h = d / n
        ix = iy = 0.0
        for k in range(n):
            for node, weight in nodes:
                tau = h * (k + node)
                phi = tau * (c1 + tau * (c2 + tau * c3))
                wt = (v0 + a * tau) * (h * weight)
                ix += cos(phi) * wt
                iy += sin(phi) * wt
        turn = d * (c1 + d * (c2 + d * c3))
        ct, st = cos(theta), sin(theta)
        out = result[0]
        out.setXY(x + ct * ix - st * iy, y + st * ix + ct * iy)
        out.setYaw(_wrap(theta + turn))
        b = result[1]
        b[0], b[1] = v1, w1

    return propagate


def _needle_propagator(curvature):
    """Needle in plain float math: the 6th-order Magnus step, sub-step count and stretch-free
    coefficients of ``integration.NeedlePieces``, composed by quaternions (about 20x faster
    than the batched version on one piece)."""
    k = curvature
    sqrt, ceil, hypot = math.sqrt, math.ceil, math.hypot
    step_turn = NEEDLE_TURN_PER_STEP

    def propagate(start, control, duration, result):
        fibre, base = start[0], start[1]
        r = fibre.rotation()
        qw, qx, qy, qz = r.w, r.x, r.y, r.z
        px, py, pz = fibre.getX(), fibre.getY(), fibre.getZ()
        v0, w0 = base[0], base[1]
        a, rho = control[0], control[1]
        d = duration
        v1, w1 = v0 + a * d, w0 + rho * d
        rate = max(hypot(k * v0, w0), hypot(k * v1, w1)) + max(abs(v0), abs(v1))
        rate += sqrt(abs(rho) + k * abs(a))  # as integration.needle_substeps
        n = max(1, ceil(rate * d / step_turn))
        h = d / n
        hh = h * h
        a2 = (0.0, 0.0, hh * a, hh * k * a, 0.0, hh * rho)  # h^2 times the twist's rate
        norm = sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
        for i in range(n):
            tau = h * (i + 0.5)
            v = v0 + a * tau
            a1 = (0.0, 0.0, h * v, h * k * v, 0.0, h * (w0 + rho * tau))
            (sw, sx, sy, sz), (tx, ty, tz) = _se3_exp(_magnus(a1, a2))
            # p += R(q) t, then q = q s
            cx, cy, cz = qy * tz - qz * ty, qz * tx - qx * tz, qx * ty - qy * tx
            px += tx + 2.0 * (qw * cx + qy * cz - qz * cy)
            py += ty + 2.0 * (qw * cy + qz * cx - qx * cz)
            pz += tz + 2.0 * (qw * cz + qx * cy - qy * cx)
            qw, qx, qy, qz = (qw * sw - qx * sx - qy * sy - qz * sz,
                              qw * sx + qx * sw + qy * sz - qz * sy,
                              qw * sy - qx * sz + qy * sw + qz * sx,
                              qw * sz + qx * sy - qy * sx + qz * sw)
        norm = sqrt(qw * qw + qx * qx + qy * qy + qz * qz)  # OMPL checks |q| = 1 to 1e-9
        out = result[0]
        out.setXYZ(px, py, pz)
        q = out.rotation()
        q.w, q.x, q.y, q.z = qw / norm, qx / norm, qy / norm, qz / norm
        b = result[1]
        b[0], b[1] = v1, w1

    return propagate


def _bracket(xi, eta):
    """se(3) bracket of 6-tuples (as ``SE3.bracket``)."""
    v1x, v1y, v1z, w1x, w1y, w1z = xi
    v2x, v2y, v2z, w2x, w2y, w2z = eta
    return (w1y * v2z - w1z * v2y - w2y * v1z + w2z * v1y,
            w1z * v2x - w1x * v2z - w2z * v1x + w2x * v1z,
            w1x * v2y - w1y * v2x - w2x * v1y + w2y * v1x,
            w1y * w2z - w1z * w2y, w1z * w2x - w1x * w2z, w1x * w2y - w1y * w2x)


def _magnus(a1, a2):
    """Omega at c = 1 of ``NeedlePieces``: B1 + ... + B5 written out."""
    c1 = _bracket(a2, a1)
    c2 = tuple(-t / 60.0 for t in _bracket(c1, a1))
    return [p - (q + t) / 12.0 + (r + s) / 240.0 for p, q, r, s, t in
            zip(a1, c1, _bracket(a2, c1), _bracket(c2, c1), _bracket(c2, a1), strict=True)]


def _se3_exp(twist):
    """(unit quaternion, translation) of exp(twist), with the series of ``lie.SE3.exp``."""
    vx, vy, vz, wx, wy, wz = twist
    t2 = wx * wx + wy * wy + wz * wz
    t = math.sqrt(t2)
    if t < 1e-4:
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        half_sinc = 0.5 - t2 / 48.0  # sin(t/2) / t
    else:
        b = (1.0 - math.cos(t)) / t2
        half_sinc = math.sin(0.5 * t) / t
    c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 if t < 1e-2 else (t - math.sin(t)) / (t2 * t)
    cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx  # w x v
    dx, dy, dz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx  # w x (w x v)
    return ((math.cos(0.5 * t), half_sinc * wx, half_sinc * wy, half_sinc * wz),
            (vx + b * cx + c * dx, vy + b * cy + c * dy, vz + b * cz + c * dz))


# --- validity ------------------------------------------------------------------------------
def make_validity_checker(si, system, scene):
    """``is_valid(state)``: inside the space's bounds and, with a scene, collision free.

    Bounds are checked on the state space, not on ``si``: C++ holds this callable, and a
    reference from it to ``si`` would be a cycle through C++ that is never collected.
    """
    within = si.getStateSpace().satisfiesBounds
    if scene is None:
        return within
    valid = scene.valid

    def is_valid(state):
        return bool(within(state)) and bool(np.all(valid(state_to_fibre_base(system, state)[0])))

    return is_valid


class SystemSpaceInformation(oc.SpaceInformation):
    """Control space information of one system and scene, ready for any control planner.

    Carries ``system`` and ``scene`` so that SPC and RRT-Correct can work from
    ``ss.getSpaceInformation()`` alone; propagation step ``PROPAGATION_STEP``, control
    durations of ``MIN_CONTROL_STEPS`` to ``MAX_CONTROL_STEPS`` steps.
    """

    def __init__(self, system, scene=None):
        space = make_state_space(system, scene)
        super().__init__(space, make_control_space(system, space))
        self.system = system
        self.scene = scene
        self.setStatePropagator(make_propagator(system))
        self.setStateValidityChecker(make_validity_checker(self, system, scene))
        self.setPropagationStepSize(PROPAGATION_STEP)
        self.setMinMaxControlDuration(MIN_CONTROL_STEPS, MAX_CONTROL_STEPS)


def system_of(si):
    """The ``System`` behind a space information made by ``SystemSpaceInformation``."""
    system = getattr(si, "system", None)
    if system is None:
        raise TypeError("space information was not made by ompl_spc (use "
                        "Problem.simple_setup() or SystemSpaceInformation)")
    return system


# --- goal ----------------------------------------------------------------------------------
class GoalRegion(ob.GoalSampleableRegion):
    """Goal state with threshold ``tolerance`` (goal bias for C++ planners).

    ``distanceGoal`` is the largest of: position error, orientation error (rad), |dv| and
    |domega|.  So ``isSatisfied`` (distance <= threshold) is exactly the planning problem's
    success test of SPEC section 2.
    """

    def __init__(self, si, system, fibre, base, tolerance):
        super().__init__(si)
        self.setThreshold(float(tolerance))
        self.system = system
        self.fibre = fibre
        self.base = np.asarray(base, float).reshape(2)
        self.errors = _error_function(system, fibre, self.base)

    def distanceGoal(self, state):
        return max(self.errors(state))

    def sampleGoal(self, state):
        fibre_base_to_state(self.system, self.fibre, self.base, state)

    def maxSampleCount(self):
        return 1


def _error_function(system, fibre, base):
    """``errors(state) -> (position, orientation, |dv|, |domega|)`` in plain float math."""
    gv, gw = base.tolist()
    if _is_planar(system):
        gx, gy, gt = np.reshape(fibre.params, 3).tolist()

        def errors(state):
            f, b = state[0], state[1]
            return (math.hypot(f.getX() - gx, f.getY() - gy), abs(_wrap(f.getYaw() - gt)),
                    abs(b[0] - gv), abs(b[1] - gw))

        return errors
    px, py, pz = np.reshape(fibre.translation, 3).tolist()
    qw, qx, qy, qz = np.reshape(fibre.quaternion(), 4).tolist()

    def errors(state):
        f, b = state[0], state[1]
        r = f.rotation()
        w, x, y, z = r.w, r.x, r.y, r.z
        # conj(goal) * q: the angle is 2 atan2(|vector|, |scalar|), precise near 0
        scalar = qw * w + qx * x + qy * y + qz * z
        vx = qw * x - w * qx - (qy * z - qz * y)
        vy = qw * y - w * qy - (qz * x - qx * z)
        vz = qw * z - w * qz - (qx * y - qy * x)
        angle = 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(scalar))
        position = math.sqrt((f.getX() - px) ** 2 + (f.getY() - py) ** 2 + (f.getZ() - pz) ** 2)
        return position, angle, abs(b[0] - gv), abs(b[1] - gw)

    return errors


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
