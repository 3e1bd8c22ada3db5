"""One IPOPT call on the parametric NLP: built once per structure, solved many times; never
raises for a bad solve.

:func:`solve` returns a :class:`Solution` whatever IPOPT does: a failure is a status, not an
exception (bad input is rejected earlier, by the loader). It knows nothing of retries,
multistart, continuation or refinement: those are strategies that call it.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from ..config.errors import ArgumentError, ProblemError
from ..config.schema import Problem
from ..models import registry
from ..models.steady_state import SteadyState
from ..ocp.base import Start
from ..transcription import Polynomial, Structure, Transcription, derivatives
from . import compiled, interrupts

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

LIGHT_MUMPS = {"mumps_permuting_scaling": 0, "mumps_scaling": 8, "mumps_pivot_order": 2,
               "mumps_mem_percent": 50}
"""MUMPS without its MC64 permuting scaling, which costs more than the factorization of these
KKT systems, keeping its cheap iterative row/column scaling (measured on 18 cold NVF solves:
4.6 s against 6.4 s with MUMPS' defaults; with no scaling at all one of them took 30 times
longer per iteration); the approximate minimum fill ordering (AMF, pivot order 2) instead of
MUMPS' automatic choice, whose fill grows faster than N on these banded KKT systems; and
50 % workspace headroom instead of IPOPT's 1000 %, whose allocation is paid at every
factorization (IPOPT raises it when MUMPS asks). Measured in CPU time per iteration, the same
iterations and optima (docs/hairpin.md §5.1): the bicycle hairpin 18.0 against 22.0 ms at
N = 40 and 50 against 70 ms at N = 80; the four-wheel hairpin 21.8 against 22.2 ms at N = 40;
the four-wheel U-turn 2.13 against 3.26 s at N = 160 and 0.53 against 0.49 s at N = 40. AMD
(order 0) was as fast at N = 80-160 and 15 % slower at N = 40."""


OPTION_SETS = {
    "cold": dict(LIGHT_MUMPS),
    # from a converged neighbour: start the barrier small and keep the point (and its
    # multipliers) where it is instead of pushing it into the interior
    "warm": {**LIGHT_MUMPS, "warm_start_init_point": "yes", "mu_init": 1e-5,
             "mu_strategy": "adaptive", "warm_start_bound_push": 1e-6,
             "warm_start_mult_bound_push": 1e-6, "warm_start_slack_bound_push": 1e-6},
    # a start that already has the wanted structure: a small first barrier and almost no push
    # away from the bounds, so IPOPT stays in the start's basin instead of first moving the
    # point into the interior and forgetting its exit (docs/validation.md §4.1)
    "guided": {**LIGHT_MUMPS, "mu_init": 1e-3, "bound_push": 1e-6, "bound_frac": 1e-6},
    # the last resort for a point that failed cold: another barrier strategy, more room from
    # the bounds, and MUMPS with its default scaling (different linear algebra)
    "fallback": {"mu_strategy": "adaptive", "bound_push": 1e-2, "bound_frac": 1e-2},
}
"""IPOPT options added to the problem's own ``solver`` settings, per kind of attempt."""


FREE_SPEED_MUMPS = {"mumps_scaling": 0}
"""The free-speed NLPs' linear algebra in the cold, warm and guided option sets: MUMPS without
its row/column scaling too. Measured by scripts/benchmark_hairpin.py against the scaled
baseline in the same run (every free-speed problem, cold, N = 40, both models): the same
times to 1e-7 and iterations (one 91 instead of 92), the solves 10-16 % faster; on the U-turn
no scaling made one solve 30 times slower per iteration (LIGHT_MUMPS)."""

FREE_SPEED = {"cold": {**FREE_SPEED_MUMPS, "mu_strategy": "adaptive"},
              "warm": FREE_SPEED_MUMPS, "guided": FREE_SPEED_MUMPS}
"""What a free-speed model's option sets add (none to the fallback): FREE_SPEED_MUMPS, and
for its cold solves IPOPT's adaptive barrier (its quality-function rule, with the default
globalisation) instead of the monotone Fiacco-McCormick decrease, whose last superlinear step
(mu 2e-6 to 2.5e-9) lands far from the central path on these NLPs with thousands of
inequalities and then creeps, regularising the Hessian at most steps. Measured on every
bundled free-speed problem, both models, cold at N = 40 and 160 (32 solves per N, the same
optima to 5e-6): 881 against 1358 iterations at N = 40, 1341 against 1840 at N = 160, 25 %
less CPU time (docs/hairpin.md §5.1)."""


