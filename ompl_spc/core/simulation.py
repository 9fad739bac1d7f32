"""A robot in a disturbed world: the truth integrated with disturbed controls and a model
that differs from the planner's, and noisy measurements of it (paper section 7's
experiment, in simulation).

Disturbances, all seeded, in SI units:

- actuation: the executed controls are the commanded ones plus a bias drawn once per run
  (``control_bias``, std per control) and white noise drawn every step (``control_noise``);
  the state follows them by the system's own flow (base and fibre together in the general
  form of SPEC section 6, where the base is not z + u dt);
- model error: each model parameter of the system (``SymmetricSystem.model``: the car's
  speed and turn-rate scales, the needle's curvature scale, or a scale of the whole twist)
  is off its nominal value by a draw once per run (``model_error``, std by name) plus white
  noise every step (``model_noise``);
- drift: the position random-walks across the direction of travel (``drift``, m per
  sqrt(s)), as tissue pushes a needle sideways;
- localisation: the measured pose has Gaussian noise (``pose_noise``: position m,
  orientation rad) and the measured base too (``base_noise``, std per base variable).

``step`` (s) is the simulation and control period.  ``Disturbance.default(system)`` starts
from the fields' defaults below, scaled to the system's limits for the per-control and
per-base values, then takes the system's own defaults (``SymmetricSystem.disturbance``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from .system import SymmetricSystem

GENERIC_MODEL_ERROR = 0.05  # std of a user system's twist scale, per run


@dataclass(frozen=True)
class Disturbance:
    control_noise: tuple = ()  # std per control, per step (default: 5 % of the half-range)
    control_bias: tuple = ()  # std per control of the per-run bias (default: 2 %)
    model_error: dict = field(default_factory=dict)  # per-run std of each model parameter
    model_noise: dict = field(default_factory=dict)  # per-step std of each model parameter
    drift: float = 0.0  # m / sqrt(s), across the direction of travel
    pose_noise: tuple = (0.01, 0.005)  # localisation std: position m, orientation rad
    base_noise: tuple = ()  # measured base std per variable (default: 0.5 % of the range)
    step: float = 0.05  # s

    @classmethod
    def default(cls, system: SymmetricSystem, **overrides) -> Disturbance:
        """The defaults for ``system`` (see the module), with ``overrides``."""
        low, high = system.limits.control_bounds()
        base_low, base_high = system.limits.base_bounds()
        half, base_half = 0.5 * (high - low), 0.5 * (base_high - base_low)
        generic = {"control_noise": tuple(0.05 * half), "control_bias": tuple(0.02 * half),
                   "base_noise": tuple(0.005 * base_half),
                   "model_error": {name: GENERIC_MODEL_ERROR for name in system.model}}
        return replace(cls(**generic), **{**system.disturbance, **overrides})

    def without_noise(self) -> Disturbance:
        """No disturbance at all (the plan executed as planned, measured exactly)."""
        zero = {f.name: _zeros(getattr(self, f.name)) for f in fields(self) if f.name != "step"}
        return replace(self, **zero)


def _zeros(value):
    if isinstance(value, dict):
        return {k: 0.0 for k in value}
    return tuple(0.0 for _ in value) if isinstance(value, tuple) else 0.0


@dataclass
class Simulation:
    """The true state of a robot under ``disturbance``; ``rng`` draws every random part.

    ``truth`` is the system with the model parameters of this run (``true_model``)."""

    system: SymmetricSystem
    fibre: object
    base: np.ndarray
    disturbance: Disturbance
    rng: np.random.Generator
    time: float = 0.0
    bias: np.ndarray = field(init=False)
    true_model: dict = field(init=False)

    def __post_init__(self):
        d = self.disturbance
        self.base = np.asarray(self.base, dtype=float)
        self.bias = self.rng.normal(0.0, d.control_bias)
        self.true_model = {name: value + float(self.rng.normal(0.0, d.model_error.get(name,
                                                                                       0.0)))
                           for name, value in self.system.model.items()}

    def step(self, controls, dt=None):
        """Apply commanded ``controls`` for ``dt`` (default: the step)."""
        d = self.disturbance
        dt = d.step if dt is None else dt
        executed = np.asarray(controls, float) + self.bias + self.rng.normal(0.0,
                                                                              d.control_noise)
        model = {name: value + (float(self.rng.normal(0.0, d.model_noise[name]))
                                if name in d.model_noise else 0.0)
                 for name, value in self.true_model.items()}
        truth = self.system.with_model(**model)
        moved, end = truth.flow(self.base, executed, dt)  # end: z + u dt in section 5's form
        self.fibre = self.fibre.compose(moved)
        if d.drift > 0:
            self.fibre = self._drifted(truth, d.drift * np.sqrt(dt), executed)
        self.base = np.asarray(end, dtype=float).reshape(self.system.m)
        self.time += dt

    def _drifted(self, truth, spread, executed):
        """The fibre pushed by a random step across the direction of travel."""
        push = self.rng.normal(0.0, spread, self.system.group.position_dim)
        twist = truth.twist(self.base, executed) if truth.general else truth.twist(self.base)
        velocity = np.ravel(self.fibre.world_velocity(twist))
        speed = np.linalg.norm(velocity)
        if speed > 1e-9:
            push = push - velocity * (push @ velocity) / speed**2
        return _translated(self.fibre, push)

    def measure(self):
        """(fibre, base) as the robot's sensors see them."""
        d = self.disturbance
        position_noise, angle_noise = d.pose_noise
        group = self.system.group
        base = self.base + self.rng.normal(0.0, d.base_noise)
        push = self.rng.normal(0.0, position_noise, group.position_dim)
        twist = np.zeros(group.dim)
        twist[group.angular] = self.rng.normal(0.0, angle_noise, group.rotation_dim)
        return _translated(self.fibre.compose(group.exp(twist)), push), base


def _translated(fibre, offset):
    """``fibre`` moved by ``offset`` in the world frame (left-multiplied by a translation)."""
    group = type(fibre)
    if not group.position_dim:
        return fibre
    twist = np.zeros(group.dim)
    twist[group.linear] = offset
    return group.exp(twist).compose(fibre)
