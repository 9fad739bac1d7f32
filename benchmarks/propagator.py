"""The OMPL propagator's cost per call, generic path against fast path, per built-in.

The generic path integrates one piece by ``SymmetricSystem.flow`` through our group
elements; the fast path (``bridge.propagator``) runs the same rules in plain floats on the
OMPL states (compiled for the car, segway, dynamic car and needle; closed form for the
first-order kinematic car and unicycle).  Both run in this one process on the same seeded
states, controls and durations (OMPL's propagation step, what its planners pass), in
alternating rounds; the table shows the fastest round of each in this process's CPU time
(the least disturbed by other load on a shared machine), the speed-up, and the largest
difference between the two paths' end states (state matrices and base) over 200 calls.

    python benchmarks/propagator.py [--calls N] [--rounds R]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

from ompl_spc.bridge.propagator import make_propagator
from ompl_spc.bridge.space_information import PROPAGATION_STEP, SystemSpaceInformation
from ompl_spc.bridge.spaces import fibre_base_to_state, state_to_fibre_base
from ompl_spc.core.lie import SE2, SE3
from ompl_spc.core.registry import make_system

SYSTEMS = ("car", "segway", "dynamic_car", "kinematic_car", "unicycle", "needle")
FLOORS = {"needle": 15.0}  # us per call of the fast path; 5 for the planar built-ins


def cases(system, si, count, rng):
    """``count`` (start state, control) pairs within the system's limits."""
    out = []
    for _ in range(count):
        if system.group is SE2:
            fibre = SE2(np.array([*rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi)]))
        else:
            fibre = SE3(Rotation.random(random_state=rng).as_matrix(), rng.uniform(-5, 5, 3))
        state, control = si.allocState(), si.allocControl()
        fibre_base_to_state(system, fibre, rng.uniform(*system.limits.base_bounds()), state)
        for i, value in enumerate(rng.uniform(*system.limits.control_bounds())):
            control[i] = float(value)
        out.append((state, control))
    return out


def per_call(propagate, pairs, result, duration):
    """Seconds of this process's CPU time per call over all pairs."""
    start = time.process_time()
    for state, control in pairs:
        propagate(state, control, duration, result)
    return (time.process_time() - start) / len(pairs)


def difference(system, paths, pairs, si, duration):
    """Largest difference between the end states of the paths over ``pairs``."""
    worst = 0.0
    results = [si.allocState() for _ in paths]
    for state, control in pairs:
        ends = []
        for propagate, result in zip(paths, results, strict=True):
            propagate(state, control, duration, result)
            fibre, base = state_to_fibre_base(system, result)
            ends.append(np.concatenate([fibre.matrix().ravel(), base]))
        worst = max(worst, float(np.max(np.abs(ends[0] - ends[1]))))
    return worst


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--calls", type=int, default=2000, help="calls per round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    print(f"{'system':14s} {'generic us':>10s} {'fast us':>8s} {'speed-up':>8s} {'floor':>6s} "
          f"{'max diff':>9s}")
    for name in SYSTEMS:
        system = make_system(name, curvature=0.5 if name == "needle" else None)
        dim = system.position_dim
        si = SystemSpaceInformation(system, None, ([-50.0] * dim, [50.0] * dim))
        generic, fast = make_propagator(system, fast=False), make_propagator(system)
        pairs = cases(system, si, args.calls, np.random.default_rng(0))
        result = si.allocState()
        times = {"generic": [], "fast": []}
        for _ in range(args.rounds):
            times["generic"].append(per_call(generic, pairs, result, PROPAGATION_STEP))
            times["fast"].append(per_call(fast, pairs, result, PROPAGATION_STEP))
        slow, quick = (1e6 * min(times[k]) for k in ("generic", "fast"))
        floor = FLOORS.get(name, 5.0)
        diff = difference(system, (generic, fast), pairs[:200], si, PROPAGATION_STEP)
        print(f"{name:14s} {slow:10.2f} {quick:8.2f} {slow / quick:7.1f}x "
              f"{'<=' if quick <= floor else '> '}{floor:4.0f} {diff:9.1e}")


if __name__ == "__main__":
    main()
