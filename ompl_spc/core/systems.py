"""The robots: equations of motion split into base space Z = (v, omega) and fibre G.

Controls are piecewise constant (a, rho) with v' = a, omega' = rho.  A system knows its
fibre group, its limits and how to integrate pieces into group elements; it knows nothing
about planning or file formats.  SPEC section 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import integration
from .errors import InputError
from .lie import SE2, SE3

LIMIT_NAMES = ("v", "omega", "a", "rho")


@dataclass(frozen=True)
class Limits:
    """Closed intervals [low, high] for the base state (v, omega) and the controls (a, rho)."""

    v: tuple[float, float]
    omega: tuple[float, float]
    a: tuple[float, float]
    rho: tuple[float, float]

    def control_bounds(self):
        """(low, high) arrays of shape (2,) for the controls (a, rho)."""
        return np.array([self.a[0], self.rho[0]]), np.array([self.a[1], self.rho[1]])

    def base_bounds(self):
        """(low, high) arrays of shape (2,) for the base state (v, omega)."""
        return np.array([self.v[0], self.omega[0]]), np.array([self.v[1], self.omega[1]])

    def rest(self):
        """The base state nearest standing still: (0, 0), or the limit nearest it (the
        needle's v)."""
        low, high = self.base_bounds()
        return np.clip(0.0, low, high)

    def min_stretch(self, controls):
        """Smallest admissible stretch factor per piece: controls / c must stay in limits."""
        low, high = self.control_bounds()
        controls = np.asarray(controls, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            need = np.where(controls > 0, controls / high, np.where(controls < 0, controls / low,
                                                                     0.0))
        return np.max(np.nan_to_num(need, nan=np.inf, posinf=np.inf), axis=-1)


@dataclass(frozen=True)
class System:
    """A system with fibre ``group``; subclasses give the fibre dynamics."""

    name: str
    limits: Limits
    group: ClassVar[type]

    def substeps(self, base0, controls, durations):
        raise NotImplementedError

    def prepare(self, base0, controls, durations, substeps):
        """Pieces ready to be evaluated at any stretch factors (``transforms``, ``take``)."""
        raise NotImplementedError

    def pieces(self, base0, controls, durations, substeps, stretch=None, derivative=False):
        """End transforms (from the identity) of pieces, and optionally d/dc as body twists."""
        return self.prepare(base0, controls, durations, substeps).transforms(stretch, derivative)

    @property
    def position_dim(self) -> int:
        return self.group.position_dim


@dataclass(frozen=True)
class PlanarSystem(System):
    """Car (theta' = omega v, eq. 3) or segway (theta' = omega, section 7) on SE(2)."""

    turn_with_speed: bool = True
    group: ClassVar[type] = SE2

    def substeps(self, base0, controls, durations):
        return integration.planar_substeps(np.asarray(base0), np.asarray(controls),
                                           np.asarray(durations), self.turn_with_speed)

    def prepare(self, base0, controls, durations, substeps):
        return integration.PlanarPieces(base0, controls, durations, substeps,
                                        self.turn_with_speed)


@dataclass(frozen=True)
class Needle(System):
    """Bevel-tip needle on SE(3): body twist linear (0, 0, v), angular (kappa v, 0, omega)."""

    curvature: float = 0.5
    group: ClassVar[type] = SE3

    def substeps(self, base0, controls, durations):
        return integration.needle_substeps(np.asarray(base0), np.asarray(controls),
                                           np.asarray(durations), self.curvature)

    def prepare(self, base0, controls, durations, substeps):
        return integration.NeedlePieces(base0, controls, durations, substeps, self.curvature)


DEFAULT_LIMITS = {
    "car": Limits(v=(-1.0, 2.0), omega=(-1.0, 1.0), a=(-1.0, 1.0), rho=(-1.0, 1.0)),
    "segway": Limits(v=(-1.0, 2.0), omega=(-1.5, 1.5), a=(-1.0, 1.0), rho=(-1.0, 1.0)),
    "needle": Limits(v=(0.1, 2.0), omega=(-3.0, 3.0), a=(-1.0, 1.0), rho=(-3.0, 3.0)),
}
SYSTEM_NAMES = tuple(DEFAULT_LIMITS)


def make_system(name: str, limits=None, curvature=None) -> System:
    """A system by its SPEC name; ``limits`` override the defaults (a ``Limits`` or a mapping
    of any of v, omega, a, rho to (low, high)); the needle needs ``curvature`` > 0."""
    if not isinstance(name, str) or name not in DEFAULT_LIMITS:
        raise InputError("system", f"unknown system {name!r}; expected one of "
                         f"{', '.join(SYSTEM_NAMES)}")
    default = DEFAULT_LIMITS[name]
    if limits is not None and not isinstance(limits, Limits):
        limits = Limits(**{k: tuple(map(float, limits.get(k, getattr(default, k))))
                           for k in LIMIT_NAMES})
    limits = limits or default
    for k in LIMIT_NAMES:
        low, high = getattr(limits, k)
        if not low <= high:
            raise InputError(f"limits.{k}", f"low {low} exceeds high {high}")
        if k in ("a", "rho") and not low <= 0 <= high:
            raise InputError(f"limits.{k}", "control limits must contain 0")
    if name == "needle":
        if curvature is None:
            raise InputError("curvature", "required for the needle")
        if not curvature > 0:
            raise InputError("curvature", f"must be positive, got {curvature!r}")
        return Needle("needle", limits, curvature=float(curvature))
    return PlanarSystem(name, limits, turn_with_speed=(name == "car"))
