"""The ``ompl-spc`` command line (SPEC section 3).

Every command reads JSON, or JSON Lines when the file ends in ``.jsonl`` (one problem a
line, one result a line, same order).  Exit status: 0 solved, 1 valid but not solved,
2 bad input (one line on stderr naming the file, the field and what is wrong).
"""

from __future__ import annotations

import argparse
import sys

from .errors import InputError

EXIT_OK, EXIT_UNSOLVED, EXIT_BAD_INPUT = 0, 1, 2


def _simulate(record, args):
    from .io import knot_states_json, parse_trajectory

    trajectory = parse_trajectory(record, "")
    system = trajectory.system
    if args.step:
        _, fibre, base, _ = trajectory.sample(args.step)
        states = [system.state_json(fibre[i], base[i]) for i in range(len(base))]
    else:
        states = knot_states_json(trajectory)
    final = system.state_json(trajectory.final_fibre, trajectory.final_base)
    return {"final_state": final, "states": states}, True


def _correct(record, args):
    from .io import parse_correction_problem
    from .spc import SPCOptions, correct

    problem = parse_correction_problem(record)
    options = SPCOptions(method=args.method, seed=args.seed, time_budget=args.time_budget)
    result = correct(problem.trajectory, problem.goal_fibre, problem.tolerance, options,
                     scene=problem.scene, original=problem.original)
    return result.to_json(), result.success


def _plan(record, args):
    from .planning import plan
    from .problem import load_problem

    result, _ = plan(load_problem(record), args.planner, args.time)
    return result, result["exact"]


def _run_records(args, handler):
    from .io import read_json_records, write_json_records

    try:
        records, is_lines = read_json_records(args.problem)
    except InputError as err:
        return _bad_input(args.problem, err)
    results, status = [], EXIT_OK
    for number, record in enumerate(records, 1):
        try:
            if isinstance(record, InputError):
                raise record
            result, solved = handler(record, args)
        except InputError as err:
            where = f"line {number}: " if is_lines else ""
            _bad_input(args.problem, err, where)
            results.append({"error": str(err)})
            status = EXIT_BAD_INPUT
            continue
        results.append(result)
        if not solved and status == EXIT_OK:
            status = EXIT_UNSOLVED
    if is_lines or status != EXIT_BAD_INPUT:
        write_json_records(results, is_lines, args.output)
    return status


def _bad_input(path, err, where=""):
    print(f"ompl-spc: error: {path}: {where}{err}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _demo(args):
    from .demos import DEMOS

    out = args.output or f"figures/{args.name}.png"
    result = DEMOS[args.name](out)
    print(f"{args.name}: {result.message}; figure saved to {out}")
    return EXIT_OK if result.success else EXIT_UNSOLVED


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ompl-spc", description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)

    def command(name, help_text, handler):
        sub = commands.add_parser(name, help=help_text)
        sub.add_argument("problem", help="JSON file, or JSON Lines when it ends in .jsonl")
        sub.add_argument("-o", "--output", help="result file (default: stdout)")
        sub.set_defaults(handler=handler)
        return sub

    sim = command("simulate", "integrate a trajectory", _simulate)
    sim.add_argument("--step", type=float, default=None,
                     help="also sample states every STEP seconds (default: piece ends only)")
    cor = command("correct", "symmetry path correction (Alg. 1, or Alg. 2 with a scene)",
                  _correct)
    cor.add_argument("--method", choices=("newton", "cg"), default="newton")
    cor.add_argument("--seed", type=int, default=0)
    cor.add_argument("--time-budget", type=float, default=2.0, help="seconds per problem")
    pln = command("plan", "plan with RRT-Correct or an OMPL control planner", _plan)
    pln.add_argument("--planner", default="rrt-correct",
                     help="rrt-correct, rrt, kpiece, est, rrt+spc, kpiece+spc, est+spc")
    pln.add_argument("--time", type=float, default=10.0, help="seconds per problem")
    pln.add_argument("--seed", type=int, default=None, help="seeds OMPL's random numbers")

    from .demos import DEMOS

    demo = commands.add_parser("demo", help="run a demo and save its figure")
    demo.add_argument("name", choices=sorted(DEMOS))
    demo.add_argument("-o", "--output", help="figure file (default: figures/NAME.png)")
    demo.set_defaults(run=_demo)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command in ("plan", "demo"):
        from ompl import util as ou

        ou.setLogLevel(ou.LogLevel.LOG_WARN)  # OMPL's info lines go to stdout
        if getattr(args, "seed", None) is not None:
            ou.RNG.setSeed(args.seed)  # before any planner or sampler exists (once per process)
    if hasattr(args, "run"):
        return args.run(args)
    return _run_records(args, args.handler)


if __name__ == "__main__":
    sys.exit(main())
