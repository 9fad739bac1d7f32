"""The ``ompl-spc`` command line: one command per task, results on stdout or ``-o``,
progress and errors on stderr, exit status 0 solved, 1 valid but not solved, 2 bad input,
130 interrupted.

Heavy modules (OMPL, scipy, matplotlib, fcl, numba, Dask) are imported by the commands that
use them, so that ``--help`` and a small correction start quickly.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from ..core.errors import InputError
from ..formats.records import read_json_records
from . import demos
from .files import (
    check_output,
    check_output_folder,
    checked_stdout,
    flush_stdout,
    write_json_records,
    write_stdout,
)
from .interrupt import EXIT_INTERRUPTED, INTERRUPT
from .progress import Progress

DESCRIPTION = """\
Symmetry Path Correction (Seiler et al., IJRR 2012) for OMPL: paths of
nonholonomic robots (car, segway, steerable needle) that reach goals exactly.

commands:
  simulate TRAJECTORY         integrate a trajectory's controls, print its states
  correct PROBLEM             correct a path to reach its goal (SPC, Alg. 1 and 2)
  plan PROBLEM                plan with RRT-Correct or an OMPL control planner
  simplify PROBLEM            make an exact path shorter, still exact (SPC)
  track PROBLEM               closed-loop tracking with SPC as feedback
  benchmark PROBLEM_OR_SUITE  OMPL Benchmark campaign: logs, database, summary
  convert FILE.cfg            an OMPL.app problem file as a JSON planning problem
  demo NAME                   run a demo script and save its figures
  examples [--copy DIR]       list the shipped examples and suites, or copy them"""
EPILOG = """\
Files are JSON, or JSON Lines when they end in .jsonl (one problem a line, one
result a line, in order); plan and benchmark also read OMPL.app's .cfg files.
Exit status: 0 solved, 1 valid but not solved, 2 bad input or options (one line
on stderr), 130 interrupted (Ctrl-C or SIGTERM; what was done is written).
'ompl-spc COMMAND --help' lists a command's options."""

EXIT_OK, EXIT_UNSOLVED, EXIT_BAD_INPUT = 0, 1, 2
HINT = "run 'ompl-spc --help', or try 'ompl-spc demo car-correction'"
OUTPUT_HELP = {"simulate": "the states (final_state, states)",
               "correct": "the correction result (success, trajectory, errors)",
               "plan": "the plan result (solved, exact, trajectory, goal_error)",
               "simplify": "the simplified result (trajectory, cost_before, cost_after)",
               "track": "the tracking result (reached, final_state, errors)"}
OUTPUT_FILE = (": a JSON file (JSON Lines for a .jsonl problem file), written atomically; "
               "a device or FIFO is written in place (default: stdout)")
OBJECTIVES = ("duration", "length")
SEED_RANGE = 2**32
MAX_STATES = 1_000_000  # states ``simulate --step`` may write for one trajectory
MAX_SECONDS = 1e6
DEFAULT_RUNS, DEFAULT_TIME = 10, 10.0  # benchmark's --runs and --time


# --- option types: each names its option and its range ----------------------------------
def seconds(text):
    value = _float(text)
    if not (value > 0 and value <= MAX_SECONDS):
        raise argparse.ArgumentTypeError(f"must be > 0 and at most {MAX_SECONDS:g} s, "
                                         f"got {text}")
    return value


def seed(text):
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or not 0 <= value < SEED_RANGE:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, 2^32), got {text}")
    return value


