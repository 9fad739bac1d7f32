"""The robots: equations of motion split into base space Z = (v, omega) and fibre G.

Controls are piecewise constant (a, rho) with v' = a, omega' = rho.  A system knows its
fibre group, its limits and how to integrate pieces into group elements; it knows nothing
about planning.  SPEC section 1.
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

    def min_stretch(self, controls):
        """Smallest admissible stretch factor per piece: controls / c must stay in limits."""
        low, high = self.control_bounds()
        controls = np.asarray(controls, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            need = np.where(controls > 0, controls / high, np.where(controls < 0, controls / low,
                                                                     0.0))
        return np.max(np.nan_to_num(need, nan=np.inf, posinf=np.inf), axis=-1)

    def as_json(self):
        return {name: list(getattr(self, name)) for name in LIMIT_NAMES}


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

    def params_json(self):
        return {"limits": self.limits.as_json()}

    # --- states -------------------------------------------------------------------------
    def fibre_from_json(self, state, where="state"):
        raise NotImplementedError

    def state_json(self, fibre, base):
        raise NotImplementedError

    def positions(self, fibre):
        """Robot reference-point positions of a batch of fibre elements."""
        raise NotImplementedError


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

    def fibre_from_json(self, state, where="state"):
        return SE2(np.array([_number(state, k, where) for k in ("x", "y", "theta")]))

    def state_json(self, fibre, base):
        x, y, theta = (float(t) for t in fibre.params)
        return {"x": x, "y": y, "theta": theta, "v": float(base[0]), "omega": float(base[1])}

    def positions(self, fibre):
        return fibre.translation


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

    def params_json(self):
        return {"curvature": self.curvature, "limits": self.limits.as_json()}

    def fibre_from_json(self, state, where="state"):
        position = _vector(state, "position", 3, where)
        quaternion = _vector(state, "orientation", 4, where)
        norm = np.linalg.norm(quaternion)
        if not norm > 1e-9:
            raise InputError(f"{where}.orientation", "quaternion must be non-zero")
        return SE3.from_quaternion(quaternion / norm, position)

    def state_json(self, fibre, base):
        return {"position": [float(t) for t in fibre.translation],
                "orientation": [float(t) for t in fibre.quaternion()],
                "v": float(base[0]), "omega": float(base[1])}

    def positions(self, fibre):
        return fibre.translation


DEFAULT_LIMITS = {
    "car": Limits(v=(-1.0, 2.0), omega=(-1.0, 1.0), a=(-1.0, 1.0), rho=(-1.0, 1.0)),
    "segway": Limits(v=(-1.0, 2.0), omega=(-1.5, 1.5), a=(-1.0, 1.0), rho=(-1.0, 1.0)),
    "needle": Limits(v=(0.1, 2.0), omega=(-3.0, 3.0), a=(-1.0, 1.0), rho=(-3.0, 3.0)),
}
SYSTEM_NAMES = tuple(DEFAULT_LIMITS)


def make_system(name, params=None, where="") -> System:
    """Build a system from its SPEC name and ``params`` (``limits``, needle ``curvature``)."""
    prefix = f"{where}." if where else ""
    if name not in DEFAULT_LIMITS:
        raise InputError(f"{prefix}system", f"unknown system {name!r}; expected one of "
                         f"{', '.join(SYSTEM_NAMES)}")
    params = {} if params is None else params
    if not isinstance(params, dict):
        raise InputError(f"{prefix}params", "must be an object")
    limits = _limits(params.get("limits"), DEFAULT_LIMITS[name], f"{prefix}params.limits")
    if name == "needle":
        if "curvature" not in params:
            raise InputError(f"{prefix}params.curvature", "required for the needle")
        curvature = _number(params, "curvature", f"{prefix}params")
        if curvature <= 0:
            raise InputError(f"{prefix}params.curvature", "must be positive")
        return Needle("needle", limits, curvature=curvature)
    return PlanarSystem(name, limits, turn_with_speed=(name == "car"))


def _limits(spec, default: Limits, where):
    if spec is None:
        return default
    if not isinstance(spec, dict):
        raise InputError(where, "must be an object with any of v, omega, a, rho")
    unknown = set(spec) - set(LIMIT_NAMES)
    if unknown:
        raise InputError(f"{where}.{sorted(unknown)[0]}",
                         "unknown limit; expected v, omega, a, rho")
    values = {}
    for name in LIMIT_NAMES:
        if name not in spec:
            values[name] = getattr(default, name)
            continue
        low, high = _vector(spec, name, 2, where)
        if not low <= high:
            raise InputError(f"{where}.{name}", f"low {low} exceeds high {high}")
        if name in ("a", "rho") and not (low <= 0 <= high):
            raise InputError(f"{where}.{name}", "control limits must contain 0")
        values[name] = (float(low), float(high))
    return Limits(**values)


def _number(obj, key, where):
    if not isinstance(obj, dict) or key not in obj:
        raise InputError(f"{where}.{key}", "missing")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise InputError(f"{where}.{key}", f"must be a finite number, got {value!r}")
    return float(value)


def _vector(obj, key, length, where):
    if not isinstance(obj, dict) or key not in obj:
        raise InputError(f"{where}.{key}", "missing")
    value = obj[key]
    if (not isinstance(value, (list, tuple)) or len(value) != length
            or not all(isinstance(t, (int, float)) and not isinstance(t, bool) for t in value)
            or not np.all(np.isfinite(value))):
        raise InputError(f"{where}.{key}", f"must be a list of {length} finite numbers")
    return np.array(value, dtype=float)
