"""Command line: argument parsing, exit codes and the human-readable table.

Exit codes: 0 every requested model solved, 1 a solver did not converge, 2 bad input.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import loader
from .problem import NO_VALUE, ProblemError
from .result import prepare_directory, report
from .solver import MODELS, solve_models, watch_interrupt
from .verify import HEADING_TOL, POSITION_TOL, verify_all

EXIT_OK, EXIT_SOLVER, EXIT_INPUT = 0, 1, 2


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
    return parser


def _add_solve(sub) -> None:
    s = sub.add_parser("solve", help="solve one problem for one or both models")
    s.add_argument("problem", nargs="?", help="problem YAML (default: the bundled NVF car)")
    s.add_argument("--model", choices=["bicycle", "four_wheel", "both"], default="both")
    s.add_argument("-N", "--intervals", type=int, help="collocation intervals (overrides YAML)")
    s.add_argument("--out", type=Path, help="directory for result.json and trajectory CSVs")
    s.add_argument("--plot", action="store_true", help="write PNG plots into --out")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a problem value, e.g. --set vehicle.mass=350 (repeatable)")
    s.add_argument("--refine", action="store_true",
                   help="adaptive mesh refinement (as transcription.refine: true)")
    s.add_argument("--starts", type=int, default=1, metavar="K",
                   help="solve from K initial guesses and keep the best (local-minima guard)")
    s.add_argument("--verify", action="store_true",
                   help="re-integrate each solution with IDAS and check it (exit 1 if it fails)")
    s.add_argument("--verify-tol", type=float, default=POSITION_TOL, metavar="METRES",
                   help=f"largest allowed position deviation [m] (default {POSITION_TOL})")
    s.add_argument("--verify-heading-tol", type=float, default=HEADING_TOL, metavar="RAD",
                   help=f"largest allowed heading deviation [rad] (default {HEADING_TOL})")
    s.set_defaults(run=_solve)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        with watch_interrupt() as interrupted:
            code = args.run(args)
        if interrupted():  # Ctrl-C that CasADi turned into a failure status
            raise KeyboardInterrupt
        return code
    except ProblemError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def _solve(args) -> int:
    if args.plot and args.out is None:
        raise ProblemError("--plot", True, "needs --out DIR to write the figures into", "command line")
    for flag, value in (("--verify-tol", args.verify_tol),
                        ("--verify-heading-tol", args.verify_heading_tol)):
        if not (value > 0 and value < float("inf")):
            raise ProblemError(flag, value, "must be a finite number > 0", "command line")
    problem = _load(args, args.intervals)
    if args.out is not None:
        prepare_directory(args.out)
    models = _models(args)
    _check_starts(args.starts)
    results = solve_models(problem, models, starts=args.starts, refine=args.refine or None)
    checks = verify_all(results, problem, position_tol=args.verify_tol,
                        heading_tol=args.verify_heading_tol) if args.verify else {}
    summary = report(problem.name, results, checks)
    if args.out is not None:
        _write(args.out, summary, results, args.plot)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(table(problem.name, results, summary["radius_ratio"], checks))
        print(extras_table(results), end="")
        if args.out is not None:
            print(f"\nwrote {args.out}/result.json and trajectory_<model>.csv"
                  + (" and plots" if args.plot else ""))
    failed = [r for r in results.values() if not r.success]
    for r in failed:
        print(f"{r.model}: solver did not converge: {r.status} ({r.message})", file=sys.stderr)
    unverified = [v for v in checks.values() if not v.passed]
    for v in unverified:
        print(f"{v.model}: verification {v.status}: {v.reason}", file=sys.stderr)
    return EXIT_SOLVER if failed or unverified else EXIT_OK


def _add_sweep(sub) -> None:
    s = sub.add_parser("sweep", help="solve a grid of designs (warm-started, parallel, resumable)",
                       description="Sweep problem values: each --param/--values is one axis, "
                       "several make a full grid. Writes DIR/sweep.csv (a row per point and "
                       "model, appended as it finishes) and DIR/sweep.json.")
    s.add_argument("problem", nargs="?", help="problem YAML (default: the bundled NVF car)")
    s.add_argument("--param", dest="ranges", action="append", default=[],
                   metavar="KEY=START:STOP:COUNT",
                   help="sweep KEY over COUNT evenly spaced values, e.g. vehicle.mass=300:500:21")
    s.add_argument("--values", dest="lists", action="append", default=[],
                   metavar="KEY=V1,V2,...", help="sweep KEY over the listed values")
    s.add_argument("--model", choices=["bicycle", "four_wheel", "both"], default="both")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a base-problem value for the whole sweep (repeatable)")
    s.add_argument("-N", "--intervals", type=int, help="collocation intervals (overrides YAML)")
    s.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler tcp://HOST:PORT, or local:N for a LocalCluster of N "
                   "workers (needs the [distributed] extra); replaces --workers")
    s.add_argument("--out", type=Path, default=Path("sweep_out"),
                   help="output directory (default ./sweep_out)")
    s.add_argument("--resume", action="store_true",
                   help="skip the points already in DIR/sweep.csv and continue the sweep")
    s.add_argument("--plot", action="store_true", help="write the sweep figures into --out")
    s.add_argument("--starts", type=int, default=1, metavar="K",
                   help="also solve every point from K start points and keep the better "
                   "optimum (default 1: continuation only; slower)")
    s.set_defaults(run=_sweep)


def _sweep(args) -> int:
    from . import sweep  # the sweep machinery (and tqdm) only for this command

    if not args.ranges and not args.lists:
        raise ProblemError("--param", NO_VALUE, "give at least one --param KEY=START:STOP:COUNT "
                           "or --values KEY=V1,V2", "command line")
    if args.workers < 1:
        raise ProblemError("--workers", args.workers, "must be an integer >= 1", "command line")
    _check_starts(args.starts)
    axes = [sweep.parse_range(t) for t in args.ranges] + [sweep.parse_values(t) for t in args.lists]
    base = _load(args, args.intervals)
    outcome = sweep.run(base, axes, _models(args), args.out, args.workers, args.scheduler,
                        args.resume, starts=args.starts,
                        source=str(args.problem or loader.default_path()))
    n_done, n_failed = len(outcome.rows), len(outcome.failed)
    print(f"{n_done} solves recorded in {args.out / sweep.CSV_NAME} "
          f"({n_failed} failed, {outcome.wall_time:.1f} s)")
    for row in outcome.failed:
        at = ", ".join(f"{k}={row[k]}" for k in outcome.keys)
        print(f"failed: {row['model']} at {at}: {row['status']} ({row['message']})",
              file=sys.stderr)
    if args.plot and outcome.rows:
        from . import sweep_plots
        for path in sweep_plots.write_all(outcome, args.out):
            print(f"wrote {path}")
    if outcome.interrupted:
        print(f"interrupted: the finished points are in {args.out / sweep.CSV_NAME}; "
              "run again with --resume to continue", file=sys.stderr)
        return 130
    return EXIT_SOLVER if n_failed else EXIT_OK


def _load(args, intervals: int | None = None):
    """The command line's problem with its ``--set`` (and ``-N``) overrides, validated."""
    if intervals is not None and intervals < 2:
        raise ProblemError("-N", intervals, "must be an integer >= 2", "command line")
    overrides = dict(loader.parse_assignment(text) for text in args.sets)
    if intervals is not None:
        overrides["transcription.intervals"] = intervals
    return loader.load(args.problem, overrides)


