"""Command line: argument parsing, the command line's own syntax, exit codes and printing.

Exit codes: 0 every requested model solved, 1 a solver did not converge (or a check failed),
2 bad input, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM, handled as Ctrl-C: what is
finished is kept). Library errors name their arguments (``ArgumentError``); here,
and only here, they are given the names of the flags.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from . import config, workflows
from .analysis import convergence
from .analysis.verify import HEADING_TOL, POSITION_TOL
from .config.errors import NO_VALUE, ArgumentError, ProblemError
from .models import PAIR, registry
from .output import OutputError, dumps, prepare_directory
from .report import (convergence_table, disagreements, extras_table, report,
                     sensitivity_table, solve_table, warnings, write_convergence, write_solve)
from .solve import interrupts
from .solve.strategies import DEFAULT_STARTS, MAX_STARTS
from .studies.executors import WORKERS_PER_CORE, check_workers, usable_cores
from .studies.grid import MAX_POINTS, Axis

EXIT_OK, EXIT_SOLVER, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143
COMMAND_LINE = "command line"

FLAGS = {"intervals": "-N", "axes": "--param", "levels": "--intervals", "models": "--model"}
"""Library argument -> flag, where the flag is not ``--<argument>``."""


def flag(argument: str) -> str:
    return FLAGS.get(argument, "--" + argument.replace("_", "-"))


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line as one line with exit code 2."""

    def error(self, message):
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m uturn_ocp",
                     description="Tightest constant-speed U-turn: bicycle vs four-wheel model.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_solve(sub)
    _add_sweep(sub)
    _add_convergence(sub)
    _add_tyre(sub)
    return parser


def _add_common(s, default_out: Path | None = None) -> None:
    """The problem, ``--model``, ``--set`` and ``-N`` of every subcommand."""
    s.add_argument("problem", nargs="?", help="problem YAML (default: the bundled NVF car)")
    s.add_argument("--model", choices=[*registry.names(), "both"], default="both",
                   help=f"one registered model, or both (default): {PAIR} for the U-turn, "
                   f"{registry.FREE_PAIR} for the free-speed manoeuvres")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a problem value, e.g. --set vehicle.mass=350 (repeatable)")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    with interrupts.terminate_as_interrupt():
        code = _run(args)
    if code == EXIT_INTERRUPTED and interrupts.terminated():
        return EXIT_TERMINATED
    return code


def _stopped() -> str:
    """What stopped the run, for its one line on stderr."""
    return "terminated (SIGTERM)" if interrupts.terminated() else "interrupted"


def _run(args) -> int:
    try:
        with interrupts.watch() as interrupted:
            code = args.run(args)
        if interrupted() and code != EXIT_INTERRUPTED:  # Ctrl-C that CasADi turned into a
            raise KeyboardInterrupt                      # failure status (not yet reported)
        return code
    except ArgumentError as exc:
        print(f"error: {exc.renamed(flag, COMMAND_LINE)}", file=sys.stderr)
        return EXIT_INPUT
    except ProblemError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except OutputError as exc:  # a full disk, a file that cannot be written
        print(f"error: {exc.strerror}", file=sys.stderr)
        return EXIT_SOLVER
    except KeyboardInterrupt:
        print(_stopped(), file=sys.stderr)
        return EXIT_INTERRUPTED


# --- the command line's own syntax ----------------------------------------------------------

