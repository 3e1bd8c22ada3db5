"""Strategies above the single solve: retries with other option sets of the NLP solver, and
solving from several start points to keep the best optimum.

The minimum-time U-turn has distinct local optima that differ in the exit: a gentle exit
(monotone course angle) and a countersteer exit (the course overshoots the exit heading and a
countersteer brings it back), and either can be the faster one (docs/validation.md §4.1).
:func:`solve_starts` solves the same NLP from the first K of :data:`STARTS`, keeps the lowest
objective and reports what each start found, the spread of T and R_eff, how many distinct
optima there were and whether the starts agreed. The default strategy is its first
DEFAULT_STARTS starts: the circle guess, the exit start and the free exit's optimum (a
portfolio of structured starts, each of which misses on some designs); :func:`better` compares two
solutions of one problem solved in different scales (continuation).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..config.errors import ArgumentError
from ..config.loader import override
from ..config.schema import Problem
from ..ocp import manoeuvre as manoeuvre_of
from ..ocp.base import Start
from . import nlp
from .nlp import Solution


def solve_robust(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
                 warm: dict | None = None, fractions: np.ndarray | None = None,
                 start: Start | None = None, first: str = "cold",
                 backoff: np.ndarray | None = None, warm_kind: str = "warm") -> Solution:
    """``nlp.solve`` with retries: ``warm_kind`` from the warm start (if one is given; 'hold'
    for the same NLP's own solution with its limits tightened), then ``first`` (an option
    set for the start, e.g. 'guided'), then cold, then the fallback option set; the first
    success is returned, else the last failure. ``attempts`` lists the option sets tried and
    ``iterations``/``solve_time`` add up all attempts. ``fractions`` (the mesh) and
    ``start`` apply to every attempt without a warm start, ``backoff`` (the path limits'
    tightening, ``nlp.solve``) to every attempt."""
    kinds = tuple(dict.fromkeys(((warm_kind,) if warm else ()) + (first, "cold", "fallback")))
    tried, iterations, solve_time = [], 0, 0.0
    for kind in kinds:
        result = nlp.solve(problem, model, intervals, warm if kind == warm_kind else None,
                           kind, fractions, start, backoff)
        tried.append(kind)
        iterations += max(result.iterations, 0)
        solve_time += result.solve_time
        if result.success:
            break
    return replace(result, attempts=tuple(tried), iterations=iterations, solve_time=solve_time)


# --- multistart ------------------------------------------------------------------------------

STARTS = ("default", "exit", "free_exit", "other_objective", "compress_0.96", "radius_0.97",
          "compress_0.93", "slow_ramp", "radius_1.05", "overshoot")
"""Start points, in the order they are tried (``starts=K`` uses the first K):

- ``default``: the steady-state circle of docs/model.md §9;
- ``exit``: the manoeuvre's exit start (``UTurn.exit_start``: the countersteer exit built in),
  solved with the 'guided' option set so IPOPT keeps its structure;
- ``other_objective``: the optimum of the other objective (width for a time problem and vice
  versa) on the same mesh, interpolated; for the NVF bicycle a path whose course angle
  overshoots the exit heading and is brought back by a countersteer;
- ``compress_F``: the ``default`` start's optimum with its time axis scaled by F (the same
  path driven faster, with a faster steer), which pushes IPOPT towards shorter turns;
- ``radius_F``: the circle guess at F times the steady-state radius;
- ``free_exit``: the optimum with a free exit (no straight-running end condition);
- ``slow_ramp``: the circle guess with the steer ramped in and out at half the rate limit;
- ``overshoot``: the circle guess driven 5 deg past the exit heading.
"""

MAX_STARTS = len(STARTS)

DEFAULT_STARTS = 3
"""The default strategy: the first three of STARTS (the circle, the exit start and the free
exit's optimum). On the NVF car the bicycle's best turn is found from the exit start only and,
since the four-wheel model has the steered front track's moment, the four-wheel car's from the
free exit only (2.5824 s against 2.6154 s from the other two; docs/validation.md §4)."""

START_KIND = {"exit": "guided"}
"""The option set of a start's first attempt (the others: 'cold')."""

DISTINCT_TOL = 1e-4
"""Two successful starts are the same optimum if their final times agree to this relative
tolerance [-] (R_eff is a flat direction of the objective, so T is the sharper label)."""


def check_starts(starts) -> int:
    """``starts`` if it is an integer in 1..MAX_STARTS; else an ArgumentError."""
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) \
            or not 1 <= starts <= MAX_STARTS:
        raise ArgumentError("starts", starts, f"must be an integer in 1..{MAX_STARTS}")
    return int(starts)


