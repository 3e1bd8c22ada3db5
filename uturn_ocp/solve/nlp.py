"""One NLP solve on the parametric NLP: built once per structure, solved many times; never
raises for a bad solve.

The solver is the problem's ``solver.backend`` (``solve.backends``: IPOPT by default): this
module caches its builds per structure and option set and calls it, knowing none by name.
:func:`solve` returns a :class:`Solution` whatever the solver does: a failure is a status, not
an exception (bad input is rejected earlier, by the loader). It knows nothing of retries,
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
from ..transcription import Polynomial, Structure, Transcription
from . import compiled, interrupts
from .backends import KINDS, backend
from .backends.ipopt import (FREE_SPEED, FREE_SPEED_MUMPS, IPOPT_STATUS,  # noqa: F401
                             LIGHT_MUMPS, OPTION_SETS, ipopt_options)
# (the IPOPT names above are re-exported where they were before the backends had a seam)


@dataclass
class Built:
    transcription: Transcription
    solver: ca.Function
    build_time: float
    library: str | None = None
    """The compiled library the solver was loaded from (None: built in memory)."""
    backend: str = "ipopt"
    options: dict = field(default_factory=dict, repr=False)
    """The nlpsol options the solver was built with."""
    prepared: object = field(default=None, repr=False)
    """What the backend prepared for the structure (None for a solver loaded compiled)."""


@lru_cache(maxsize=32)
def _transcription(structure: Structure) -> tuple[Transcription, float]:
    start = time.perf_counter()
    return structure.build(), time.perf_counter() - start


_NOT_COMPILED: set = set()
"""Libraries whose compilation failed in this process (not tried again)."""


@lru_cache(maxsize=96)
def _build(structure: Structure, options: tuple, use_compiled: bool = False,
           backend_name: str = "ipopt") -> Built:
    tr, build_time = _transcription(structure)
    b = backend(backend_name)
    start = time.perf_counter()
    done = dict(backend=backend_name, options=dict(options))
    if use_compiled and not b.compiled:
        compiled.not_for(backend_name)
    elif use_compiled:  # the compiled cache (solve.compiled): load, or compile once on a miss
        path = compiled.library_path(structure, tr)
        solver = compiled.load(path, solver_name(structure), dict(options))
        if solver is not None:
            return Built(tr, solver, build_time + time.perf_counter() - start, str(path),
                         **done)
        solver = in_memory(structure, options, backend_name)
        if path not in _NOT_COMPILED and compiled.compile_on_first_use(
                structure, solver, path, MEMORY_SHARE * available_memory()):
            _NOT_COMPILED.add(path)
        return Built(tr, solver, build_time + time.perf_counter() - start,
                     prepared=_prepared(structure, backend_name), **done)
    solver = in_memory(structure, options, backend_name)
    return Built(tr, solver, build_time + time.perf_counter() - start,
                 prepared=_prepared(structure, backend_name), **done)


def solver_name(structure: Structure) -> str:
    """The solver Function's name: nlpsol's, and the one a compiled library exports."""
    return f"uturn_{structure.model}"


def in_memory(structure: Structure, options, backend_name: str = "ipopt") -> ca.Function:
    """The in-memory solver of ``structure`` by the backend ``backend_name`` with the nlpsol
    ``options`` (a mapping or its items): every option set of a structure takes what the
    backend prepared once (IPOPT: the same derivative Functions)."""
    return backend(backend_name).solver(solver_name(structure),
                                        _prepared(structure, backend_name), options)


_SHARED: dict = {}
"""(backend, structure) -> what the backend prepared for it (IPOPT: the nlp and its derivative
Functions; fatrop: the stage layout), the oldest dropped beyond MAX_SHARED."""
MAX_SHARED = 32
"""Structures whose prepared NLPs are kept (as many as transcriptions are cached)."""


def _prepared(structure: Structure, backend_name: str):
    """What ``backend_name`` builds once per structure and shares among its option sets."""
    key = (backend_name, structure)
    if key not in _SHARED:
        _SHARED[key] = backend(backend_name).prepare(_transcription(structure)[0])
        while len(_SHARED) > MAX_SHARED:
            _SHARED.pop(next(iter(_SHARED)))
    return _SHARED[key]


def derivative_functions(structure: Structure) -> dict:
    """The derivative Functions of ``structure``'s NLP (in its own order) that a backend built
    in this process ({} if none has: before the first IPOPT build, or with fatrop only):
    ``grad_f(x, p) -> (f, df/dx)``, ``jac_g(x, p) -> (g, dg/dx)``,
    ``hess_lag(x, p, lam_f, lam_g)`` -> the upper triangle of the Hessian of
    lam_f f + lam_g'g in x."""
    for (name, built_for), prepared in _SHARED.items():
        if built_for == structure and (functions := backend(name).derivative_functions(prepared)):
            return functions
    return {}


def forget_builds() -> None:
    """Empty the NLP caches, so the next solve builds from scratch (benchmarks)."""
    _build.cache_clear()
    _transcription.cache_clear()
    _NOT_COMPILED.clear()
    _SHARED.clear()
    _REFERENCES.clear()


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
    """The (cached) NLP and its solver (the problem's ``solver.backend``) for this problem's
    structure and option set ``kind``.

    The transcription is built once per structure and shared by the option sets and the
    backends. With the compiled cache enabled (``solve.compiled``: UTURN_OCP_COMPILED=1) an
    IPOPT solver is loaded from its compiled library, compiled first if it is missing.
    """
    b = backend(problem.solver.backend)
    options = tuple(sorted(b.options(problem.solver, kind, registry.info(model).speed).items()))
    structure = check_resources(Structure.of(problem, model, intervals),
                                problem.solver.max_wall_time)
    return _build(structure, options, compiled.enabled(), b.name)