def parse_assignment(text: str) -> tuple[str, object]:
    """``'vehicle.mass=350'`` -> ``('vehicle.mass', 350)``; the value is read as YAML."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ProblemError("--set", text, "must look like key.path=value", COMMAND_LINE)
    try:
        return key.strip(), config.parse_yaml(value, COMMAND_LINE)
    except ProblemError as exc:
        raise ProblemError(f"--set {key.strip()}", value,
                           f"value is not valid YAML: {exc.allowed}", COMMAND_LINE) from None


def parse_range(text: str) -> Axis:
    """``'vehicle.mass=300:500:21'`` -> 21 values from 300 to 500 kg (both ends included)."""
    key, spec = _split(text, "--param", "KEY=START:STOP:COUNT")
    parts = spec.split(":")
    if len(parts) != 3:
        raise ProblemError(f"--param {key}", spec, "must be START:STOP:COUNT", COMMAND_LINE)
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise ProblemError(f"--param {key}", spec, "START and STOP must be numbers and COUNT "
                           "an integer", COMMAND_LINE) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ProblemError(f"--param {key}", spec, "START and STOP must be finite", COMMAND_LINE)
    if count < 1 or (count == 1 and start != stop):
        raise ProblemError(f"--param {key}", spec, "COUNT must be >= 2 (or 1 with START = "
                           "STOP)", COMMAND_LINE)
    if count > MAX_POINTS:
        raise ProblemError(f"--param {key}", spec, f"COUNT must be at most {MAX_POINTS} (the "
                           "largest sweep grid)", COMMAND_LINE)
    return Axis.linspace(key, start, stop, count)


def parse_values(text: str) -> Axis:
    """``'tyre.grip.k_mu=0,-0.1,-0.2'`` -> those values (each read as YAML)."""
    key, spec = _split(text, "--values", "KEY=V1,V2,...")
    values = []
    for item in spec.split(","):
        try:
            values.append(parse_assignment(f"{key}={item.strip()}")[1])
        except ProblemError:
            raise ProblemError(f"--values {key}", item, "is not a valid value",
                               COMMAND_LINE) from None
    if not item.strip() or any(v is None for v in values):
        raise ProblemError(f"--values {key}", spec, "needs a non-empty value between commas",
                           COMMAND_LINE)
    return Axis(key, tuple(values))


def _split(text: str, option: str, form: str) -> tuple[str, str]:
    key, sep, spec = text.partition("=")
    if not sep or not key.strip() or not spec.strip():
        raise ProblemError(option, text, f"must look like {form}", COMMAND_LINE)
    return key.strip(), spec.strip()


def _int_list(text: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",")]
    except ValueError:
        raise ProblemError("--intervals", text, "must be comma-separated integers, e.g. "
                           "20,40,80", COMMAND_LINE) from None


def _overrides(args, intervals: int | None = None) -> dict:
    """The command line's ``--set`` (and ``-N``) values by key."""
    if intervals is not None and intervals < 2:
        raise ProblemError("-N", intervals, "must be an integer >= 2", COMMAND_LINE)
    overrides = dict(parse_assignment(text) for text in args.sets)
    if intervals is not None:
        overrides["transcription.intervals"] = intervals
    return overrides


def _load(args, overrides: dict):
    """The command line's problem with its overrides, validated."""
    return workflows.load_problem(args.problem, overrides, override_source=COMMAND_LINE)


def _models(args, problem) -> tuple[str, ...]:
    """The requested model, or for ``both`` the pair the problem's manoeuvre takes."""
    return workflows.default_models(problem) if args.model == "both" else (args.model,)


def _needs_out(args, what: str) -> None:
    if args.plot and args.out is None:
        raise ProblemError("--plot", True, f"needs --out DIR to write {what} into", COMMAND_LINE)


# --- solve ----------------------------------------------------------------------------------

def _add_solve(sub) -> None:
    s = sub.add_parser("solve", help="solve one problem for one or both models")
    _add_common(s)
    s.add_argument("-N", "--intervals", type=int, help="collocation intervals (overrides YAML)")
    s.add_argument("--out", type=Path, help="directory for result.json and trajectory CSVs")
    s.add_argument("--plot", action="store_true", help="write PNG plots into --out")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--refine", action="store_true",
                   help="adaptive mesh refinement (as transcription.refine: true)")
    s.add_argument("--starts", type=int, default=DEFAULT_STARTS, metavar="K",
                   help=f"solve from K start points and keep the best (default "
                   f"{DEFAULT_STARTS}: the circle, the exit start and the free exit; up to {MAX_STARTS})")
    s.add_argument("--sensitivities", action="store_true",
                   help="derivatives of T, R_eff and W with respect to every design value, "
                   "from the KKT system of each solution (docs/sensitivities.md)")
    s.add_argument("--jobs", type=int, default=None, metavar="J",
                   help="processes that solve the models side by side (default: one per "
                   "model, up to the CPU cores this process may use; 1: one after the other)")
    s.add_argument("--verify", action="store_true",
                   help="re-integrate each solution with IDAS and check it (exit 1 if it fails)")
    s.add_argument("--verify-tol", type=float, default=POSITION_TOL, metavar="METRES",
                   help=f"largest allowed position deviation [m] (default {POSITION_TOL})")
    s.add_argument("--verify-heading-tol", type=float, default=HEADING_TOL, metavar="RAD",
                   help=f"largest allowed heading deviation [rad] (default {HEADING_TOL})")
    s.set_defaults(run=_solve)