def _circle(problem: Problem, model: str, intervals: int | None, factor: float = 1.0,
            rate: float = 1.0, heading: float = 0.0) -> Start:
    """The default circle start at ``factor`` times the steady radius, with the steer ramped at
    ``rate`` times the rate limit and the heading ``heading`` [rad] beyond the target."""
    tr = nlp.transcription(problem, model, intervals)
    manoeuvre = tr.ocp.manoeuvre
    _, guess = nlp.reference(problem, tr)
    return manoeuvre.start(problem, guess.scaled(factor),
                           steer_rate=problem.vehicle.max_steer_rate * rate,
                           heading_change=min(problem.manoeuvre.heading_change + heading,
                                              2 * math.pi))


def _optimum_of(problem: Problem, model: str, intervals: int | None,
                changes: dict) -> Start | None:
    """The optimum of ``problem`` with ``changes`` as a start, or None if it fails."""
    alt = override(problem, changes)
    result = solve_robust(alt, model, intervals)
    if not result.success:
        return None
    return result.polynomial().start()


def _compressed(result: Solution, factor: float) -> Start:
    """``result``'s path with its time axis scaled by ``factor`` (the steer rate by 1/F)."""
    poly = result.polynomial()
    return replace(poly, t_mesh=poly.t_mesh * factor, T=poly.T * factor,
                   u=poly.u / factor).start()


def start_point(name: str, problem: Problem, model: str, intervals: int | None = None,
                default: Solution | None = None) -> Start | None:
    """The start of ``name``: None for the manoeuvre's default start, or if the start cannot
    be made (``compress_F`` without a solved ``default``, or a failed auxiliary solve)."""
    if name == "default":
        return None
    if name == "exit":
        tr = nlp.transcription(problem, model, intervals)
        _, guess = nlp.reference(problem, tr)
        return tr.ocp.manoeuvre.exit_start(problem, guess)
    if name == "other_objective":
        other = "width" if problem.manoeuvre.objective == "time" else "time"
        return _optimum_of(problem, model, intervals, {"manoeuvre.objective": other})
    if name == "free_exit":
        if problem.manoeuvre.exit == "free":
            return None
        return _optimum_of(problem, model, intervals, {"manoeuvre.exit": "free"})
    if name.startswith("compress_"):
        if default is None or not default.success:
            return None
        return _compressed(default, float(name.split("_")[1]))
    if name.startswith("radius_"):
        return _circle(problem, model, intervals, factor=float(name.split("_")[1]))
    if name == "slow_ramp":
        return _circle(problem, model, intervals, rate=0.5)
    if name == "overshoot":
        return _circle(problem, model, intervals, heading=math.radians(5))
    raise ArgumentError("start", name, f"must be one of {STARTS}")


def starts_of(problem: Problem, starts: int) -> tuple[str, ...]:
    """The first ``starts`` of ``STARTS`` the problem's manoeuvre has: all of them for a
    manoeuvre whose optima come in known branches (``branches``: the U-turn's, whose other
    starts are built on its circle, exit and objectives), its default start only otherwise."""
    names = STARTS[:check_starts(starts)]
    return names if manoeuvre_of(problem).branches else names[:1]


