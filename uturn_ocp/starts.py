"""Local-minima guard: solve from several initial guesses and keep the best.

The minimum-time U-turn has distinct local optima that differ in the exit (docs/model.md §12).
``solve_starts`` solves the same NLP from up to ``len(STARTS)`` different start points, keeps
the lowest objective among the successful solves and reports the spread of T and R_eff and
how many distinct optima were found.
"""
from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from . import loader, mesh, solver
from .problem import Problem
from .result import Result
from .transcription import Guess

STARTS = ("default", "other_objective", "compress_0.96", "radius_0.97", "compress_0.93",
          "free_exit", "slow_ramp", "radius_1.05", "overshoot")
"""Start points, in the order they are tried (``starts=K`` uses the first K):

- ``default``: the steady-state circle of docs/model.md §9;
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

DISTINCT_TOL = 1e-4
"""Two successful starts are the same optimum if their final times agree to this relative
tolerance [-] (R_eff is a flat direction of the objective, so T is the sharper label)."""


def objective(tr, w: np.ndarray, P: np.ndarray) -> float:
    """The NLP objective J (scaled time or width plus the steer-rate penalty) at ``w``."""
    f = ca.Function("J", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["f"]])
    return float(f(w, P))


def _circle(problem: Problem, model: str, factor: float = 1.0, rate: float = 1.0,
            heading: float = 0.0):
    """``initial(tr, P)``: the default circle guess at ``factor`` times the steady radius,
    with the steer ramped at ``rate`` times the rate limit and the heading ``heading`` [rad]
    beyond the target."""
    _, g = solver.steady_guess(problem, model)
    guess = Guess(g.radius * factor, g.beta / factor, g.r / factor, g.delta / factor,
                  g.ay / factor)
    shaped = loader.override(problem, {
        "vehicle.max_steer_rate": problem.vehicle.max_steer_rate * rate,
        "manoeuvre.heading_change": min(problem.manoeuvre.heading_change + heading,
                                        2 * math.pi)})

    def initial(tr, P):
        return tr.initial_guess(shaped, guess, P)
    return initial


def _optimum_of(problem: Problem, model: str, intervals: int | None, changes: dict):
    """``initial(tr, P)`` from the optimum of ``problem`` with ``changes``, or None if it
    fails."""
    alt = loader.override(problem, changes)
    result = solver.solve_robust(alt, model, intervals)
    if not result.success:
        return None
    tr = solver.transcription(alt, model, intervals)
    return mesh.interpolator(mesh.Polynomial.of_result(tr, result))


def _compressed(tr, result: Result, factor: float):
    """``initial(tr, P)``: ``result``'s path with the time axis scaled by ``factor``."""
    poly = mesh.Polynomial.of_result(tr, result)
    faster = replace(poly, t_mesh=poly.t_mesh * factor, T=poly.T * factor,
                     u=poly.u / factor)
    return mesh.interpolator(faster)


def start_point(name: str, problem: Problem, model: str, intervals: int | None = None,
                default: Result | None = None):
    """The ``initial`` callable of start ``name``: None for the solver's default guess, or if
    the start cannot be made (``compress_F`` without a solved ``default`` Result, or a failed
    auxiliary solve)."""
    if name == "default":
        return None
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
        tr = solver.transcription(problem, model, intervals)
        return _compressed(tr, default, float(name.split("_")[1]))
    if name.startswith("radius_"):
        return _circle(problem, model, factor=float(name.split("_")[1]))
    if name == "slow_ramp":
        return _circle(problem, model, rate=0.5)
    if name == "overshoot":
        return _circle(problem, model, heading=math.radians(5))
    raise ValueError(f"start must be one of {STARTS}, got {name!r}")


def distinct(times: list[float], tol: float = DISTINCT_TOL) -> int:
    """Number of clusters of ``times`` whose neighbours differ by more than ``tol`` relative."""
    t = np.sort(np.asarray(times, float))
    if t.size == 0:
        return 0
    return 1 + int(np.sum(np.diff(t) > tol * np.abs(t[1:])))


def solve_starts(problem: Problem, model: str = "four_wheel", starts: int = 3,
                 intervals: int | None = None) -> Result:
    """Solve from the first ``starts`` of ``STARTS`` and return the successful Result with the
    lowest objective (or the first failure if none succeeds); its ``starts`` entry holds every
    run and the spread: min/max T [s] and R_eff [m] over the successes and the count of
    distinct optima (``DISTINCT_TOL``)."""
    if not isinstance(starts, (int, np.integer)) or not 1 <= starts <= MAX_STARTS:
        raise ValueError(f"starts must be an integer in 1..{MAX_STARTS}, got {starts!r}")
    tr = solver.transcription(problem, model, intervals)
    runs, results, total_time = [], [], 0.0
    default = None
    for name in STARTS[:starts]:
        initial = start_point(name, problem, model, intervals, default)
        if name != "default" and initial is None:
            runs.append({"start": name, "success": False, "status": "no_start_point"})
            continue
        r = solver.solve_robust(problem, model, intervals, initial=initial)
        total_time += r.solve_time
        J = objective(tr, r.warm["w"], r.warm["P"]) if r.success else math.nan
        runs.append({"start": name, "success": r.success, "status": r.status,
                     "objective": J if r.success else None,
                     "final_time": r.final_time if r.success else None,
                     "effective_radius": r.effective_radius if r.success else None,
                     "iterations": r.iterations})
        results.append((name, r, J))
        if name == "default":
            default = r
    good = [(name, r, J) for name, r, J in results if r.success]
    if good:
        # the first start (in STARTS order) that reaches the lowest objective: ties within
        # round-off keep the default
        lowest = min(J for _, _, J in good)
        best_name, best, _ = next(item for item in good if item[2] <= lowest + 1e-9 * abs(lowest))
        T = [r.final_time for _, r, _ in good]
        R = [r.effective_radius for _, r, _ in good]
        spread = {"final_time": [min(T), max(T)], "effective_radius": [min(R), max(R)],
                  "distinct_optima": distinct(T)}
    else:
        best_name, best, _ = results[0]
        spread = {"final_time": None, "effective_radius": None, "distinct_optima": 0}
    info = {"count": starts, "successes": len(good), "best": best_name, **spread,
            "total_solve_time": total_time, "runs": runs}
    return replace(best, starts=info)