def _solve(args) -> int:
    _needs_out(args, "the figures")
    for option, value in (("--verify-tol", args.verify_tol),
                          ("--verify-heading-tol", args.verify_heading_tol)):
        if not (value > 0 and value < float("inf")):
            raise ProblemError(option, value, "must be a finite number > 0", COMMAND_LINE)
    if args.jobs is not None and args.jobs < 1:
        raise ProblemError("--jobs", args.jobs, "must be an integer >= 1", COMMAND_LINE)
    overrides = _overrides(args, args.intervals)
    problem = _load(args, overrides)
    if args.out is not None:
        prepare_directory(args.out)
    jobs = args.jobs or usable_cores()
    how = dict(starts=args.starts, refine=args.refine or None,
               sensitivities=args.sensitivities, jobs=jobs)
    if args.verify:
        results, checks = workflows.solve_and_verify(
            problem, _models(args, problem), **how, position_tol=args.verify_tol,
            heading_tol=args.verify_heading_tol)
    else:
        results, checks = workflows.solve_models(problem, _models(args, problem), **how), {}
    summary = report(problem.name, results, checks, overrides)
    if args.out is not None:
        write_solve(args.out, summary, results, args.plot)
    if args.json:
        print(dumps(summary))
    else:
        print(solve_table(problem.name, results, summary["radius_ratio"], checks, overrides))
        print(extras_table(results), end="")
        print(sensitivity_table(results), end="")
        if args.out is not None:
            print(f"\nwrote {args.out}/result.json and trajectory_<model>.csv"
                  + (" and plots" if args.plot else ""))
    for line in warnings(results) + disagreements(results):
        print(line, file=sys.stderr)
    failed = [r for r in results.values() if not r.success]
    for r in failed:
        what = "no result" if r.status == workflows.WORKER_DIED else "solver did not converge"
        print(f"{r.model}: {what}: {r.status} ({r.message})", file=sys.stderr)
    unverified = [v for v in checks.values() if not v.passed]
    for v in unverified:
        print(f"{v.model}: verification {v.status}: {v.reason}", file=sys.stderr)
    return EXIT_SOLVER if failed or unverified else EXIT_OK


# --- sweep ----------------------------------------------------------------------------------

def _add_sweep(sub) -> None:
    s = sub.add_parser("sweep", help="solve a grid of designs (warm-started, parallel, resumable)",
                       description="Sweep problem values: each --param/--values is one axis, "
                       "several make a full grid. Writes DIR/sweep.csv (a row per point and "
                       "model, appended as it finishes) and DIR/sweep.json.")
    _add_common(s)
    s.add_argument("--param", dest="ranges", action="append", default=[],
                   metavar="KEY=START:STOP:COUNT",
                   help="sweep KEY over COUNT evenly spaced values, e.g. vehicle.mass=300:500:21")
    s.add_argument("--values", dest="lists", action="append", default=[],
                   metavar="KEY=V1,V2,...", help="sweep KEY over the listed values")
    s.add_argument("-N", "--intervals", type=int, help="collocation intervals (overrides YAML)")
    s.add_argument("--workers", type=int, default=1,
                   help=f"local worker processes (default 1; at most {WORKERS_PER_CORE} per "
                   "CPU core, and never more than the chains that can run at once)")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler tcp://HOST:PORT, or local:N for a LocalCluster of N "
                   "workers (needs the [distributed] extra); replaces --workers")
    s.add_argument("--out", type=Path, default=Path("sweep_out"),
                   help="output directory (default ./sweep_out)")
    s.add_argument("--resume", action="store_true",
                   help="skip the points already in DIR/sweep.csv and continue the sweep")
    s.add_argument("--plot", action="store_true", help="write the sweep figures into --out")
    s.add_argument("--starts", type=int, default=DEFAULT_STARTS, metavar="K",
                   help=f"start points of the cold solve at every point (default "
                   f"{DEFAULT_STARTS}: the circle, the exit start and the free exit)")
    s.add_argument("--strategy", choices=["best", "continuation"], default="best",
                   help="best: every point the best of a cold solve and warm starts from both "
                   "neighbours (default); continuation: a one-way warm chain (faster, can "
                   "stay on a slower branch)")
    s.set_defaults(run=_sweep)