def ipopt_options(settings, kind: str = "cold", speed: str = "constant") -> dict:
    """CasADi nlpsol options: the problem's ``solver`` settings plus ``OPTION_SETS[kind]``
    (with ``FREE_SPEED[kind]`` for a free-speed model, ``speed`` free);
    the problem's ``solver.ipopt`` entries win over all."""
    opts = {"ipopt.max_iter": settings.max_iter, "ipopt.tol": settings.tol,
            "ipopt.max_wall_time": settings.max_wall_time,
            "ipopt.print_level": settings.print_level, "ipopt.sb": "yes",
            "print_time": False}
    if kind == "fallback":
        opts["ipopt.max_iter"] = 3 * settings.max_iter
    opts.update({f"ipopt.{k}": v for k, v in OPTION_SETS[kind].items()})
    if speed == "free":
        opts.update({f"ipopt.{k}": v for k, v in FREE_SPEED.get(kind, {}).items()})
    opts.update({f"ipopt.{k}": v for k, v in settings.ipopt.items()})
    return opts


@dataclass
class Built:
    transcription: Transcription
    solver: ca.Function
    build_time: float
    library: str | None = None
    """The compiled library the solver was loaded from (None: built in memory)."""


@lru_cache(maxsize=32)
def _transcription(structure: Structure) -> tuple[Transcription, float]:
    start = time.perf_counter()
    return structure.build(), time.perf_counter() - start


_NOT_COMPILED: set = set()
"""Libraries whose compilation failed in this process (not tried again)."""


@lru_cache(maxsize=96)
def _build(structure: Structure, options: tuple, use_compiled: bool = False) -> Built:
    tr, build_time = _transcription(structure)
    start = time.perf_counter()
    if use_compiled:  # the compiled cache (solve.compiled): load, or compile once on a miss
        path = compiled.library_path(structure, tr)
        solver = compiled.load(path, solver_name(structure), dict(options))
        if solver is not None:
            return Built(tr, solver, build_time + time.perf_counter() - start, str(path))
        solver = ipopt_solver(structure, options)
        if path not in _NOT_COMPILED and compiled.compile_on_first_use(
                structure, solver, path, MEMORY_SHARE * available_memory()):
            _NOT_COMPILED.add(path)
        return Built(tr, solver, build_time + time.perf_counter() - start)
    return Built(tr, ipopt_solver(structure, options), build_time + time.perf_counter() - start)


def solver_name(structure: Structure) -> str:
    """The solver Function's name: nlpsol's, and the one a compiled library exports."""
    return f"uturn_{structure.model}"


def ipopt_solver(structure: Structure, options) -> ca.Function:
    """The in-memory IPOPT solver of ``structure`` with the nlpsol ``options`` (a mapping or
    its items): every option set of a structure takes the same derivative Functions."""
    nlp, derivative_options = _derivatives(structure)
    return ca.nlpsol(solver_name(structure), "ipopt", nlp,
                     {**dict(options), **derivative_options})


_DERIVATIVES: dict = {}
"""Structure -> (nlp, derivative options) for IPOPT (the oldest dropped beyond MAX_SHARED)."""
MAX_SHARED = 32
"""Structures whose derivative Functions are kept (as many as transcriptions are cached)."""


def _derivatives(structure: Structure) -> tuple[dict, dict]:
    """(nlp, options): the NLP of ``structure`` and its IPOPT derivative Functions, assembled
    from one interval's (``transcription.derivatives``), built once per structure and shared
    by its option sets."""
    if structure not in _DERIVATIVES:
        _DERIVATIVES[structure] = derivatives.for_ipopt(_transcription(structure)[0])
        while len(_DERIVATIVES) > MAX_SHARED:
            _DERIVATIVES.pop(next(iter(_DERIVATIVES)))
    return _DERIVATIVES[structure]


def derivative_functions(structure: Structure) -> dict:
    """The IPOPT derivative Functions of ``structure`` in this process ({} before its first
    build): ``grad_f(x, p) -> (f, df/dx)``, ``jac_g(x, p) -> (g, dg/dx)``,
    ``hess_lag(x, p, lam_f, lam_g)`` -> the upper triangle of the Hessian of
    lam_f f + lam_g'g in x."""
    return dict(_DERIVATIVES[structure][1]) if structure in _DERIVATIVES else {}


