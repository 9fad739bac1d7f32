"""Free SPC on the general systems of SPEC section 6, with the built-in car as the baseline.

For every system: random trajectories of 12-20 pieces (controls drawn piece by piece so
that the base stays within its limits along the whole piece), a goal moved from the
trajectory's end by a random offset of about 0.3 m and 0.2 rad (position only for the
quadrotor, whose fibre R2 has no orientation), tolerance 1e-3, and ``correct``.  Every
success is *verified* here, independently of the correction's own check: the output's
controls and durations are integrated afresh from the start (``Trajectory.create``), the
goal error measured, and the controls and the base (sampled every 0.01 s) checked against
the limits.  Prints the verified success rate, the median correction time (and its ratio to
the car's) and the failure messages.

    python benchmarks/general_systems.py [--runs N] [--systems car,trailer,...]

Also holds what the accuracy benchmark and ``tests/test_general_systems.py`` share: the
systems by label, the random trajectories, and an independent reference integration (scipy
DOP853 on the equations written out in world coordinates, not the systems' callables).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
CUSTOM = ROOT / "examples" / "custom_system"
if str(CUSTOM) not in sys.path:
    sys.path.insert(0, str(CUSTOM))  # vehicles.py: the trailer and the quadrotor

from ompl_spc.app.generate import random_trajectory as paper_form_trajectory  # noqa: E402
from ompl_spc.core.goal import Goal  # noqa: E402
from ompl_spc.core.registry import system_from  # noqa: E402
from ompl_spc.core.trajectory import Trajectory  # noqa: E402
from ompl_spc.correction import correct  # noqa: E402

TOLERANCE = 1e-3
OFFSET, TURN = 0.3, 0.2  # m and rad the goal is moved by (about)
PIECES = (12, 20)
SLACK = 1e-9
BASE_CHECK_STEP = 0.01  # s between the re-integrated states whose base is checked

# label -> (system name, params); the first is the baseline
SYSTEMS = {
    "car": ("car", {}),
    "kinematic_car": ("kinematic_car", {}),
    "unicycle": ("unicycle", {}),
    "unicycle_forward": ("unicycle", {"limits": {"v": [0.25, 0.5]}}),
    "trailer": ("vehicles:car_trailer", {}),
    "quadrotor": ("vehicles:planar_quadrotor", {}),
}
FLOORS = {"car": 0.0, "kinematic_car": 0.97, "unicycle": 0.97, "unicycle_forward": 0.97,
          "trailer": 0.97, "quadrotor": 0.80}
GENERAL = [label for label in SYSTEMS if label != "car"]


def system(label):
    name, params = SYSTEMS[label]
    return system_from(name, params)


# --- random trajectories ------------------------------------------------------------------
def _candidate(system, z, d, rng):
    """A random control for a piece of ``d`` s from base ``z``: within the limits, of a
    kind that keeps this system's base in its limits often enough for rejection."""
    low, high = system.limits.control_bounds()
    if system.name == "planar_quadrotor":  # near hover, steering the pitch to a random one
        mass = float(system.params.get("mass", 0.5))
        arm = float(system.params.get("arm", 0.2))
        inertia = float(system.params.get("inertia", 0.01))
        theta, vx, vz, omega = z
        want = np.clip(0.06 * vx + rng.normal(0.0, 0.06), -0.3, 0.3)  # vx' ~ -g theta
        alpha = 4.0 * (want - theta) - 3.0 * omega + rng.normal(0.0, 0.5)  # a damped PD
        thrust = mass * (9.81 - 0.8 * vz / max(d, 0.2) + rng.normal(0.0, 1.0)) \
            / np.cos(theta)
        diff = alpha * inertia / arm
        u = np.array([thrust + diff, thrust - diff]) / 2.0
        return np.clip(u, low, high)
    if system.name == "car_trailer":  # mostly forwards, short reversing pieces
        v = rng.uniform(0.1, 0.45) if rng.random() < 0.85 else rng.uniform(-0.1, -0.03)
        return np.array([v, rng.uniform(0.5 * low[1], 0.5 * high[1])])
    mid, half = 0.5 * (low + high), 0.5 * (high - low)
    return mid + half * rng.uniform(-0.5, 0.5, system.k) if np.all(low < 0) else \
        rng.uniform(low, high)


def _base_inside(system, z0, u, d, shrink=0.05, parts=10):
    """The piece's base path stays within its limits shrunk by ``shrink`` of their range
    (checked at ``parts`` points) and its end base: (inside, end base)."""
    low, high = system.limits.base_bounds()
    margin = shrink * (high - low)
    z = np.asarray(z0, float)
    for _ in range(parts):
        z = system.end_base(z[None], u[None], np.array([d / parts]))[0]
        if np.any(z < low + margin) or np.any(z > high - margin):
            return False, z
    return True, z