def distinct(times: list[float], tol: float = DISTINCT_TOL) -> int:
    """Number of clusters of ``times`` whose neighbours differ by more than ``tol`` relative."""
    t = np.sort(np.asarray(times, float))
    if t.size == 0:
        return 0
    return 1 + int(np.sum(np.diff(t) > tol * np.abs(t[1:])))


def solve_starts(problem: Problem, model: str = "four_wheel", starts: int = DEFAULT_STARTS,
                 intervals: int | None = None, fractions: np.ndarray | None = None,
                 previous: Start | None = None) -> Solution:
    """Solve from the first ``starts`` of ``STARTS`` and return the successful solution with
    the lowest objective (or the first failure if none succeeds); its ``starts`` entry holds
    every run and the spread: min/max T [s] and R_eff [m] over the successes, the count of
    distinct optima (``DISTINCT_TOL``) and whether the starts ``agreed`` (one optimum).

    ``fractions``: the mesh every start is solved on (interval lengths as fractions of T;
    None: the problem's grading). ``previous``: one more start, tried first and named
    'previous' (a coarser mesh's solution moved onto this one: refinement, convergence), so
    a branch the chain is on is kept unless a start finds a better one."""
    runs, results, total_time = [], [], 0.0
    default = None
    names = (("previous",) if previous is not None else ()) + starts_of(problem, starts)
    for name in names:
        if name == "previous":
            start = previous
        else:
            start = start_point(name, problem, model, intervals, default)
        if name != "default" and start is None:
            runs.append({"start": name, "success": False, "status": "no_start_point"})
            continue
        r = solve_robust(problem, model, intervals, fractions=fractions, start=start,
                         first=START_KIND.get(name, "cold"))
        total_time += r.solve_time
        J = r.objective if r.success else math.nan
        size = r.metrics() if r.success else {}
        runs.append({"start": name, "success": r.success, "status": r.status,
                     "objective": J if r.success else None,
                     "final_time": r.final_time if r.success else None,
                     "effective_radius": size.get("effective_radius"),
                     "iterations": r.iterations, "attempts": list(r.attempts)})
        results.append((name, r, J))
        if name == "default":
            default = r
    good = [(name, r, J) for name, r, J in results if r.success]
    if good:
        # the first start (in the order tried) that reaches the lowest objective: ties within
        # round-off keep the earlier one (the previous solution, then the default)
        lowest = min(J for _, _, J in good)
        best_name, best, _ = next(item for item in good if item[2] <= lowest + 1e-9 * abs(lowest))
        T = [r.final_time for _, r, _ in good]
        R = [r.metrics().get("effective_radius", math.nan) for _, r, _ in good]
        spread = {"final_time": [min(T), max(T)], "effective_radius": [min(R), max(R)],
                  "distinct_optima": distinct(T), "agreed": distinct(T) == 1}
    else:
        best_name, best, _ = results[0]
        spread = {"final_time": None, "effective_radius": None, "distinct_optima": 0,
                  "agreed": False}
    info = {"count": len(names), "successes": len(good), "best": best_name, **spread,
            "total_solve_time": total_time, "runs": runs}
    return replace(best, starts=info, solve_time=total_time,
                   iterations=sum(max(r.iterations, 0) for _, r, _ in results))


def improves(candidate: Solution, incumbent: dict) -> bool:
    """Whether ``candidate`` is a better solve of the problem ``incumbent`` (a warm state
    {w, P, ...}) solved: a lower NLP objective, the candidate expressed in the incumbent's
    scales (a warm start keeps its neighbour's, so raw objectives are not comparable); ties
    within 1e-9 relative keep the incumbent."""
    if not candidate.success:
        return False
    tr = candidate.transcription
    P = incumbent["P"]
    J_old = tr.objective(incumbent["w"], P)
    return tr.objective(tr.rescaled(candidate.w, candidate.P, P), P) < J_old - 1e-9 * abs(J_old)


def better(a: Solution, b: Solution) -> Solution:
    """The better of two solves of one problem (:func:`improves`); a failure loses; ties keep
    ``a``."""
    if not a.success:
        return b if b.success else a
    return b if improves(b, a.warm) else a