def transcription(problem: Problem, model: str, intervals: int | None = None) -> Transcription:
    """The (cached) NLP of this problem's structure, without building a solver."""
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
    backoff: np.ndarray | None = field(default=None, repr=False)
    """The path limits' tightening per interval this point was solved with
    (``Transcription.bounds``; None: the NLP's own limits) [-]."""

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) this point was solved with."""
        return self.transcription.bounds(self.backoff)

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
    steady, guess = reference(problem, tr)
    return steady, guess, tr.parameters(problem, manoeuvre.scales(problem, guess), fractions)


_REFERENCES: dict = {}
"""The last few manoeuvre references, by the identity of the (frozen) problem and model they
are of: a placement's holds and re-meshes solve the same problem again (a free-speed
reference is a steady-circle solve and a speed profile, about 35 ms)."""
MAX_REFERENCES = 8


def reference(problem: Problem, tr: Transcription) -> tuple[SteadyState, object]:
    """``tr.ocp.manoeuvre.reference(problem, tr.model)``, remembered (``_REFERENCES``)."""
    key = (id(problem), id(tr.ocp.manoeuvre), id(tr.model))
    if key not in _REFERENCES:
        if len(_REFERENCES) >= MAX_REFERENCES:
            _REFERENCES.pop(next(iter(_REFERENCES)))
        # the objects are kept with their reference, so that their ids stay theirs
        _REFERENCES[key] = (problem, tr.ocp.manoeuvre, tr.model,
                            tr.ocp.manoeuvre.reference(problem, tr.model))
    return _REFERENCES[key][-1]


def default_start(problem: Problem, tr: Transcription) -> tuple[np.ndarray, np.ndarray]:
    """(P, x0): the parameters and the manoeuvre's default start point in w, the inputs of a
    cold solve from the default start (what :func:`solve` gives IPOPT without a warm start)."""
    _, guess, P = parameters(problem, tr)
    return P, tr.start_point(P, tr.ocp.manoeuvre.start(problem, guess))


def _usable(warm: dict | None, tr: Transcription) -> bool:
    return bool(warm) and np.asarray(warm["w"]).size == tr.lbw.size


def solve(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
          warm: dict | None = None, kind: str | None = None,
          fractions: np.ndarray | None = None, start: Start | None = None,
          backoff: np.ndarray | None = None) -> Solution:
    """One attempt of the problem's NLP solver (``solver.backend``) at ``model`` for
    ``problem``.

    ``warm``: {w, lam_x, lam_g, P} of a solve of the same structure to start from (primal and
    dual, and its scales); ``kind``: the backend's option set (``backends.KINDS``; IPOPT's are
    ``OPTION_SETS``), by default 'warm' with a usable warm start and 'cold' without one.
    ``fractions``: interval lengths as fractions of the horizon (None: the problem's graded
    default mesh); a new mesh with the same N needs no rebuild. ``start``: a physical start
    point used instead of the manoeuvre's default when there is no usable warm start.
    ``backoff``: the path limits tightened per interval (``Transcription.bounds``) [-].
    """
    registry.info(model)  # an ArgumentError naming the choices
    tr = transcription(problem, model, intervals)
    use_warm = _usable(warm, tr)
    kind = kind or ("warm" if use_warm else "cold")
    if kind not in KINDS:
        raise ArgumentError("kind", kind, f"must be one of {KINDS}")
    b = built(problem, model, intervals, kind)
    manoeuvre = tr.ocp.manoeuvre
    steady, guess, P = parameters(problem, tr, fractions)
    lbg, ubg = tr.bounds(backoff)
    args = dict(p=P, lbx=tr.lbw, ubx=tr.ubw, lbg=lbg, ubg=ubg)
    if use_warm:
        args.update(x0=warm["w"], lam_x0=warm["lam_x"], lam_g0=warm["lam_g"])
        # keep the scales the warm point was solved in, so it is the same point
        P = args["p"] = tr.with_scales(P, warm["P"])
    else:
        args["x0"] = tr.start_point(P, start or manoeuvre.start(problem, guess))
    common = dict(problem=problem, model=model, transcription=tr, steady=steady,
                  build_time=b.build_time, attempts=(kind,),
                  backoff=None if backoff is None else np.asarray(backoff, float))
    solver_backend = backend(b.backend)
    inputs = solver_backend.arguments(b.prepared, args)
    began = time.perf_counter()
    with interrupts.watch() as interrupted:
        try:
            sol = b.solver(**inputs)
            stats = b.solver.stats()
        except RuntimeError as exc:  # CasADi raises on some evaluation errors
            sol, message = None, str(exc).splitlines()[0]
    if interrupted():
        raise KeyboardInterrupt
    solve_time = time.perf_counter() - began
    if sol is None:
        return Solution(status="casadi_error", success=False, message=message, iterations=-1,
                        solve_time=solve_time, **common)
    out = solver_backend.outcome(b.prepared, sol, stats, b.options)
    return Solution(status=out.status, success=out.success, message=out.message,
                    iterations=out.iterations, solve_time=solve_time, w=out.w,
                    lam_x=out.lam_x, lam_g=out.lam_g, P=P, **common)