def random_trajectory(system, rng, pieces=None, duration=(0.5, 1.0), start=None):
    """A random trajectory of ``pieces`` pieces (12-20) from a random pose at the origin,
    the base at rest (the car and the paper's form: ``generate.random_trajectory``)."""
    pieces = int(rng.integers(PIECES[0], PIECES[1] + 1)) if pieces is None else pieces
    if not system.general:
        return paper_form_trajectory(system, rng, pieces=pieces, duration=duration)
    fibre = system.group.random_orientation(rng) if start is None else start[0]
    z = system.limits.rest() if start is None else np.asarray(start[1], float)
    if system.name == "planar_quadrotor":
        duration = (0.3, 0.6)
    for _ in range(50):  # a draw that paints itself into a corner starts again
        drawn = _draw(system, z, pieces, duration, rng)
        if drawn is not None:
            break
    else:
        raise RuntimeError(f"{system.name}: no control keeps the base within its limits")
    controls, durations = drawn
    return Trajectory.create(system, fibre, z, np.array(controls), np.array(durations))


def _draw(system, z, pieces, duration, rng):
    """(controls, durations) of ``pieces`` pieces from ``z``, each drawn until its base
    stays inside; None when a piece finds no such control."""
    controls, durations = [], []
    for _ in range(pieces):
        d = rng.uniform(*duration)
        for _ in range(100):
            u = _candidate(system, z, d, rng)
            ok, end = _base_inside(system, z, u, d)
            if ok:
                break
        else:
            return None
        controls.append(u)
        durations.append(d)
        z = end
    return controls, durations


def moved_goal(trajectory, rng, offset=OFFSET, turn=TURN):
    """The trajectory's final fibre moved by about ``offset`` m in a random direction and
    turned by about ``turn`` rad (either way); a ``Goal`` leaving the base free."""
    group = trajectory.group
    final = trajectory.final_fibre
    fields = dict(zip(("x", "y"), np.ravel(final.translation)))
    direction = rng.normal(size=group.position_dim)
    step = direction / np.linalg.norm(direction) * offset * rng.uniform(0.8, 1.2)
    position = np.real(np.ravel(final.translation)) + step
    if group.name == "SE2":
        theta = float(np.real(final.params[2])) + turn * rng.uniform(0.8, 1.2) * \
            rng.choice([-1.0, 1.0])
        fields = {"x": position[0], "y": position[1], "theta": theta}
    else:
        fields = {"position": position}
    return Goal(group.from_fields(fields))


# --- independent reference ----------------------------------------------------------------
RTOL = ATOL = 1e-12


def _world_rates(system, u):
    """The right-hand side of the world-coordinate ODE of ``system`` under the constant
    control ``u``: the SPEC / vehicles.py equations written out again, plus the speed of
    the reference point (its travel) as the last component."""
    name, params = system.name, system.params
    if name == "planar_quadrotor":
        mass, arm = params.get("mass", 0.5), params.get("arm", 0.2)
        inertia = params.get("inertia", 0.01)
        f1, f2 = u

        def rhs(_t, s):
            _, _, th, vx, vz, w, _ = s
            return [vx, vz, w, -(f1 + f2) * np.sin(th) / mass,
                    (f1 + f2) * np.cos(th) / mass - 9.81, arm * (f1 - f2) / inertia,
                    np.hypot(vx, vz)]
        return rhs
    v = u[0]
    if name == "unicycle":
        turn = u[1]
    elif name == "kinematic_car":
        turn = v * np.tan(u[1]) / params.get("wheelbase", 1.0)
    elif name == "car_trailer":
        turn = v * np.tan(u[1]) / 0.25
    else:
        raise ValueError(f"no reference for {name}")

    def rhs(_t, s):
        th = s[2]
        out = [v * np.cos(th), v * np.sin(th), turn]
        if name == "car_trailer":
            out.append(turn - v / 0.5 * np.sin(s[3]))
        return out + [abs(v)]
    return rhs


def _coordinates(fibre):
    """(x, y, theta) of an SE2 element, (x, z) of an R2 one."""
    if hasattr(fibre, "params"):
        return np.real(np.asarray(fibre.params, float)).reshape(-1)
    return np.real(np.asarray(fibre.translation, float)).reshape(-1)


def reference_knots(trajectory):
    """Full states (fibre coordinates, base) at every piece boundary (n + 1, dim + m) and
    the travel of the reference point, by DOP853 piece by piece."""
    y = np.concatenate([_coordinates(trajectory.start_fibre), trajectory.start_base, [0.0]])
    out = [y[:-1]]
    for u, d in zip(trajectory.controls, trajectory.durations, strict=True):
        if d > 0:
            y = solve_ivp(_world_rates(trajectory.system, u), (0.0, d), y, method="DOP853",
                          rtol=RTOL, atol=ATOL).y[:, -1]
        out.append(y[:-1])
    return np.array(out), float(y[-1])