def forget_builds() -> None:
    """Empty the NLP caches, so the next solve builds from scratch (benchmarks)."""
    _build.cache_clear()
    _transcription.cache_clear()
    _NOT_COMPILED.clear()
    _DERIVATIVES.clear()


def available_memory() -> float:
    """Memory this process may still take [bytes]: MemAvailable of /proc/meminfo, or the
    physical memory where that is not readable."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


MEMORY_SHARE = 0.8
"""Largest share of the available memory one NLP may be estimated to need [-]."""


def check_resources(structure: Structure, wall_time: float) -> Structure:
    """``structure`` if its NLP fits in memory (``Structure.memory_estimate``) and builds
    within the wall-time limit of a solve (``Structure.build_time_estimate``); else a
    ProblemError naming transcription.intervals, the estimate and the limit."""
    N = structure.method.intervals
    need, have = structure.memory_estimate(), available_memory()
    if need > MEMORY_SHARE * have:
        raise ProblemError("transcription.intervals", N,
                           f"needs an estimated {need / 1e9:.1f} GB to build and solve, more "
                           f"than {MEMORY_SHARE:.0%} of the {have / 1e9:.1f} GB available; "
                           "use fewer intervals (or transcription.refine)", "resources")
    build = structure.build_time_estimate()
    if build > wall_time:
        raise ProblemError("transcription.intervals", N,
                           f"needs an estimated {build:.0f} s or more to build, more than "
                           f"solver.max_wall_time = {wall_time:g} s; use fewer intervals (or "
                           "raise solver.max_wall_time)", "resources")
    return structure


def built(problem: Problem, model: str, intervals: int | None = None,
          kind: str = "cold") -> Built:
    """The (cached) NLP and its IPOPT solver for this problem's structure and option set.

    The transcription is built once per structure and shared by the option sets. With the
    compiled cache enabled (``solve.compiled``: UTURN_OCP_COMPILED=1) the solver is loaded
    from its compiled library, compiled first if it is missing.
    """
    options = tuple(sorted(ipopt_options(problem.solver, kind,
                                         registry.info(model).speed).items()))
    structure = check_resources(Structure.of(problem, model, intervals),
                                problem.solver.max_wall_time)
    return _build(structure, options, compiled.enabled())


def transcription(problem: Problem, model: str, intervals: int | None = None) -> Transcription:
    """The (cached) NLP of this problem's structure, without building an IPOPT solver."""
    structure = check_resources(Structure.of(problem, model, intervals),
                                problem.solver.max_wall_time)
    return _transcription(structure)[0]


@dataclass
class Solution:
    """One solve of one model: the primal-dual point (None when there is none), its status and
    cost, and what it was solved from. ``warm`` is what a warm start needs."""

    problem: Problem
    model: str
    transcription: Transcription = field(repr=False)
    steady: SteadyState
    status: str
    success: bool
    message: str
    iterations: int
    solve_time: float
    build_time: float
    attempts: tuple
    w: np.ndarray | None = field(default=None, repr=False)
    lam_x: np.ndarray | None = field(default=None, repr=False)
    lam_g: np.ndarray | None = field(default=None, repr=False)
    P: np.ndarray | None = field(default=None, repr=False)
    starts: dict | None = None
    refinement: dict | None = None

    @property
    def has_point(self) -> bool:
        return self.w is not None

    @property
    def warm(self) -> dict:
        """{w, lam_x, lam_g, P} (empty without a point)."""
        if not self.has_point:
            return {}
        return {"w": self.w, "lam_x": self.lam_x, "lam_g": self.lam_g, "P": self.P}

    @property
    def objective(self) -> float:
        """The NLP objective at the point (nan without one)."""
        return self.transcription.objective(self.w, self.P) if self.has_point else math.nan

    @property
    def final_time(self) -> float:
        """The duration [s]: the horizon, or the time state at the end where the independent
        variable is distance (the free-speed manoeuvres)."""
        if not self.has_point:
            return math.nan
        if self.transcription.ocp.horizon.variable != "t":
            return float(self.trajectory()["t"][-1])
        return self.transcription.horizon(self.P, self.w)

    def trajectory(self) -> dict:
        """Named columns at every sample (``Transcription.sample``); {} without a point."""
        if not self.has_point:
            return {}
        if "_trajectory" not in self.__dict__:
            self.__dict__["_trajectory"] = self.transcription.sample(self.w, self.P)
        return self.__dict__["_trajectory"]

    def polynomial(self) -> Polynomial:
        """The point as piecewise polynomials of time (``transcription.Polynomial``)."""
        return Polynomial.of(self.transcription, self.w, self.P)

    def metrics(self) -> dict:
        """The manoeuvre's measures of the turn (``effective_radius``, ``width``) [SI]."""
        return self.transcription.ocp.manoeuvre.metrics(self.trajectory())


