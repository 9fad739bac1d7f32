"""A robot in a disturbed world: the truth integrated with disturbed controls, and noisy
measurements of it (paper section 7's experiment, in simulation).

Disturbances, all seeded, in SI units:

- actuation: the executed (a, rho) are the commanded ones plus a bias drawn once per run
  (``control_bias``, std) and white noise drawn every step (``control_noise``, std);
- slip: the robot moves ``1 + r`` times as fast as its wheels (or the needle's insertion)
  say, ``r`` drawn once per run (``speed_slip``, std); a car or segway also turns ``1 + s``
  times as fast, ``s`` drawn once per run (``slip``, std) plus white noise every step
  (``slip_noise``);
- tissue deflection (needle): the curvature is ``1 + d`` times the nominal, ``d`` drawn
  once per run (``deflection``, std), and the tip drifts sideways in a random walk
  (``drift``, m per sqrt(s));
- localisation: the measured pose has Gaussian noise (``pose_noise``: position m,
  orientation rad) and the measured base too (``base_noise``: v, omega).

``step`` (s) is the simulation and control period.  ``Disturbance.default(system)`` gives
the defaults: for the car and segway the fields' defaults below; for the needle no speed
slip (its insertion is measured), curvature error 0.07, drift 0.003 m/sqrt(s) and a tip
tracker's noise (0.003 m, 0.002 rad).  Executed open loop, a 10-s plan ends typically
0.25 m from its goal with these.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .lie import SE2, SE3
from .systems import Needle, System


@dataclass(frozen=True)
class Disturbance:
    control_noise: tuple = (0.05, 0.05)  # std of (a, rho) white noise, per step
    control_bias: tuple = (0.02, 0.02)  # std of the per-run (a, rho) bias
    speed_slip: float = 0.03  # std of the per-run speed scale error
    slip: float = 0.03  # std of the per-run heading-rate scale error (planar)
    slip_noise: float = 0.02  # std of its white variation, per step
    deflection: float = 0.05  # std of the per-run curvature scale error (needle)
    drift: float = 0.005  # needle tip random walk, m / sqrt(s)
    pose_noise: tuple = (0.01, 0.005)  # localisation std: position m, orientation rad
    base_noise: tuple = (0.005, 0.005)  # measured (v, omega) std
    step: float = 0.05  # s

    FIELDS = ("control_noise", "control_bias", "speed_slip", "slip", "slip_noise",
              "deflection", "drift", "pose_noise", "base_noise", "step")

    @classmethod
    def default(cls, system: System, **overrides) -> Disturbance:
        """The defaults for ``system`` (see the module), with ``overrides``."""
        base = cls() if system.group is SE2 else cls(speed_slip=0.0, deflection=0.07,
                                                      drift=0.003, pose_noise=(0.003, 0.002))
        return replace(base, **overrides)

    def without_noise(self) -> Disturbance:
        """No disturbance at all (the plan executed as planned, measured exactly)."""
        return replace(self, control_noise=(0.0, 0.0), control_bias=(0.0, 0.0),
                       speed_slip=0.0, slip=0.0, slip_noise=0.0, deflection=0.0, drift=0.0,
                       pose_noise=(0.0, 0.0), base_noise=(0.0, 0.0))


@dataclass
class Simulation:
    """The true state of a robot under ``disturbance``; ``rng`` draws every random part."""

    system: System
    fibre: object
    base: np.ndarray
    disturbance: Disturbance
    rng: np.random.Generator
    time: float = 0.0
    bias: np.ndarray = field(init=False)
    scale: float = field(init=False)
    speed: float = field(init=False)

    def __post_init__(self):
        d = self.disturbance
        self.base = np.asarray(self.base, dtype=float)
        self.bias = self.rng.normal(0.0, d.control_bias)
        spread = d.slip if self.system.group is SE2 else d.deflection
        self.scale = 1.0 + float(self.rng.normal(0.0, spread))
        self.speed = 1.0 + float(self.rng.normal(0.0, d.speed_slip))
        if isinstance(self.system, Needle):
            self._truth = replace(self.system, curvature=self.system.curvature * self.scale)

    def step(self, controls, dt=None):
        """Apply commanded ``controls`` (a, rho) for ``dt`` (default: the step)."""
        d = self.disturbance
        dt = d.step if dt is None else dt
        executed = np.asarray(controls, float) + self.bias + self.rng.normal(0.0,
                                                                              d.control_noise)
        # the fibre sees the base scaled by slip: faster (speed), turning faster (planar)
        base0, rate = self.base[None] * [self.speed, 1.0], executed[None] * [self.speed, 1.0]
        if self.system.group is SE2:
            turn = self.scale + float(self.rng.normal(0.0, d.slip_noise))
            base0 = base0 * [1.0, turn]
            rate = rate * [1.0, turn]
            system = self.system
        else:
            system = self._truth
        steps = system.substeps(base0, rate, np.array([dt]))
        moved = system.pieces(base0, rate, np.array([dt]), steps)[0][0]
        self.fibre = self.fibre.compose(moved)
        if self.system.group is SE3 and d.drift > 0:  # tissue pushes the tip sideways
            push = self.fibre.rotation[:, :2] @ self.rng.normal(0.0, d.drift * np.sqrt(dt), 2)
            self.fibre = SE3(self.fibre.rotation, self.fibre.translation + push)
        self.base = self.base + executed * dt
        self.time += dt

    def measure(self):
        """(fibre, base) as the robot's sensors see them."""
        d = self.disturbance
        position_noise, angle_noise = d.pose_noise
        base = self.base + self.rng.normal(0.0, d.base_noise)
        if self.system.group is SE2:
            x, y, theta = np.real(self.fibre.params)
            noise = self.rng.normal(0.0, [position_noise, position_noise, angle_noise])
            return SE2(np.array([x, y, theta]) + noise), base
        turn = SE3.exp(np.concatenate([np.zeros(3), self.rng.normal(0.0, angle_noise, 3)]))
        return SE3(self.fibre.rotation @ turn.rotation,
                   self.fibre.translation + self.rng.normal(0.0, position_noise, 3)), base
