"""IPOPT on the parametric NLP: built once per structure, solved many times; never exits.

``solve(problem, model)`` returns a :class:`Result` whatever IPOPT does: a failure is a status,
not an exception (bad input is rejected earlier, by the loader).
"""
from __future__ import annotations

import math
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, replace
from functools import lru_cache

import casadi as ca
import numpy as np

from . import steady_state, vehicles
from .problem import G, Problem
from .result import Result
from .transcription import Guess, Structure, Transcription, build
from .vehicles import WHEELS

MODELS = ("bicycle", "four_wheel")

IPOPT_STATUS = {
    "Solve_Succeeded": (True, "optimal solution found"),
    "Solved_To_Acceptable_Level": (True, "solved to IPOPT's acceptable tolerance"),
    "Infeasible_Problem_Detected": (False, "the turn is infeasible (constraints contradict)"),
    "Search_Direction_Becomes_Too_Small": (False, "search direction became too small"),
    "Diverging_Iterates": (False, "iterates diverged"),
    "Feasible_Point_Found": (False, "feasible point found, not optimal"),
    "Maximum_Iterations_Exceeded": (False, "iteration limit reached (solver.max_iter)"),
    "Restoration_Failed": (False, "feasibility restoration failed"),
    "Error_In_Step_Computation": (False, "error in step computation"),
    "Maximum_CpuTime_Exceeded": (False, "CPU time limit reached"),
    "Maximum_WallTime_Exceeded": (False, "wall time limit reached"),
    "Not_Enough_Degrees_Of_Freedom": (False, "too few degrees of freedom"),
    "Invalid_Problem_Definition": (False, "invalid problem definition"),
    "Invalid_Option": (False, "invalid IPOPT option (solver.ipopt)"),
    "Invalid_Number_Detected": (False, "NaN or Inf in a function evaluation"),
    "Unrecoverable_Exception": (False, "unrecoverable exception in IPOPT"),
    "NonIpopt_Exception_Thrown": (False, "exception outside IPOPT"),
    "Insufficient_Memory": (False, "out of memory"),
    "Internal_Error": (False, "IPOPT internal error"),
}
"""IPOPT return status -> (success, message)."""

WHEEL_LIFT_TOL = 1e-3
"""A wheel whose minimum load is below this fraction of m g has lifted."""


@dataclass
class Built:
    transcription: Transcription
    solver: ca.Function
    build_time: float


LIGHT_MUMPS = {"mumps_permuting_scaling": 0, "mumps_scaling": 8}
"""MUMPS without its MC64 permuting scaling, which costs more than the factorization of these
KKT systems, keeping its cheap iterative row/column scaling (measured on 18 cold NVF solves:
4.6 s against 6.4 s with MUMPS' defaults; with no scaling at all one of them took 30 times
longer per iteration)."""

OPTION_SETS = {
    "cold": dict(LIGHT_MUMPS),
    # from a converged neighbour: start the barrier small and keep the point (and its
    # multipliers) where it is instead of pushing it into the interior
    "warm": {**LIGHT_MUMPS, "warm_start_init_point": "yes", "mu_init": 1e-5,
             "mu_strategy": "adaptive", "warm_start_bound_push": 1e-6,
             "warm_start_mult_bound_push": 1e-6, "warm_start_slack_bound_push": 1e-6},
    # the last resort for a point that failed cold: another barrier strategy, more room from
    # the bounds, and MUMPS with its default scaling (different linear algebra)
    "fallback": {"mu_strategy": "adaptive", "bound_push": 1e-2, "bound_frac": 1e-2},
}
"""IPOPT options added to the problem's own ``solver`` settings, per kind of attempt."""


def ipopt_options(settings, kind: str = "cold") -> dict:
    """CasADi nlpsol options: the problem's ``solver`` settings plus ``OPTION_SETS[kind]``;
    the problem's ``solver.ipopt`` entries win over both."""
    opts = {"ipopt.max_iter": settings.max_iter, "ipopt.tol": settings.tol,
            "ipopt.print_level": settings.print_level, "ipopt.sb": "yes",
            "print_time": False}
    if kind == "fallback":
        opts["ipopt.max_iter"] = 3 * settings.max_iter
    opts.update({f"ipopt.{k}": v for k, v in OPTION_SETS[kind].items()})
    opts.update({f"ipopt.{k}": v for k, v in settings.ipopt.items()})
    return opts


@lru_cache(maxsize=32)
def _transcription(structure: Structure) -> tuple[Transcription, float]:
    start = time.perf_counter()
    return build(structure), time.perf_counter() - start


@lru_cache(maxsize=96)
def _build(structure: Structure, options: tuple) -> Built:
    tr, build_time = _transcription(structure)
    start = time.perf_counter()
    solver = ca.nlpsol(f"uturn_{structure.model}", "ipopt", tr.nlp, dict(options))
    return Built(tr, solver, build_time + time.perf_counter() - start)


def built(problem: Problem, model: str, intervals: int | None = None,
          kind: str = "cold") -> Built:
    """The (cached) NLP and its IPOPT solver for this problem's structure and option set.

    The transcription is built once per structure and shared by the option sets.
    """
    options = tuple(sorted(ipopt_options(problem.solver, kind).items()))
    return _build(Structure.of(problem, model, intervals), options)