def _models(args) -> tuple[str, ...]:
    return MODELS if args.model == "both" else (args.model,)


def _write(out: Path, summary: dict, results: dict, plot: bool) -> None:
    (out / "result.json").write_text(json.dumps(summary, indent=2) + "\n")
    for name, result in results.items():
        if result.trajectory:
            result.write_csv(out / f"trajectory_{name}.csv")
    if plot:
        from . import plots  # matplotlib only when asked for
        plots.write_all(results, out)


ROWS = (
    ("status", "", lambda r: r.status),
    ("effective radius R_eff", "m", lambda r: f"{r.effective_radius:.4f}"),
    ("steady-state radius", "m", lambda r: f"{r.steady_state_radius:.4f}"),
    ("road width", "m", lambda r: f"{r.width:.4f}"),
    ("final time", "s", lambda r: f"{r.final_time:.4f}"),
    ("peak lateral accel.", "g", lambda r: f"{r.max_lateral_acceleration / 9.81:.4f}"),
    ("steady-state lat. accel.", "g", lambda r: f"{r.steady_state_lateral_acceleration / 9.81:.4f}"),
    ("min wheel load", "N", lambda r: f"{r.min_wheel_load:.1f}"),
    ("limited by", "", lambda r: r.limited_by),
    ("iterations", "", lambda r: str(r.iterations)),
    ("build time", "s", lambda r: f"{r.build_time:.3f}"),
    ("solve time", "s", lambda r: f"{r.solve_time:.3f}"),
)


VERIFY_ROWS = (
    ("verification", "", lambda v: v.status),
    ("re-int. max position dev.", "m", lambda v: f"{v.max_position_deviation:.3e}"),
    ("re-int. max heading dev.", "rad", lambda v: f"{v.max_heading_deviation:.3e}"),
    ("re-int. final course err.", "rad", lambda v: f"{v.final_course_angle_error:.3e}"),
    ("slip excess between nodes", "rad", lambda v: f"{v.slip_violation:.2e}"),
    ("load excess between nodes", "N", lambda v: f"{v.wheel_load_violation:.2e}"),
)
"""Rows added by ``solve --verify`` (``verify.Verification``; nan: not measured)."""


