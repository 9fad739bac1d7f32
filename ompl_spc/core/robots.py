"""The built-in robots (SPEC sections 1 and 6), each a ``SymmetricSystem`` defined by its twist.

Base (v, omega), controls (a, rho): v' = a, omega' = rho.

- car (paper eq. 3), SE(2): x' = cos(theta) v, y' = sin(theta) v, theta' = omega v;
- segway (section 7), SE(2): the same with theta' = omega;
- needle (section 4), SE(3): body twist linear (0, 0, v), angular (curvature v, 0, omega).

OMPL.app's robots (SPEC section 6):

- kinematic_car, SE(2), first order: controls speed v and steering angle, twist
  (v, 0, v tan(steer) / L);
- unicycle, SE(2), first order: controls v and omega, twist (v, 0, omega) (OMPL's
  RigidBodyPlanningWithControls);
- dynamic_car, SE(2), the paper's form: base (v, phi), controls their rates, twist
  (v, 0, v tan(phi) / L).

A factory takes a problem file's ``params`` (the needle's ``curvature``, and ``limits``
overriding the defaults below) and returns the system.  Each twist carries its model
parameters (what wheel slip or tissue changes), and each system the defaults of its
simulated disturbances (``simulation``).
"""

from __future__ import annotations

import numpy as np

from . import checks
from .errors import InputError
from .system import SymmetricSystem

BASE, CONTROLS = ("v", "omega"), ("a", "rho")
DEFAULT_LIMITS = {
    "car": {"v": (-1.0, 2.0), "omega": (-1.0, 1.0), "a": (-1.0, 1.0), "rho": (-1.0, 1.0)},
    "segway": {"v": (-1.0, 2.0), "omega": (-1.5, 1.5), "a": (-1.0, 1.0), "rho": (-1.0, 1.0)},
    "needle": {"v": (0.1, 2.0), "omega": (-3.0, 3.0), "a": (-1.0, 1.0), "rho": (-3.0, 3.0)},
}


PLANAR_MODEL = {"turn_scale": 1.0, "speed_scale": 1.0, "turn_bias": 0.0}  # wheel slip
NEEDLE_MODEL = {"curvature_scale": 1.0}  # tissue: the curvature differs from the nominal
ACTUATION = {"control_noise": (0.05, 0.05), "control_bias": (0.02, 0.02),
             "base_noise": (0.005, 0.005)}
PLANAR_DISTURBANCE = {**ACTUATION, "model_error": {"turn_scale": 0.03, "speed_scale": 0.03,
                                                   "turn_bias": 0.005},
                      "model_noise": {"turn_scale": 0.02}}
NEEDLE_DISTURBANCE = {**ACTUATION, "model_error": {"curvature_scale": 0.1}, "drift": 0.003,
                      "pose_noise": (0.003, 0.002)}  # its insertion is measured: no slip


def car_twist(z, speed_scale=1.0, turn_scale=1.0, turn_bias=0.0):
    """Slip: the car moves ``speed_scale`` times as fast as its wheels say, on the curvature
    ``turn_scale (omega + turn_bias)`` (a steering offset, 1/m: the turn rate is off by
    ``turn_bias`` times the speed)."""
    v = speed_scale * z[..., 0]
    return np.stack([v, np.zeros_like(v), turn_scale * (z[..., 1] + turn_bias) * v], -1)


def segway_twist(z, speed_scale=1.0, turn_scale=1.0, turn_bias=0.0):
    """Slip: ``speed_scale`` times as fast, turning at ``turn_scale omega + turn_bias``
    (rad/s: its wheels' difference is off by a constant)."""
    v = speed_scale * z[..., 0]
    return np.stack([v, np.zeros_like(v), turn_scale * z[..., 1] + turn_bias], -1)


def needle_twist(curvature):
    def twist(z, curvature_scale=1.0):
        v, omega = z[..., 0], z[..., 1]
        zero = np.zeros_like(v)
        return np.stack([zero, zero, v, curvature_scale * curvature * v, zero, omega], -1)
    return twist


def car(params=None):
    return _planar("car", car_twist, params)


def segway(params=None):
    return _planar("segway", segway_twist, params)


def needle(params=None):
    params = checks.require_object({} if params is None else params, "params")
    checks.reject_unknown(params, ("curvature", "limits"), "params")
    if "curvature" not in params:
        raise InputError("params.curvature", "required for the needle")
    curvature = checks.number(params, "curvature", "params", positive=True)
    limits = _limits("needle", params)
    return _define("needle", "SE3", limits, needle_twist(curvature), NEEDLE_MODEL,
                   NEEDLE_DISTURBANCE, {"curvature": curvature, "limits": _json(limits)})