def step(text):
    value = _float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _float(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, unless the help already says it."""

    def _get_help_string(self, action):
        if "default" in (action.help or "") or action.required or action.default is None \
                or action.default is False:
            return action.help
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """argparse with one error line (naming the option) and exit status 2."""

    def error(self, message):
        print(f"ompl-spc: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


# --- commands -----------------------------------------------------------------------------
def _check_step(record, args):
    """``--step`` small enough for the states it asks for, before any work starts."""
    durations = record.get("durations") if isinstance(record, dict) else None
    if not args.step or not isinstance(durations, list):
        return
    durations = [d for d in durations if isinstance(d, (int, float)) and math.isfinite(d)
                 and d > 0]
    count = sum(math.ceil(d / args.step) for d in durations) + 1
    if count > MAX_STATES:
        total = sum(durations)
        raise InputError("--step", f"would write {count} states for a {total:g} s trajectory "
                         f"(at most {MAX_STATES}): use --step >= {total / MAX_STATES:.3g}")


def _parse_simulate(record, args):
    """The trajectory, checked as ``correct`` checks its own: controls and base within the
    system's limits."""
    from ..formats import parse_trajectory
    from ..formats.trajectories import check_limits

    trajectory = parse_trajectory(record, "")
    try:
        check_limits(trajectory, "")
    except InputError as err:  # its fields are ".controls[i]" at the top level
        raise InputError(err.field.lstrip("."), err.reason) from None
    return trajectory


def _parse_correct(record, args):
    from ..formats import parse_correction_problem

    return parse_correction_problem(record)


def _parse_planning(record, args):
    from ..bridge.problem import parse_problem

    return parse_problem(record)


def _parse_simplify(record, args):
    from ..formats import is_plan_result, parse_simplify_problem

    planning = args.planning[record_number(args, record)] if is_plan_result(record) \
        and args.planning else None
    return parse_simplify_problem(record, planning)


def parses_with(parse):
    """``handler.parse(record, args)``: what ``_run_records`` calls on every record before
    the first one runs (a bad line of a batch is found before any work); the handler then
    gets what it returned."""
    def mark(handler):
        handler.parse = parse
        return handler
    return mark


@parses_with(_parse_simulate)
def _simulate(trajectory, args):
    from ..formats import knot_states_json, state_json

    system = trajectory.system
    if args.step:
        samples = trajectory.sample(args.step)
        states = [state_json(system, samples.fibre[i], samples.base[i])
                  for i in range(len(samples.base))]
    else:
        states = knot_states_json(trajectory)
    final = state_json(system, trajectory.final_fibre, trajectory.final_base)
    return {"final_state": final, "states": states}, None


@parses_with(_parse_correct)
def _correct(problem, args):
    from ..correction import CorrectionOptions, SolverOptions, correct
    from ..formats import correction_result_json

    options = CorrectionOptions(SolverOptions(method=args.method), seed=args.seed)
    work = {} if args.iterations is None else {"max_iterations": args.iterations}
    result = correct(problem.trajectory, problem.goal, problem.tolerance, scene=problem.scene,
                     original=problem.original, options=options, time_limit=args.time,
                     **work)
    verdict = None if result.success else f"{result.message} (stage {result.stage})"
    return correction_result_json(result), verdict


@parses_with(_parse_planning)
def _plan(problem, args):
    from ..bridge.planners import plan
    from ..formats import plan_result_json

    work = {} if args.iterations is None else {"max_iterations": args.iterations}
    with INTERRUPT.flag_only():
        result = plan(problem, args.planner, args.time, stop=INTERRUPT,
                      objective=args.optimize, **work)
    return plan_result_json(result), _plan_verdict(result, problem.tolerance)


def _plan_verdict(result, tolerance):
    """None for a verified exact plan, else what is wrong with it, in a few words."""
    if result.exact:
        return None
    if result.check is None:
        return f"no path in {result.time_s:.3g} s"
    path = "approximate path" if result.approximate else "path"
    if not result.check.collision_free:
        return f"the {path} collides"
    return (f"the {path} ends {result.check.errors.worst:.3g} from the goal (tolerance "
            f"{tolerance:g})")


@parses_with(_parse_simplify)
def _simplify(problem, args):
    from ..correction import simplify
    from ..formats import simplify_result_json

    work = {} if args.iterations is None else {"max_iterations": args.iterations}
    with INTERRUPT.flag_only():
        result = simplify(problem.trajectory, problem.goal, problem.tolerance,
                          scene=problem.scene, objective=args.objective, time_limit=args.time,
                          seed=args.seed, stop=INTERRUPT, **work)
    return simplify_result_json(result), None if result.success else result.message


def record_number(args, record) -> int:
    """Index of ``record`` among the problem file's records (``_pair_plans`` numbered
    them); the planning problem for it is ``args.planning`` at that index."""
    return args.numbers[id(record)] if len(args.planning) > 1 else 0


def _pair_plans(record, args):
    """Before any work: ``--problem``'s planning problems read once, and each record
    numbered, so that line k of plan results goes with line k of planning problems."""
    if not hasattr(args, "numbers"):
        args.numbers, args.planning = {}, []
        if args.planning_problem is not None:
            try:
                records, _ = read_json_records(args.planning_problem)
            except InputError as err:
                raise InputError("--problem", err.reason) from None
            for k, planning in enumerate(records, 1):
                if isinstance(planning, InputError):
                    raise InputError(f"--problem {args.planning_problem}: line {k}",
                                     planning.reason)
            args.planning = records
    args.numbers[id(record)] = len(args.numbers)
    if len(args.planning) > 1 and len(args.numbers) > len(args.planning):
        raise InputError("--problem", f"{args.planning_problem} holds "
                         f"{len(args.planning)} planning problems, fewer than the plan "
                         "results")


MAX_ERROR_LINES = 2  # bad lines reported one by one; the rest in one summary line


@parses_with(_parse_planning)
def _track(problem, args):
    from ..bridge.tracking import TrackingOptions, track
    from ..formats import track_result_json

    options = TrackingOptions(period=args.period, replan_after=args.replan_after,
                              open_loop=args.open_loop, estimate=not args.no_estimate)
    with INTERRUPT.flag_only():
        try:
            result = track(problem, seed=args.seed, options=options,
                           disturbance=problem.disturbance, stop=INTERRUPT,
                           plan_time=args.time)
        except RuntimeError as err:  # no plan given and RRT-Correct found none
            return {"reached": False, "error": str(err)}, str(err)
    verdict = None if result.reached else (f"not reached: the final position is "
                                           f"{result.errors.position:.3g} m from the goal "
                                           f"(tolerance {problem.tolerance:g})")
    return track_result_json(result, problem.system, args.seed), verdict


def _run_records(args, handler, check=None):
    """Each record of the problem file through ``handler``; results written in order.

    ``check(record, args)`` runs on every record first: an option that cannot work for some
    record stops the run before any work.  Then every record is parsed and checked
    (``handler.parse``) before the first one runs: a bad record is reported at once and gets
    ``{"error": ...}`` in its place, the others still run; stderr names the first
    ``MAX_ERROR_LINES`` and counts the rest.  ``handler(problem, args)`` returns (result,
    verdict): verdict None when solved, else why not; one line counts the problems not
    solved, with the first one's reason.  A ``"module:factory"`` system is also looked for
    in the problem file's folder.
    """
    try:
        records, is_lines = read_json_records(args.problem)
        for record in records:
            if check is not None:
                check(record, args)
    except InputError as err:
        return _bad_input(args.problem, err)
    folder = _problem_folder_on_path(args.problem)
    try:
        return _run_parsed(args, handler, records, is_lines)
    finally:
        if folder is not None and folder in sys.path:
            sys.path.remove(folder)


def _problem_folder_on_path(problem):
    """The problem file's folder, appended to ``sys.path`` (after the current folder and
    ``PYTHONPATH``) when not there yet: where its ``"module:factory"`` systems are looked
    for last.  Returns it when added."""
    folder = os.path.dirname(os.path.abspath(problem))
    if folder in sys.path or os.path.abspath(os.getcwd()) == folder:
        return None
    sys.path.append(folder)
    return folder


def _parse_all(args, handler, records, is_lines):
    """Every record parsed (or its ``InputError``), before any work; the bad ones reported."""
    parse = getattr(handler, "parse", None)
    problems, bad = [], 0
    for number, record in enumerate(records, 1):
        if not isinstance(record, InputError) and parse is not None:
            try:
                record = parse(record, args)
            except InputError as err:
                record = err
        if isinstance(record, InputError):
            bad += 1
            if bad <= MAX_ERROR_LINES:
                where = f"line {number}: " if is_lines else ""
                print(_error_line(args.problem, record, where), file=sys.stderr)
        problems.append(record)
    return problems, bad


def _run_parsed(args, handler, records, is_lines):
    problems, bad = _parse_all(args, handler, records, is_lines)
    if not is_lines and bad:
        return EXIT_BAD_INPUT
    progress = Progress(args.command, len(records), "problem",
                        quiet=getattr(args, "quiet", True))
    results, status, unsolved = [], EXIT_BAD_INPUT if bad else EXIT_OK, []
    try:
        for number, (record, problem) in enumerate(zip(records, problems), 1):
            where = f"line {number}: " if is_lines else ""
            if isinstance(problem, InputError):
                results.append({"error": str(problem)})
                continue
            try:
                result, verdict = handler(problem, args)
            except InputError as err:
                bad += 1
                if bad <= MAX_ERROR_LINES:
                    progress.write(_error_line(args.problem, err, where))
                results.append({"error": str(err)})
                status = EXIT_BAD_INPUT
                continue
            if isinstance(record, dict) and "id" in record:
                result = {"id": record["id"], **result}
            results.append(result)
            progress.done(f"{where}{verdict or 'solved'}")
            if verdict is not None:
                unsolved.append(f"{where}{verdict}")
                status = EXIT_UNSOLVED if status == EXIT_OK else status
            if INTERRUPT.requested:
                break
    except KeyboardInterrupt:  # anywhere in the loop: the results so far are written
        INTERRUPT.requested = True
    except Exception:
        if not INTERRUPT.requested:
            raise
        # the signal was raised inside a library that wraps it (numba: SystemError)
    finally:
        progress.close()
    if bad > MAX_ERROR_LINES:
        print(f"ompl-spc: error: {args.problem}: {bad - MAX_ERROR_LINES} more bad lines; "
              "their results hold the errors", file=sys.stderr)
    if results and (is_lines or status != EXIT_BAD_INPUT):
        write_json_records(results, is_lines, args.output)
    if INTERRUPT.requested:
        written = "results written" if results else "nothing written"
        print(f"ompl-spc: interrupted after {len(results)} of {len(records)} problems; "
              f"{written}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if unsolved:
        first = "first: " if len(unsolved) > 1 else ""
        print(f"ompl-spc: {args.problem}: {len(unsolved)} of {len(records)} problems not "
              f"solved ({first}{unsolved[0]})", file=sys.stderr)
    return status


def _error_line(path, err, where=""):
    return f"ompl-spc: error: {path}: {where}{err}"


def _bad_input(path, err, where=""):
    print(_error_line(path, err, where), file=sys.stderr)
    return EXIT_BAD_INPUT


def count(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return value


def runs(text):
    from .benchmark import MAX_RUNS

    value = count(text)
    if value > MAX_RUNS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_RUNS} (runs per planner "
                                         f"and problem), got {text}")
    return value


def jobs(text):
    value = count(text)
    cpus = os.cpu_count() or 1
    if value > cpus:
        raise argparse.ArgumentTypeError(f"must be at most {cpus} (the CPUs of this "
                                         f"machine), got {text}")
    return value


def planner_list(text):
    from ..bridge.planners import check_planner_name

    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("must name at least one planner")
    if len(set(names)) < len(names):
        raise argparse.ArgumentTypeError(f"names a planner twice: {text}")
    for name in names:
        try:
            check_planner_name(name, "--planners")
        except InputError as err:
            raise argparse.ArgumentTypeError(err.reason) from None
    return names


def _benchmark(args):
    from ..bridge.problem import parse_problem
    from .benchmark import MAX_CAMPAIGN_RUNS, campaign_size, run_campaign
    from .benchmark_report import write_report
    from .suites import problems as suite_problems

    problems = suite_problems(args.problem)
    source = Path(args.problem)
    _benchmark_defaults(args, source)
    for number, (name, problem) in enumerate(problems, 1):
        try:
            parse_problem(problem)
        except InputError as err:
            if not source.exists():  # a suite: name its problem
                where = [name]
            else:
                where = [f"line {number}"] if source.suffix == ".jsonl" else []
            raise InputError(": ".join([args.problem, *where, *filter(None, [err.field])]),
                             err.reason) from None
    planners = args.planners
    size = campaign_size(problems, planners, args.runs)
    if size > MAX_CAMPAIGN_RUNS:
        raise InputError("--runs", f"{len(problems)} problems x {len(planners)} planners x "
                         f"{args.runs} runs = {size} runs, more than a campaign may hold "
                         f"({MAX_CAMPAIGN_RUNS})")
    out = check_output_folder(args.output, args.force, "-o/--out")
    command = "ompl-spc " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["benchmark"] else \
        f"ompl-spc benchmark {args.problem}"
    progress = Progress("benchmark", size, "run", quiet=args.quiet)

    def finished(record):
        verdict = ("exact" if record.verified_exact else "approximate path"
                   if record.approximate else "not exact" if record.has_path else "no path")
        progress.done(f"{record.planner} on {record.problem_name} (#{record.run}): "
                      f"{verdict}, {record.time:.2f} s")

    try:
        with INTERRUPT.flag_only():
            campaign = run_campaign(problems, planners, args.runs, args.time, out, args.seed,
                                    args.jobs, args.cluster, on_run=finished, stop=INTERRUPT,
                                    objective=args.optimize)
    finally:
        progress.close()
    report = write_report(campaign, planners, problems, out, command)
    written = ", ".join(str(p) for p in [*campaign.logs, campaign.database] if p)
    write_stdout(f"{report}\n{len(campaign.records)} runs; OMPL logs and database: "
                 f"{written or 'none'}; summary: {out / 'summary.md'}\n")
    if campaign.interrupted:
        print(f"ompl-spc: interrupted after {len(campaign.records)} of {campaign.planned} runs; "
              "results written", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def _benchmark_defaults(args, source):
    """``--planners``, ``--runs`` and ``--time`` not given: a .cfg's [planner] and
    [benchmark] (its unknown planners named on one line and skipped), else the defaults."""
    from ..bridge.planners import PLANNERS, SETTABLE
    from .benchmark import DEFAULT_PLANNERS

    settings = {"time": None, "runs": None, "planners": None}
    if source.suffix == ".cfg" and source.is_file():
        from ..formats.cfg import cfg_benchmark

        try:
            settings = cfg_benchmark(source)
        except InputError as err:
            raise InputError(f"{source}: {err.field}", err.reason) from None
        own = [p for p in PLANNERS if p not in SETTABLE and "+" not in p]  # OMPL's planners
        known = [p for p in settings["planners"] if p in own]
        skipped = [p for p in settings["planners"] if p not in known]
        if skipped:
            print(f"ompl-spc: {source}: [planner] skips {', '.join(skipped)}: not among the "
                  f"OMPL control planners the ompl wheel can construct ({', '.join(own)})",
                  file=sys.stderr)
        settings["planners"] = [*SETTABLE, *known] if settings["planners"] else None
    if args.planners is None:
        args.planners = settings["planners"] or list(DEFAULT_PLANNERS)
    args.runs = args.runs or settings["runs"] or DEFAULT_RUNS
    args.time = args.time or settings["time"] or DEFAULT_TIME


def _convert(args):
    """``ompl-spc convert FILE.cfg``: the same problem as a JSON planning problem, its mesh
    paths relative to the output's folder."""
    from ..formats.cfg import cfg_problem

    if Path(args.problem).suffix != ".cfg":
        raise InputError("problem", f"{args.problem}: convert reads OMPL.app problem files "
                         "(.cfg)")
    try:
        problem = cfg_problem(args.problem, Path(args.output).parent if args.output
                              else Path.cwd())
    except InputError as err:
        return _bad_input(args.problem, err)
    write_json_records([problem], False, args.output)
    return EXIT_OK


def _demo(args):
    from .figures import check_format

    output = args.output or f"figures/{args.name}.png"
    check_format(output)
    check_output(output)
    outcome = demos.run(args.name, output)  # the script prints its result and figures
    if outcome["success"]:
        return EXIT_OK
    print(f"ompl-spc: demo {args.name}: not solved ({outcome['message']})", file=sys.stderr)
    return EXIT_UNSOLVED


def _examples(args):
    """``ompl-spc examples``: the list on stdout, or the copy and where it went."""
    from . import examples

    if args.copy is None:
        if args.force:
            raise InputError("--force", "goes with --copy DIR")
        write_stdout(examples.listing())
        return EXIT_OK
    target = examples.copy(args.copy, args.force)
    write_stdout(f"examples and suites copied to {target}: try 'ompl-spc correct "
                 f"{target / 'correct_car.json'}'\n")
    return EXIT_OK


class Version(argparse.Action):
    """``--version``: this package's and OMPL's versions, from the installed metadata."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **_):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print the versions of ompl-spc and of OMPL, and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib.metadata import PackageNotFoundError, version

        def of(name):
            try:
                return version(name)
            except PackageNotFoundError:
                return "not installed"

        print(f"ompl-spc {of('ompl-spc')} (ompl {of('ompl')})")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="ompl-spc", usage="%(prog)s [-h] [--version] COMMAND ...",
                    description=DESCRIPTION, epilog=EPILOG,
                    formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action=Version)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser,
                                     metavar="COMMAND", help=argparse.SUPPRESS,  # listed above
                                     prog="ompl-spc")
    for add in (_add_simulate, _add_correct, _add_plan, _add_simplify, _add_track,
                _add_benchmark, _add_convert, _add_demo, _add_examples):
        add(commands)
    return parser


# --- the options several commands share: one definition each ------------------------------
SAFETY_NET = "seconds per problem: a safety net far above the work"
WORK = ("which decides the answer whatever the machine's speed (default: the library's, "
        "5000)")


def _seed_option(sub, help_text):
    sub.add_argument("--seed", type=seed, default=0, metavar="N", help=help_text)


def _time_option(sub, default, help_text, *aliases):
    sub.add_argument("--time", *aliases, dest="time", type=seconds, default=default,
                     metavar="S", help=help_text)


def _iterations_option(sub, help_text):
    sub.add_argument("--iterations", type=count, default=None, metavar="N", help=help_text)


def _optimize_option(sub, help_text):
    sub.add_argument("--optimize", choices=OBJECTIVES, default=None, help=help_text)


def _quiet_option(sub, unit="problem"):
    sub.add_argument("-q", "--quiet", action="store_true",
                     help="no progress on stderr (default: a progress bar on a terminal, "
                     f"else one line per finished {unit})")


def _records_command(commands, name, metavar, help_text, handler, reads):
    """A command that reads a problem file of records and writes one result per record."""
    sub = commands.add_parser(name, help=help_text, description=help_text,
                              formatter_class=HelpFormatter)
    sub.add_argument("problem", metavar=metavar,
                     help=f"{reads}: a JSON file, or JSON Lines (one a line) when it ends "
                     "in .jsonl")
    sub.add_argument("-o", "--output", default=None, metavar="FILE",
                     help=OUTPUT_HELP.get(name, "the result") + OUTPUT_FILE)
    sub.set_defaults(handler=handler, check=None)
    return sub


# --- one function a command ---------------------------------------------------------------
def _add_simulate(commands):
    sim = _records_command(commands, "simulate", "TRAJECTORY", "integrate a trajectory",
                           _simulate, "trajectory")
    sim.add_argument("--step", type=step, default=None, metavar="S",
                     help="also sample states every S seconds (default: piece ends only)")
    sim.set_defaults(check=_check_step)


def _add_correct(commands):
    cor = _records_command(commands, "correct", "PROBLEM", "symmetry path correction (Alg. "
                           "1, or Alg. 2 with a scene)", _correct, "correction problem")
    cor.add_argument("--method", choices=("newton", "cg"), default="newton",
                     help="solver for the stretch factors")
    _seed_option(cor, "seed of the segment selections")
    _iterations_option(cor, f"solver iterations per problem: the work budget, {WORK}")
    _time_option(cor, 60.0, f"{SAFETY_NET} (--iterations)", "--time-budget")


def _add_plan(commands):
    pln = _records_command(commands, "plan", "PROBLEM", "plan with RRT-Correct or an OMPL "
                           "control planner", _plan, "planning problem")
    pln.add_argument("--planner", "--planners", dest="planner", default=None,
                     metavar="NAME",
                     help="rrt-correct-bi (the default: two trees), rrt-correct, rrt, kpiece, "
                     "est, rrt+spc, kpiece+spc, est+spc; RRT-Correct's planners take "
                     "settings: NAME:OPTION=VALUE[:OPTION=VALUE...]")
    _time_option(pln, 10.0, "seconds per problem: the planner's budget (RRT-Correct returns "
                 "at its first exact path, or after --iterations)")
    _iterations_option(pln, "RRT-Correct's tree iterations per problem, a bound on its work "
                       "that does not depend on the machine's speed (default: until --time)")
    _seed_option(pln, "seeds OMPL's random numbers (with N + 1: OMPL refuses 0)")
    _optimize_option(pln, "minimise the path's duration (s) or length (m): RRT-Correct then "
                     "searches until --time or --iterations and simplifies; +spc planners "
                     "simplify their corrected path (default: the first exact path)")
    _quiet_option(pln)


def _add_simplify(commands):
    smp = _records_command(commands, "simplify", "PROBLEM", "make an exact path cheaper, "
                           "still exact: shortcuts and stretch optimisation by SPC", _simplify,
                           "correction problem whose trajectory reaches its goal, or plan "
                           "result (with --problem)")
    smp.add_argument("--problem", dest="planning_problem", default=None, metavar="FILE",
                     help="the planning problem(s) a plan result solved (goal, tolerance, "
                     "scene); JSON Lines pair with the results line by line")
    smp.add_argument("--objective", choices=OBJECTIVES, default="duration",
                     help="what to minimise: duration (s) or length (m the robot travels)")
    _iterations_option(smp, f"work per problem (solver iterations and their like), {WORK}")
    _time_option(smp, 60.0, SAFETY_NET)
    _seed_option(smp, "seed of the shortcuts and corrections")
    smp.set_defaults(check=_pair_plans)
    _quiet_option(smp)


def _add_track(commands):
    trk = _records_command(commands, "track", "PROBLEM", "closed-loop tracking under "
                           "disturbances, SPC as feedback (paper section 7)", _track,
                           "tracking problem")
    _seed_option(trk, "seed of the disturbances (and OMPL's, with N + 1)")
    trk.add_argument("--open-loop", action="store_true",
                     help="execute the plan without corrections, for comparison")
    trk.add_argument("--period", type=seconds, default=0.5, metavar="S",
                     help="seconds between corrections")
    trk.add_argument("--replan-after", type=count, default=3, metavar="N",
                     help="failed corrections in a row before replanning")
    trk.add_argument("--no-estimate", action="store_true",
                     help="correct with the nominal model (no online estimate of its error)")
    _time_option(trk, 300.0, "seconds the first plan may take when the problem has none: a "
                 "safety net far above RRT-Correct's work")
    _quiet_option(trk)


def _add_benchmark(commands):
    from .benchmark import DEFAULT_PLANNERS, MAX_RUNS
    from .suites import names as suite_names

    bench = commands.add_parser(
        "benchmark", help="OMPL Benchmark campaign of planners on problems",
        description="OMPL Benchmark runs of planners on a problem file or a built-in suite "
        f"({', '.join(suite_names())}); writes OMPL's logs, its SQLite database, runs.jsonl, "
        "plots and a summary into the folder -o DIR", formatter_class=HelpFormatter)
    bench.add_argument("problem", metavar="PROBLEM_OR_SUITE",
                       help="planning problem file (.json, .jsonl) or suite name")
    bench.add_argument("--planners", "--planner", dest="planners", type=planner_list,
                       default=None,
                       metavar="A,B", help="comma-separated planner names (default: "
                       f"{','.join(DEFAULT_PLANNERS)}; for a .cfg, rrt-correct, rrt-correct-bi "
                       "and the OMPL planners of its [planner])")
    bench.add_argument("--runs", type=runs, default=None, metavar="N",
                       help=f"runs per planner and problem, at most {MAX_RUNS} (default: "
                       f"{DEFAULT_RUNS}, or a .cfg's run_count)")
    _time_option(bench, None, f"seconds per run, each planner's budget (default: "
                 f"{DEFAULT_TIME:g}, or a .cfg's time_limit)")
    bench.add_argument("-o", "--out", "--output", dest="output", required=True,
                       metavar="DIR", help="new (or empty) folder for logs, database and plots")
    bench.add_argument("--force", action="store_true",
                       help="write into DIR even if it holds files (those of the same "
                       "names are replaced)")
    _seed_option(bench, "campaign seed; each run's OMPL seed follows from it, the problem, "
                 "the planner and the run index")
    bench.add_argument("--jobs", type=jobs, default=1, metavar="N",
                       help="parallel worker processes, at most the number of CPUs")
    _optimize_option(bench, "set this optimisation objective on every run: RRT-Correct "
                     "searches on for the whole --time and simplifies, +spc planners "
                     "simplify; their cost against time goes into the progress table")
    bench.add_argument("--cluster", default=None, metavar="ADDRESS",
                       help="Dask scheduler address (tcp://host:port) to run on instead "
                       "(default: this machine)")
    _quiet_option(bench, "run")
    bench.set_defaults(run=_benchmark)


def _add_convert(commands):
    conv = commands.add_parser("convert", help="an OMPL.app problem file as a JSON planning "
                               "problem", description="write an OMPL.app problem configuration "
                               "(.cfg) as a JSON planning problem (mesh paths relative to the "
                               "output's folder)", formatter_class=HelpFormatter)
    conv.add_argument("problem", metavar="FILE.cfg", help="OMPL.app problem configuration")
    conv.add_argument("-o", "--output", default=None, metavar="FILE",
                      help="JSON file, written atomically (default: stdout)")
    conv.set_defaults(run=_convert)


def _add_demo(commands):
    demo = commands.add_parser("demo", help="run a demo and save its figures",
                               description="run a demo (a script in demos/) and save its "
                               "figures", formatter_class=HelpFormatter)
    demo.add_argument("name", choices=demos.names(), metavar="NAME",
                      help=f"one of {', '.join(demos.names())}")
    demo.add_argument("-o", "--output", default=None, metavar="FILE",
                      help="main figure file; its suffix sets the format "
                      "(default: figures/NAME.png)")
    demo.set_defaults(run=_demo)


def _add_examples(commands):
    ex = commands.add_parser("examples", help="list the shipped examples and suites, or copy "
                             "them", description="list the example problems and benchmark "
                             "suites that ship with ompl-spc, one line each, or copy them into "
                             "a folder (for a wheel, whose copy sits in site-packages)",
                             formatter_class=HelpFormatter)
    ex.add_argument("--copy", default=None, metavar="DIR",
                    help="copy every example and suite into DIR, a new or empty folder")
    ex.add_argument("--force", action="store_true",
                    help="with --copy: write into DIR even if it holds files (those of the "
                    "same names are replaced)")
    ex.set_defaults(run=_examples)


def _check_options(args):
    """Checks that need more than one option's text, before any work starts."""
    if args.command == "plan" and args.planner is None:
        from ..bridge.planners import DEFAULT_PLANNER

        args.planner = DEFAULT_PLANNER
    if getattr(args, "planner", None) is not None:
        from ..bridge.planners import check_planner_name, takes_iterations

        if ":" not in args.planner.partition(",")[0] and "," in args.planner:
            raise InputError("--planner", f"plan runs one planner, got {args.planner!r} "
                             "(benchmark --planners A,B compares several)")
        check_planner_name(args.planner)
        if getattr(args, "iterations", None) is not None and not takes_iterations(args.planner):
            raise InputError("--iterations", "counts RRT-Correct's tree iterations: only "
                             "with --planner rrt-correct or rrt-correct-bi")
    if getattr(args, "output", None) is not None and args.command not in ("demo", "benchmark"):
        check_output(args.output)


def main(argv=None) -> int:
    """The command line on ``argv`` (default: ``sys.argv``); returns the exit status.

    Interrupted as the program itself (``argv`` None), a command that ran in this process
    exits at once after writing and flushing: the interpreter's teardown of scipy, numba
    and OMPL takes up to a second, which a Ctrl-C should not wait for.  (``benchmark``
    runs in worker processes and has little to tear down; skipping its teardown would
    leave multiprocessing's semaphores to a warning.)
    """
    parser = build_parser()
    words = sys.argv[1:] if argv is None else list(argv)
    if not words:  # bare ``ompl-spc``
        sys.stderr.write(parser.format_usage())
        print(f"ompl-spc: error: no command given: {HINT}", file=sys.stderr)
        return EXIT_BAD_INPUT
    args = argparse.Namespace(command=words[0])
    try:
        args = parser.parse_args(argv)
        with checked_stdout():
            status = _run(args)
    except ModuleNotFoundError as err:  # an optional package missing: one line, exit 2
        line = _missing_package(err, args)
        if line is None:
            raise
        print(line, file=sys.stderr)
        return EXIT_BAD_INPUT
    try:  # what print left in stdout's buffer: a full device or a closed pipe fails here
        flush_stdout()
    except InputError as err:
        print(f"ompl-spc: error: {err}", file=sys.stderr)
        status = EXIT_BAD_INPUT if status != EXIT_INTERRUPTED else status
    if status == EXIT_INTERRUPTED and argv is None and args.command != "benchmark":
        sys.stderr.flush()
        os._exit(status)
    return status


# optional packages a command may need: module -> (what it is for, pip package)
PACKAGES = {"ompl": ("(OMPL's bindings)", "ompl"),
            "fcl": ("for collisions with obstacles", "python-fcl"),
            "scipy": ("(SciPy)", "scipy"), "numba": ("(Numba)", "numba"),
            "trimesh": ("for mesh obstacles", "trimesh"),
            "collada": ("for COLLADA (.dae) meshes", "pycollada"),
            "matplotlib": ("for figures", "matplotlib"), "tqdm": ("for progress", "tqdm"),
            "dask": ("for --cluster", "'ompl-spc[cluster]'"),
            "distributed": ("for --cluster", "'ompl-spc[cluster]'")}


def _missing_package(err: ModuleNotFoundError, args):
    """One line naming a missing package and how to install it; None when the missing
    module is not a package this program knows (a bug: its traceback is shown)."""
    import re

    name = err.name
    if not name:  # a finder that raised without naming the module
        found = re.search(r"module named '([^']+)'", str(err))
        name = found.group(1) if found else ""
    top = name.partition(".")[0]
    if top not in PACKAGES:
        return None
    what, pip = PACKAGES[top]
    where = f"{args.problem}: " if top == "fcl" and getattr(args, "problem", None) else ""
    return (f"ompl-spc: error: {where}{args.command} needs the Python package {top!r} {what}, "
            f"which is not installed: pip install {pip}")


def _run(args) -> int:
    try:
        _check_options(args)
    except InputError as err:
        print(f"ompl-spc: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    INTERRUPT.install()
    try:
        if args.command in ("plan", "demo", "track"):
            from ompl import util as ou

            ou.setLogLevel(ou.LogLevel.LOG_WARN)  # OMPL's info lines go to stdout
            if getattr(args, "seed", None) is not None:
                ou.RNG.setSeed(args.seed + 1)  # before any planner or sampler exists
        if hasattr(args, "run"):
            return args.run(args)
        return _run_records(args, args.handler, args.check)
    except InputError as err:
        print(f"ompl-spc: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception:
        if not INTERRUPT.requested:
            raise
        print("ompl-spc: interrupted", file=sys.stderr)  # raised inside a library that wraps it
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print("ompl-spc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