def table(name: str, results: dict, ratio: float | None, verifications: dict | None = None) -> str:
    """Models side by side, one metric a row (then the verification rows, if any), then the
    four-wheel/bicycle radius ratio."""
    names = list(results)
    label_w = max(len(f"{label} [{unit}]") for label, unit, _ in ROWS + VERIFY_ROWS)
    col_w = max(14, *(len(n) for n in names))
    lines = [f"problem: {name}", f"{'':<{label_w}}" + "".join(f"  {n:>{col_w}}" for n in names)]
    sections = [(ROWS, results)] + ([(VERIFY_ROWS, verifications)] if verifications else [])
    for rows, source in sections:
        for label, unit, cell in rows:
            text = f"{label} [{unit}]" if unit else label
            lines.append(f"{text:<{label_w}}" + "".join(
                f"  {cell(source[n]) if n in source else '-':>{col_w}}" for n in names))
    if ratio is not None:
        lines.append(f"\nfour-wheel / bicycle radius ratio: {ratio:.4f}")
    return "\n".join(lines)


# --- multi-start, refinement and mesh convergence (issue 4) ------------------------------------

def _check_starts(starts: int) -> None:
    from .starts import MAX_STARTS
    if not 1 <= starts <= MAX_STARTS:
        raise ProblemError("--starts", starts, f"must be an integer in 1..{MAX_STARTS}",
                           "command line")


def extras_table(results: dict) -> str:
    """Lines for the multi-start spread and the refinement history, when they were run
    (empty otherwise)."""
    lines = []
    for name, r in results.items():
        if r.starts is not None:
            s = r.starts
            lines.append(f"{name}: {s['successes']}/{s['count']} starts solved, best "
                         f"'{s['best']}', {s['distinct_optima']} distinct optima")
            if s["final_time"] is not None:
                lines.append(f"  final time {s['final_time'][0]:.4f} .. {s['final_time'][1]:.4f}"
                             f" s, R_eff {s['effective_radius'][0]:.4f} .. "
                             f"{s['effective_radius'][1]:.4f} m")
        if r.refinement is not None:
            f = r.refinement
            steps = " -> ".join(f"{st['intervals']}" for st in f["steps"])
            last = f["steps"][-1]
            error = "nan" if last["max_error"] is None else f"{last['max_error']:.2e}"
            lines.append(f"{name}: refinement {'converged' if f['converged'] else 'NOT converged'}"
                         f" (tol {f['tolerance']:.1e}): intervals {steps}, max defect {error}")
    return "".join(f"{line}\n" for line in ([""] + lines if lines else []))


def _add_convergence(sub) -> None:
    s = sub.add_parser("convergence", help="mesh convergence study (N = 20 ... 320)",
                       description="Solve at N = 20, 40, 80, 160, 320 (each from the previous "
                       "solution), tabulate R_eff, T, iterations and solve time, and estimate "
                       "the observed order and Richardson-extrapolated limits.")
    s.add_argument("problem", nargs="?", help="problem YAML (default: the bundled NVF car)")
    s.add_argument("--model", choices=["bicycle", "four_wheel", "both"], default="both")
    s.add_argument("--intervals", default=None, metavar="N1,N2,...",
                   help="interval counts, at least three with a constant ratio "
                   "(default 20,40,80,160,320)")
    s.add_argument("--cold", action="store_true",
                   help="solve every level from the default guess, not from the previous level")
    s.add_argument("--out", type=Path, help="directory for convergence.json (and the plot)")
    s.add_argument("--plot", action="store_true", help="write convergence.png into --out")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a problem value (repeatable)")
    s.set_defaults(run=_convergence)


def _convergence(args) -> int:
    from . import convergence

    if args.plot and args.out is None:
        raise ProblemError("--plot", True, "needs --out DIR to write the figure into", "command line")
    levels = convergence.LEVELS
    if args.intervals is not None:
        levels = convergence.check_levels(_int_list(args.intervals))
    problem = _load(args)
    if args.out is not None:
        prepare_directory(args.out)
    models = _models(args)
    studies = [convergence.study(problem, m, levels, chained=not args.cold) for m in models]
    summary = {"problem": problem.name, "studies": {s.model: s.as_dict() for s in studies}}
    if args.out is not None:
        (args.out / "convergence.json").write_text(json.dumps(summary, indent=2) + "\n")
        if args.plot:
            convergence.plot(studies, args.out / "convergence.png")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(convergence.table(studies))
    failed = [(s.model, level) for s in studies for level in s.levels if not level.success]
    for model, level in failed:
        print(f"{model}: N={level.intervals}: solver did not converge: {level.status}",
              file=sys.stderr)
    return EXIT_SOLVER if failed else EXIT_OK


def _int_list(text: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",")]
    except ValueError:
        raise ProblemError("--intervals", text, "must be comma-separated integers, e.g. "
                           "20,40,80", "command line") from None