def _planar(name, twist, params):
    params = checks.require_object({} if params is None else params, "params")
    checks.reject_unknown(params, ("limits",), "params")
    limits = _limits(name, params)
    return _define(name, "SE2", limits, twist, PLANAR_MODEL, PLANAR_DISTURBANCE,
                   {"limits": _json(limits)})


def _define(name, group, limits, twist, model, disturbance, params):
    try:
        return SymmetricSystem(name, group, BASE, CONTROLS, limits, twist, model=model,
                               disturbance=disturbance, params=params)
    except InputError as err:  # the limits came from the file's params
        raise InputError(f"params.{err.field}", err.reason) from None


def _limits(name, params):
    """The defaults of ``name`` with the file's ``limits`` over them."""
    given = params.get("limits", {})
    checks.require_object(given, "params.limits")
    checks.reject_unknown(given, BASE + CONTROLS, "params.limits")
    out = dict(DEFAULT_LIMITS[name])
    for key in given:
        out[key] = tuple(checks.vector(given, key, 2, "params.limits"))
    return out


def _json(limits):
    return {name: list(interval) for name, interval in limits.items()}


def kinematic_car(params=None):
    params, limits, wheelbase = _app_params("kinematic_car", params)

    def twist(z, u, speed_scale=1.0, turn_scale=1.0):
        v = speed_scale * u[..., 0]
        return np.stack([v, np.zeros_like(v), turn_scale * v * np.tan(u[..., 1]) / wheelbase],
                        -1)
    return _general("kinematic_car", (), ("v", "steer"), limits, twist, params)


def unicycle(params=None):
    params, limits, _ = _app_params("unicycle", params)

    def twist(z, u, speed_scale=1.0, turn_scale=1.0):
        v = speed_scale * u[..., 0]
        return np.stack([v, np.zeros_like(v), turn_scale * u[..., 1]], -1)
    return _general("unicycle", (), ("v", "omega"), limits, twist, params)


def dynamic_car(params=None):
    params, limits, wheelbase = _app_params("dynamic_car", params)

    def twist(z, speed_scale=1.0, turn_scale=1.0):
        v = speed_scale * z[..., 0]
        return np.stack([v, np.zeros_like(v), turn_scale * v * np.tan(z[..., 1]) / wheelbase],
                        -1)
    try:
        return SymmetricSystem("dynamic_car", "SE2", ("v", "phi"), ("a", "rho"), limits, twist,
                               model=APP_MODEL, disturbance=APP_DISTURBANCE, params=params)
    except InputError as err:
        raise InputError(f"params.{err.field}", err.reason) from None


APP_LIMITS = {  # OMPL.app's bounds
    "kinematic_car": {"v": (-5.0, 5.0), "steer": (-0.5236, 0.5236)},
    "unicycle": {"v": (-0.5, 0.5), "omega": (-0.5, 0.5)},
    "dynamic_car": {"v": (-1.0, 1.0), "phi": (-0.5236, 0.5236), "a": (-0.5, 0.5),
                    "rho": (-0.0349, 0.0349)},
}
APP_MODEL = {"speed_scale": 1.0, "turn_scale": 1.0}  # slip
APP_DISTURBANCE = {"control_noise": (0.02, 0.01), "control_bias": (0.01, 0.005),
                   "model_error": {"speed_scale": 0.03, "turn_scale": 0.03},
                   "model_noise": {"turn_scale": 0.02}}


def _app_params(name, params):
    """(params as written back, limits, wheelbase) of an OMPL.app robot."""
    params = checks.require_object({} if params is None else params, "params")
    wheeled = name != "unicycle"
    checks.reject_unknown(params, ("limits", "wheelbase") if wheeled else ("limits",), "params")
    given = params.get("limits", {})
    checks.require_object(given, "params.limits")
    checks.reject_unknown(given, tuple(APP_LIMITS[name]), "params.limits")
    limits = dict(APP_LIMITS[name])
    for key in given:
        limits[key] = tuple(checks.vector(given, key, 2, "params.limits"))
    out = {"limits": _json(limits)}
    wheelbase = 1.0
    if wheeled:
        wheelbase = checks.number(params, "wheelbase", "params", 1.0, positive=True)
        out["wheelbase"] = wheelbase
    return out, limits, wheelbase


def _general(name, base, controls, limits, twist, params):
    try:
        return SymmetricSystem(name, "SE2", base, controls, limits, twist, model=APP_MODEL,
                               disturbance=APP_DISTURBANCE, params=params)
    except InputError as err:  # the limits came from the file's params
        raise InputError(f"params.{err.field}", err.reason) from None


BUILTIN = {"car": car, "segway": segway, "needle": needle, "kinematic_car": kinematic_car,
           "unicycle": unicycle, "dynamic_car": dynamic_car}
