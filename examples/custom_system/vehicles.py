"""Two robots of the general form (SPEC section 6) defined outside ompl-spc: a problem file
names them as ``"system": "vehicles:car_trailer"`` (this folder on ``PYTHONPATH``, or the
current folder).

Both are symmetric although neither is of the paper's form z' = u: the car with a trailer
has a hitch angle that follows the motion (``rate``), the planar quadrotor has gravity
(drift) and its thrusts act on its velocity, not on a rate of a base variable.

    g' = g twist(z, u),   z' = rate(z, u),   u piecewise constant
"""

import numpy as np

import ompl_spc

GRAVITY = 9.81


def _limits(params, defaults):
    """``defaults`` with any interval of ``params["limits"]`` put in its place."""
    given = params.get("limits", {}) or {}
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise ompl_spc.InputError("params.limits", f"unknown names {unknown}; the limits are "
                                  f"{sorted(defaults)}")
    return {**defaults, **{name: [float(a), float(b)] for name, (a, b) in given.items()}}


def car_trailer(params):
    """A car pulling a trailer on SE(2): the fibre is the car's pose, the base the hitch
    angle beta = theta_car - theta_trailer, the controls speed and steering angle.

    The car moves as a kinematic car of wheelbase L; the trailer's axle, D behind the hitch
    (at the car's rear axle), turns at v / D sin(beta).  ``frames`` places the trailer in
    the car's frame, so a scene's robot may be ``[car box, trailer box]``."""
    L, D = 0.25, 0.5  # wheelbase, hitch-to-trailer-axle distance

    def twist(z, u):
        v, s = u[..., 0], u[..., 1]
        return np.stack([v, 0 * v, v * np.tan(s) / L], -1)

    def rate(z, u):
        v, s = u[..., 0], u[..., 1]
        return (v * np.tan(s) / L - v / D * np.sin(z[..., 0]))[..., None]

    def frames(z):  # the trailer's pose in the car's frame
        b = z[..., 0]
        return np.stack([-D * np.cos(b), D * np.sin(b), -b], -1)[..., None, :]

    limits = _limits(params, {"beta": [-0.785, 0.785], "v": [-0.1, 0.5],
                              "steer": [-1.047, 1.047]})
    return ompl_spc.SymmetricSystem(
        name="car_trailer", group="SE2", base=["beta"], controls=["v", "steer"],
        limits=limits, twist=twist, rate=rate, frames=frames)


def planar_quadrotor(params):
    """A planar quadrotor (a bi-rotor in the x-z plane) on R(2): the fibre is its position
    (x, z), the base its pitch theta, world velocity (vx, vz) and pitch rate omega, the
    controls the two rotors' thrusts.

        x' = vx, z' = vz                       (the R2 twist: the world velocity)
        theta' = omega
        vx' = -(f1 + f2) sin(theta) / mass
        vz' = (f1 + f2) cos(theta) / mass - g
        omega' = arm (f1 - f2) / inertia

    ``params``: ``mass`` (kg, 0.5), ``arm`` (m, 0.2), ``inertia`` (kg m^2, 0.01) and
    ``limits`` (each thrust [0, 1.5 m g], so hovering takes a third of the range; theta
    within 0.8 rad, speeds within 2 m/s, omega within 3 rad/s)."""
    mass = float(params.get("mass", 0.5))
    arm = float(params.get("arm", 0.2))
    inertia = float(params.get("inertia", 0.01))
    if min(mass, arm, inertia) <= 0:
        raise ompl_spc.InputError("params", "mass, arm and inertia must be positive")
    top = 1.5 * mass * GRAVITY

    def twist(z, u):
        return np.stack([z[..., 1], z[..., 2]], -1)

    def rate(z, u):
        theta, omega = z[..., 0], z[..., 3]
        thrust = u[..., 0] + u[..., 1]
        return np.stack([omega, -thrust * np.sin(theta) / mass,
                         thrust * np.cos(theta) / mass - GRAVITY,
                         arm * (u[..., 0] - u[..., 1]) / inertia], -1)

    limits = _limits(params, {"theta": [-0.8, 0.8], "vx": [-2.0, 2.0], "vz": [-2.0, 2.0],
                              "omega": [-3.0, 3.0], "f1": [0.0, top], "f2": [0.0, top]})
    return ompl_spc.SymmetricSystem(
        name="planar_quadrotor", group="R2", base=["theta", "vx", "vz", "omega"],
        controls=["f1", "f2"], limits=limits, twist=twist, rate=rate)