def _sweep(args) -> int:
    from .studies import CSV_NAME

    if not args.ranges and not args.lists:
        raise ProblemError("--param", NO_VALUE, "give at least one --param KEY=START:STOP:COUNT "
                           "or --values KEY=V1,V2", COMMAND_LINE)
    check_workers(args.workers)
    axes = [parse_range(t) for t in args.ranges] + [parse_values(t) for t in args.lists]
    base = _load(args, _overrides(args, args.intervals))
    outcome = workflows.run_sweep(base, axes, _models(args, base), args.out, args.workers,
                                  args.scheduler, args.resume, starts=args.starts,
                                  source=str(args.problem or config.default_path()),
                                  strategy=args.strategy)
    n_done, n_failed = len(outcome.rows), len(outcome.failed)
    print(f"{n_done} solves recorded in {args.out / CSV_NAME} "
          f"({n_failed} failed, {outcome.wall_time:.1f} s)")
    for row in outcome.rows:
        if row.get("optima", 1) > 1:
            at = ", ".join(f"{k}={row[k]}" for k in outcome.keys)
            print(f"{row['model']} at {at}: the candidates reached {row['optima']} distinct "
                  f"optima ({row['candidates']}); kept {row['source']}", file=sys.stderr)
    for row in outcome.failed:
        at = ", ".join(f"{k}={row[k]}" for k in outcome.keys)
        print(f"failed: {row['model']} at {at}: {row['status']} ({row['message']})",
              file=sys.stderr)
    if args.plot and outcome.rows:
        from .report import sweep_plots
        for path in sweep_plots.write_all(outcome, args.out):
            print(f"wrote {path}")
    if outcome.interrupted:
        print(f"{_stopped()}: the finished points are in {args.out / CSV_NAME}; "
              "run again with --resume to continue", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_SOLVER if n_failed else EXIT_OK


# --- convergence ----------------------------------------------------------------------------

def _add_convergence(sub) -> None:
    s = sub.add_parser("convergence", help="mesh convergence study (N = 20 ... 320)",
                       description="Solve at N = 20, 40, 80, 160, 320 (each from the previous "
                       "solution), tabulate R_eff, T, iterations and solve time, and estimate "
                       "the observed order and Richardson-extrapolated limits.")
    _add_common(s)
    s.add_argument("--intervals", default=None, metavar="N1,N2,...",
                   help="interval counts, at least three with a constant ratio "
                   "(default 20,40,80,160,320)")
    s.add_argument("--cold", action="store_true",
                   help="solve every level from the default guess, not from the previous level")
    s.add_argument("--out", type=Path, help="directory for convergence.json (and the plot)")
    s.add_argument("--plot", action="store_true", help="write convergence.png into --out")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.set_defaults(run=_convergence)


def _convergence(args) -> int:
    _needs_out(args, "the figure")
    levels = convergence.LEVELS if args.intervals is None else _int_list(args.intervals)
    problem = _load(args, _overrides(args))
    models = _models(args, problem)
    levels = convergence.check_levels(levels, problem, models)
    if args.out is not None:
        prepare_directory(args.out)
    studies = [convergence.study(problem, m, levels, chained=not args.cold) for m in models]
    summary = {"problem": problem.name, "studies": {s.model: s.as_dict() for s in studies}}
    if args.out is not None:
        write_convergence(args.out, summary, studies, args.plot)
    if args.json:
        print(dumps(summary))
    else:
        print(convergence_table(studies))
    failed = [(s.model, level) for s in studies for level in s.levels if not level.success]
    for model, level in failed:
        print(f"{model}: N={level.intervals}: solver did not converge: {level.status}",
              file=sys.stderr)
    return EXIT_SOLVER if failed else EXIT_OK


# --- tyre -------------------------------------------------------------------------------------

def _add_tyre(sub) -> None:
    s = sub.add_parser("tyre", help="summarise and plot a Magic Formula 6.1/6.2 tyre (.tir)",
                       description="Read a .tir strictly (docs/tyres.md) and print the peak "
                       "friction, stiffnesses, load sensitivity and peak slips; --plot draws "
                       "the curves.")
    s.add_argument("tir", type=Path, help="tyre property file (.tir, FITTYP 61 or 62, SI units)")
    s.add_argument("--plot", type=Path, metavar="OUT.png", help="write the curves to this PNG")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.set_defaults(run=_tyre)


def _tyre(args) -> int:
    from .config.tir import read_tir
    from .report.tyres import summary, tyre_table

    tir = read_tir(args.tir)
    data = summary(tir)
    if args.plot is not None:
        from .report.tyre_plots import write_tyre_figure
        write_tyre_figure(tir, args.plot)
        data["plot"] = str(args.plot)
    if args.json:
        print(dumps(data))
    else:
        print(tyre_table(data))
        if args.plot is not None:
            print(f"\nwrote {args.plot}")
    return EXIT_OK
