"""Accuracy of `ompl-spc simulate` and of the OMPL propagator against an independent reference.

Runs the command line on a JSON Lines file of trajectories (default: the example
``simulate.jsonl``), then pushes every piece of every trajectory through the propagator of
``load_problem(...).simple_setup()``, and compares each state at every piece boundary with
the test suite's reference (scipy DOP853, rtol 1e-12, on the SPEC equations, piece by
piece).  Prints the worst position, orientation and base errors per system.

    python benchmarks/accuracy.py [FILE.jsonl] [--general N]

Then the general systems of SPEC section 6 (kinematic car, unicycle, car with trailer,
planar quadrotor; ``benchmarks/general_systems.py``): N random trajectories each (default 5)
of at least 10 units of travel, integrated by ``Trajectory`` and by ``ompl-spc simulate``,
against DOP853 (rtol = atol = 1e-12) on the full state (x, y, theta or position, and the
base), the errors at the piece boundaries scaled to 10 units of travel; floor 1e-7.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the reference integrator lives with the tests

from ompl_spc.bridge.problem import load_problem  # noqa: E402
from ompl_spc.bridge.spaces import fibre_base_to_state, state_to_fibre_base  # noqa: E402
from ompl_spc.formats import parse_state, parse_trajectory, state_json  # noqa: E402
from tests.test_integration import reference_knots  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
import general_systems  # noqa: E402

EXAMPLES = ROOT / "examples"


def worst(system, fibres, bases, ref_fibres, ref_bases):
    """(position, orientation, base) worst errors over matching states."""
    pos, ori = system.group.distance(fibres, ref_fibres)
    return float(np.max(pos)), float(np.max(ori)), float(np.abs(bases - ref_bases).max())


def command_line_states(path):
    """Every line's states from `ompl-spc simulate`, as (fibre batch, base) per trajectory."""
    out = subprocess.run([sys.executable, "-m", "ompl_spc", "simulate", str(path)],
                         capture_output=True, text=True, check=True).stdout
    return [json.loads(line)["states"] for line in out.splitlines()]


def propagated(trajectory):
    """States at the piece boundaries from the OMPL propagator, one call per piece."""
    system = trajectory.system
    start = state_json(system, trajectory.start_fibre, trajectory.start_base)
    problem = load_problem({"system": system.source, "params": system.params,
                            "start": start, "goal": start})  # the goal is not used here
    si = problem.simple_setup().getSpaceInformation()
    state, result, control = si.allocState(), si.allocState(), si.allocControl()
    fibre_base_to_state(system, trajectory.start_fibre, trajectory.start_base, state)
    fibres, bases = [trajectory.start_fibre], [trajectory.start_base]
    for u, duration in zip(trajectory.controls, trajectory.durations):
        if duration == 0:  # OMPL does not step by zero: the state stays
            fibres.append(fibres[-1])
            bases.append(bases[-1])
            continue
        control[0], control[1] = float(u[0]), float(u[1])
        si.setPropagationStepSize(float(duration))  # one step of exactly this duration
        si.propagate(state, control, 1, result)
        fibre, base = state_to_fibre_base(system, result)
        fibres.append(fibre)
        bases.append(base)
        fibre_base_to_state(system, fibre, base, state)
    return fibres, np.array(bases)


GENERAL_FLOOR = 1e-7  # per 10 units of travel


def general_accuracy(count=5, seed=0):
    """The general systems against DOP853 on the full state; returns the worst scaled
    errors per system {label: (position, angle, base)} and prints them."""
    import tempfile

    from ompl_spc.formats import trajectory_json

    print(f"\ngeneral systems (SPEC section 6): {count} random trajectories each, worst "
          "error at any piece boundary per 10 units of travel, against DOP853 "
          "(rtol = atol = 1e-12) on the full state")
    print(f"{'system':17s} {'path':18s} {'travel':>7s} {'position m':>11s} {'angle rad':>11s} "
          f"{'base':>11s}")
    table = {}
    env = {**__import__("os").environ, "PYTHONPATH": str(general_systems.CUSTOM)}
    for label in general_systems.GENERAL:
        system = general_systems.system(label)
        rng = np.random.default_rng([seed, general_systems.GENERAL.index(label)])
        rows = {"Trajectory": [], "ompl-spc simulate": []}
        travels = []
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "trajectories.jsonl"
            trajectories = [general_systems.travelling(system, rng) for _ in range(count)]
            path.write_text("".join(json.dumps(trajectory_json(t)) + "\n"
                                    for t in trajectories))
            out = subprocess.run([sys.executable, "-m", "ompl_spc", "simulate", str(path)],
                                 capture_output=True, text=True, check=True, env=env).stdout
        for trajectory, line in zip(trajectories, out.splitlines(), strict=True):
            reference, travel = general_systems.reference_knots(trajectory)
            scale = 10.0 / travel
            travels.append(travel)
            ours = general_systems.trajectory_states(trajectory)
            rows["Trajectory"].append(np.array(general_systems.state_errors(
                system, ours, reference)) * scale)
            states = [parse_state(system, s, "state") for s in json.loads(line)["states"]]
            cli = np.array([np.concatenate([general_systems._coordinates(f), b])
                            for f, b in states])
            rows["ompl-spc simulate"].append(np.array(general_systems.state_errors(
                system, cli, reference)) * scale)
        for kind, errors in rows.items():
            p, o, b = np.max(errors, axis=0)
            table[(label, kind)] = (p, o, b)
            flag = "" if max(p, o, b) <= GENERAL_FLOOR else "  ABOVE FLOOR"
            print(f"{label:17s} {kind:18s} {np.mean(travels):7.1f} {p:11.2e} {o:11.2e} "
                  f"{b:11.2e}{flag}")
    return table


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    count = 5
    if "--general" in argv:
        at = argv.index("--general")
        count = int(argv[at + 1])
        del argv[at:at + 2]
    path = Path((argv or [EXAMPLES / "simulate.jsonl"])[0])
    records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    cli_states = command_line_states(path)
    table = defaultdict(lambda: np.zeros((2, 3)))
    for record, states in zip(records, cli_states, strict=True):
        trajectory = parse_trajectory(record)
        system = trajectory.system
        ref_fibres, ref_bases = reference_knots(system, trajectory.start_fibre,
                                                trajectory.start_base, trajectory.controls,
                                                trajectory.durations)
        cli = [parse_state(system, s, "state") for s in states]
        for row, (fibres, bases) in enumerate([([f for f, _ in cli], [b for _, b in cli]),
                                               propagated(trajectory)]):
            errors = [worst(system, f, np.asarray(b), g, np.asarray(h))
                      for f, b, g, h in zip(fibres, bases, ref_fibres, ref_bases, strict=True)]
            table[system.name][row] = np.maximum(table[system.name][row], np.max(errors, axis=0))
    print(f"{path.name}: {len(records)} trajectories; worst error at any piece boundary "
          "against DOP853 (rtol 1e-12)\n")
    print(f"{'system':8s} {'path':22s} {'position m':>11s} {'angle rad':>11s} {'base':>11s}")
    for name, rows in table.items():
        for label, (p, o, b) in zip(("ompl-spc simulate", "OMPL propagator"), rows):
            print(f"{name:8s} {label:22s} {p:11.2e} {o:11.2e} {b:11.2e}")
    general_accuracy(count)


if __name__ == "__main__":
    main()