def state_errors(system, states, reference):
    """Worst (position, angle, base) error over matching full-state rows; angles compared
    on the circle (the pitch of the quadrotor is a base variable: it counts as an angle)."""
    states, reference = np.asarray(states, float), np.asarray(reference, float)
    dim = 2
    position = np.linalg.norm(states[:, :dim] - reference[:, :dim], axis=1).max()
    if system.group.name == "SE2":
        angle = np.abs(np.angle(np.exp(1j * (states[:, 2] - reference[:, 2])))).max()
        base = np.abs(states[:, 3:] - reference[:, 3:]).max(initial=0.0)
    else:  # R2: theta is the first base variable
        angle = np.abs(states[:, 2] - reference[:, 2]).max()
        base = np.abs(states[:, 3:] - reference[:, 3:]).max(initial=0.0)
    return float(position), float(angle), float(base)


def trajectory_states(trajectory):
    """ompl-spc's full states at the piece boundaries, as ``reference_knots`` gives them."""
    fibres = np.array([_coordinates(trajectory.knots[i])
                       for i in range(trajectory.n_pieces + 1)])
    return np.concatenate([fibres, trajectory.base_knots], axis=1)


def travelling(system, rng, units=10.0):
    """A random trajectory whose reference point travels about ``units`` (at least)."""
    pieces = 10
    while True:
        trajectory = random_trajectory(system, rng, pieces=pieces)
        _, travel = reference_knots(trajectory)
        if travel >= units:
            return trajectory
        pieces = int(np.ceil(pieces * min(3.0, 1.1 * units / max(travel, 1e-3))))


# --- independent verification -------------------------------------------------------------
def verified(source, output, goal, tolerance=TOLERANCE):
    """'' when ``output`` integrated afresh from ``source``'s start reaches ``goal`` within
    the limits; else what is wrong."""
    system = source.system
    fresh = Trajectory.create(system, source.start_fibre, source.start_base,
                              np.array(output.controls), np.array(output.durations))
    errors = goal.errors(fresh.final_fibre)
    if not errors.within(tolerance):
        return f"misses the goal by {errors.position:.2e} m / {errors.orientation} rad"
    low, high = system.limits.control_bounds()
    if np.any(fresh.controls < low - SLACK) or np.any(fresh.controls > high + SLACK):
        return "controls outside their limits"
    if np.any(fresh.durations < 0):
        return "negative duration"
    if system.m:
        base = fresh.sample(BASE_CHECK_STEP).base
        zlow, zhigh = system.limits.base_bounds()
        if np.any(base < zlow - 1e-6) or np.any(base > zhigh + 1e-6):
            return "base leaves its limits"
    return ""


def run(label, seed):
    """(verified success, correction time s, message) of one random problem."""
    rng = np.random.default_rng([seed, 2207])
    made = system(label)
    trajectory = random_trajectory(made, rng)
    goal = moved_goal(trajectory, rng)
    began = time.process_time()  # CPU time: the machine may be shared
    try:
        result = correct(trajectory, goal, TOLERANCE)
    except Exception as err:  # correct() should never raise: a failure, and reported so
        return False, float("nan"), f"correct raised {type(err).__name__}: {err}"
    spent = time.process_time() - began
    if not result.success:
        return False, spent, result.message
    problem = verified(trajectory, result.trajectory, goal)
    return not problem, spent, problem or "ok"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=100, help="problems per system")
    parser.add_argument("--systems", default=",".join(SYSTEMS))
    args = parser.parse_args(argv)
    labels = args.systems.split(",")
    print(f"free SPC: {args.runs} random problems per system, {PIECES[0]}-{PIECES[1]} pieces, "
          f"goal moved ~{OFFSET} m / {TURN} rad, tolerance {TOLERANCE:g}; successes "
          "re-verified by integration\n")
    print("times: CPU ms of the process per correction\n")
    print(f"{'system':17s} {'success':>8s} {'floor':>6s} {'median ms':>10s} {'p90 ms':>8s} "
          f"{'x car':>6s}")
    car_median = None
    failures = {}
    for label in labels:
        system(label).warm_up()
        runs = [run(label, seed) for seed in range(args.runs)]
        ok = np.array([s for s, _, _ in runs])
        times = np.array([t for _, t, _ in runs]) * 1e3
        times = times[np.isfinite(times)] if np.isfinite(times).any() else np.full(1, np.nan)
        median = float(np.median(times))
        if label == "car":
            car_median = median
        ratio = f"{median / car_median:6.2f}" if car_median else ""
        floor = FLOORS.get(label, 0.0)
        flag = "" if ok.mean() >= floor else "  BELOW FLOOR"
        print(f"{label:17s} {100 * ok.mean():7.1f}% {100 * floor:5.0f}% {median:10.1f} "
              f"{np.percentile(times, 90):8.1f} {ratio}{flag}", flush=True)
        failures[label] = Counter(m for s, _, m in runs if not s)
    for label, counter in failures.items():
        if counter:
            print(f"\n{label} failures:")
            for message, count in counter.most_common(6):
                print(f"  {count:4d}  {message}")


if __name__ == "__main__":
    main()