def transcription(problem: Problem, model: str, intervals: int | None = None) -> Transcription:
    """The (cached) NLP of this problem's structure, without building an IPOPT solver."""
    return _transcription(Structure.of(problem, model, intervals))[0]


def steady_guess(problem: Problem, model: str) -> tuple[steady_state.SteadyState, Guess]:
    ss = steady_state.numerical(problem, model)
    if ss.success and math.isfinite(ss.radius) and ss.ay > 0:
        return ss, Guess(ss.radius, ss.beta, ss.r, ss.delta, ss.ay)
    V = problem.manoeuvre.speed
    R = V * V / G
    return ss, Guess(R, 0.0, V / R, problem.vehicle.wheelbase / R, G)


def _can_warm(warm_start: Result | None, tr: Transcription) -> bool:
    return (warm_start is not None and bool(warm_start.warm)
            and warm_start.warm["w"].size == tr.lbw.size)


_INTERRUPTS: list = []


def _on_sigint(signum, frame):
    _INTERRUPTS.append(signum)
    raise KeyboardInterrupt


@contextmanager
def watch_interrupt():
    """Yields ``interrupted()``: whether Ctrl-C came during the block (or an enclosing one).

    CasADi catches a KeyboardInterrupt raised inside IPOPT (or a rootfinder) and returns a
    failure status instead, which would read as a failed solve, be retried and be recorded.
    Callers check ``interrupted()`` after the call and raise KeyboardInterrupt themselves.
    Works in the main thread with Python's default handler; elsewhere (pool workers ignore
    SIGINT; Dask runs tasks in threads) it always reports False.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    handler = signal.getsignal(signal.SIGINT)
    if handler is _on_sigint:  # nested in another watch: share its record
        yield lambda: bool(_INTERRUPTS)
        return
    if handler is not signal.default_int_handler:
        yield lambda: False
        return
    _INTERRUPTS.clear()
    signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield lambda: bool(_INTERRUPTS)
    finally:
        signal.signal(signal.SIGINT, handler)


def solve(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
          warm_start: Result | None = None, kind: str | None = None,
          fractions: np.ndarray | None = None, initial=None) -> Result:
    """Tightest U-turn of ``model`` ('bicycle' or 'four_wheel') for ``problem``: one attempt.

    ``warm_start``: a solved Result of the same structure to start from (primal and dual);
    ``kind``: the IPOPT option set (``OPTION_SETS``), by default 'warm' with a usable warm
    start and 'cold' without one. ``fractions``: interval lengths as fractions of T (N values
    summing to 1; None: the problem's graded default mesh, ``transcription.graded``); a new
    mesh with the same N needs no rebuild.
    ``initial``: ``initial(transcription, P) -> x0``, a primal start point used instead of the
    default guess when there is no usable warm start (e.g. ``mesh.interpolator``).
    """
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    tr = transcription(problem, model, intervals)
    warm = _can_warm(warm_start, tr)
    kind = kind or ("warm" if warm else "cold")
    if kind not in OPTION_SETS:
        raise ValueError(f"kind must be one of {tuple(OPTION_SETS)}, got {kind!r}")
    b = built(problem, model, intervals, kind)
    ss, guess = steady_guess(problem, model)
    P = tr.parameters(problem, guess, fractions)
    args = dict(p=P, lbx=tr.lbw, ubx=tr.ubw, lbg=tr.lbg, ubg=tr.ubg)
    if warm:
        args.update(x0=warm_start.warm["w"], lam_x0=warm_start.warm["lam_x"],
                    lam_g0=warm_start.warm["lam_g"])
        # keep the scales the warm point was solved in, so it is the same point
        P = args["p"] = tr.with_scales(P, warm_start.warm["P"])
    elif initial is not None:
        args["x0"] = np.clip(np.asarray(initial(tr, P), dtype=float).ravel(), tr.lbw, tr.ubw)
    else:
        args["x0"] = tr.initial_guess(problem, guess, P)
    start = time.perf_counter()
    with watch_interrupt() as interrupted:
        try:
            sol = b.solver(**args)
            stats = b.solver.stats()
            status = stats.get("return_status", "unknown")
            iterations = int(stats.get("iter_count", -1))
        except RuntimeError as exc:  # CasADi raises on some evaluation errors
            status, message = "casadi_error", str(exc).splitlines()[0]
    if interrupted():
        raise KeyboardInterrupt
    if status == "casadi_error":
        return _failed(problem, model, ss, b, status, message, time.perf_counter() - start, kind)
    solve_time = time.perf_counter() - start
    success, message = IPOPT_STATUS.get(status, (False, status))
    w = np.asarray(sol["x"]).ravel()
    raw = tr.unpack(w, P)
    traj = sample(tr, raw, P)
    y = traj["y"]
    loads = np.vstack([traj[f"Fz_{wh}"] for wh in WHEELS])
    min_load = float(loads.min())
    lifted = min_load <= WHEEL_LIFT_TOL * problem.vehicle.mass * G
    steer_bound = np.max(np.abs(traj["delta"])) >= problem.vehicle.max_steer * (1 - 1e-6)
    limited_by = "wheel_lift" if lifted else "steer_limit" if steer_bound else "grip"
    return Result(
        problem=problem.name, model=model, success=bool(success), status=status,
        message=message, final_time=float(traj["t"][-1]),
        effective_radius=float((y.max() - y.min()) / 2), width=float(y.max() - y.min()),
        steady_state_radius=ss.radius, steady_state_lateral_acceleration=ss.ay,
        steady_state_limited_by=ss.limited_by,
        max_lateral_acceleration=float(np.max(np.abs(traj["ay"]))), min_wheel_load=min_load,
        limited_by=limited_by, iterations=iterations,
        intervals=tr.structure.intervals, build_time=b.build_time, solve_time=solve_time,
        heading_change=problem.manoeuvre.heading_change, attempts=(kind,),
        trajectory=traj, mesh={"t": raw["t_mesh"], "delta_rate": raw["U_mesh"]},
        warm={"w": w, "lam_x": np.asarray(sol["lam_x"]).ravel(),
              "lam_g": np.asarray(sol["lam_g"]).ravel(), "P": P})


def solve_robust(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
                 warm_start: Result | None = None, fractions: np.ndarray | None = None,
                 initial=None) -> Result:
    """``solve`` with retries: warm (if a warm start is given), then cold, then the fallback
    option set; the first success is returned, else the last failure. ``Result.attempts``
    lists the option sets tried and ``iterations``/``solve_time`` add up all attempts.
    ``fractions`` (the mesh) and ``initial`` (a start point, see ``solve``) apply to every
    attempt without a warm start."""
    kinds = (("warm",) if warm_start is not None and warm_start.success else ()) \
        + ("cold", "fallback")
    tried, iterations, solve_time = [], 0, 0.0
    for kind in kinds:
        result = solve(problem, model, intervals, warm_start if kind == "warm" else None, kind,
                       fractions, initial)
        tried.append(kind)
        iterations += max(result.iterations, 0)
        solve_time += result.solve_time
        if result.success:
            break
    return replace(result, attempts=tuple(tried), iterations=iterations, solve_time=solve_time)


def _failed(problem, model, ss, b, status, message, solve_time, kind) -> Result:
    return Result.failure(problem.name, model, status, message, problem.manoeuvre.heading_change,
                          steady_state_radius=ss.radius, steady_state_lateral_acceleration=ss.ay,
                          steady_state_limited_by=ss.limited_by,
                          intervals=b.transcription.structure.intervals,
                          build_time=b.build_time, solve_time=solve_time, attempts=(kind,))


def solve_models(problem: Problem, models=MODELS, intervals: int | None = None,
                 starts: int = 1, refine: bool | None = None) -> dict:
    """{model name: Result} for each requested model (cold, with the fallback retry).

    ``starts`` > 1: the best of that many initial guesses (``starts.solve_starts``);
    ``refine`` (None: ``transcription.refine``): then adaptive mesh refinement from that
    solution (``mesh.refine``).
    """
    from . import mesh, starts as multistart

    refine = problem.transcription.refine if refine is None else refine
    out = {}
    for m in models:
        result = multistart.solve_starts(problem, m, starts, intervals) if starts > 1 \
            else solve_robust(problem, m, intervals)
        out[m] = mesh.refine(problem, m, first=result) if refine and result.success else result
    return out


def sample(tr: Transcription, raw: dict, P: np.ndarray) -> dict:
    """Trajectory columns (see ``result.CSV_COLUMNS``) at every node of the unpacked solution
    ``raw`` (``Transcription.unpack``).

    Where a_y is not a decision variable (t = 0, Legendre interval ends) it is found from
    the algebraic loop by Newton's method.
    """
    model = tr.model
    n_p = model.f.size1_in(3)
    p = P[:n_p]
    X, U, Z = raw["X"], raw["U"], raw["Z"].copy()
    rf = vehicles.ay_solver(model)
    for i in np.flatnonzero(~raw["is_colloc"]):
        neighbour = Z[i + 1] if i + 1 < len(Z) and np.isfinite(Z[i + 1]) else 0.0
        Z[i] = float(rf(neighbour, np.r_[X[i], U[i], p]))
    n = len(Z)
    out = model.f.map(n)(X.T, U[None, :], Z[None, :], np.tile(p[:, None], (1, n)))
    names = model.f.name_out()
    o = {k: np.asarray(v) for k, v in zip(names, out)}
    traj = {"t": raw["t"], "delta_rate": U, "ay": o["ay"].ravel(),
            "alpha_f": o["alpha"][0], "alpha_r": o["alpha"][1]}
    for i, name in enumerate(vehicles.STATES):
        traj[name] = X[:, i]
    for i, wh in enumerate(WHEELS):
        traj[f"Fz_{wh}"] = o["Fz"][i]
        traj[f"Fy_{wh}"] = o["Fy"][i]
        traj[f"D_{wh}"] = o["D"][i]
    return traj