def parameters(problem: Problem, tr: Transcription,
               fractions: np.ndarray | None = None) -> tuple[SteadyState, object, np.ndarray]:
    """(steady state, guess, P): the manoeuvre's reference for ``problem`` (its steady state
    and the guess the scales and the default start come from) and the NLP parameter vector
    on ``tr`` in those scales (``fractions``: the mesh, None for the default one)."""
    manoeuvre = tr.ocp.manoeuvre
    steady, guess = manoeuvre.reference(problem, tr.model)
    return steady, guess, tr.parameters(problem, manoeuvre.scales(problem, guess), fractions)


def default_start(problem: Problem, tr: Transcription) -> tuple[np.ndarray, np.ndarray]:
    """(P, x0): the parameters and the manoeuvre's default start point in w, the inputs of a
    cold solve from the default start (what :func:`solve` gives IPOPT without a warm start)."""
    _, guess, P = parameters(problem, tr)
    return P, tr.start_point(P, tr.ocp.manoeuvre.start(problem, guess))


def _usable(warm: dict | None, tr: Transcription) -> bool:
    return bool(warm) and np.asarray(warm["w"]).size == tr.lbw.size


def solve(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
          warm: dict | None = None, kind: str | None = None,
          fractions: np.ndarray | None = None, start: Start | None = None) -> Solution:
    """One IPOPT attempt at ``model`` for ``problem``.

    ``warm``: {w, lam_x, lam_g, P} of a solve of the same structure to start from (primal and
    dual, and its scales); ``kind``: the IPOPT option set (``OPTION_SETS``), by default 'warm'
    with a usable warm start and 'cold' without one. ``fractions``: interval lengths as
    fractions of the horizon (None: the problem's graded default mesh); a new mesh with the
    same N needs no rebuild. ``start``: a physical start point used instead of the
    manoeuvre's default when there is no usable warm start.
    """
    registry.info(model)  # an ArgumentError naming the choices
    tr = transcription(problem, model, intervals)
    use_warm = _usable(warm, tr)
    kind = kind or ("warm" if use_warm else "cold")
    if kind not in OPTION_SETS:
        raise ArgumentError("kind", kind, f"must be one of {tuple(OPTION_SETS)}")
    b = built(problem, model, intervals, kind)
    manoeuvre = tr.ocp.manoeuvre
    steady, guess, P = parameters(problem, tr, fractions)
    args = dict(p=P, lbx=tr.lbw, ubx=tr.ubw, lbg=tr.lbg, ubg=tr.ubg)
    if use_warm:
        args.update(x0=warm["w"], lam_x0=warm["lam_x"], lam_g0=warm["lam_g"])
        # keep the scales the warm point was solved in, so it is the same point
        P = args["p"] = tr.with_scales(P, warm["P"])
    else:
        args["x0"] = tr.start_point(P, start or manoeuvre.start(problem, guess))
    common = dict(problem=problem, model=model, transcription=tr, steady=steady,
                  build_time=b.build_time, attempts=(kind,))
    began = time.perf_counter()
    with interrupts.watch() as interrupted:
        try:
            sol = b.solver(**args)
            stats = b.solver.stats()
            status = stats.get("return_status", "unknown")
            iterations = int(stats.get("iter_count", -1))
        except RuntimeError as exc:  # CasADi raises on some evaluation errors
            status, message = "casadi_error", str(exc).splitlines()[0]
    if interrupted():
        raise KeyboardInterrupt
    solve_time = time.perf_counter() - began
    if status == "casadi_error":
        return Solution(status=status, success=False, message=message, iterations=-1,
                        solve_time=solve_time, **common)
    success, message = IPOPT_STATUS.get(status, (False, status))
    return Solution(status=status, success=bool(success), message=message,
                    iterations=iterations, solve_time=solve_time,
                    w=np.asarray(sol["x"]).ravel(), lam_x=np.asarray(sol["lam_x"]).ravel(),
                    lam_g=np.asarray(sol["lam_g"]).ravel(), P=P, **common)
