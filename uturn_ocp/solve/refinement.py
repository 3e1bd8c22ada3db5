"""Adaptive mesh refinement: the splitting rule and the driver loop (the error estimates are
the transcription's, ``transcription.error``).

From a solve on the problem's default mesh, every interval whose error estimate exceeds the
tolerance, or whose path limits are exceeded between the collocation points by more than
``LIMIT_TOL`` of the limit, is split and the problem re-solved (the default strategy's starts
and the previous solution moved onto the new mesh, the best kept), until every interval is
under both or the re-mesh budget is spent.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from ..config.errors import ArgumentError
from ..config.schema import Problem
from ..transcription import error_estimate, limit_excess
from ..transcription.error import LIMIT_TOL
from .nlp import Solution
from .strategies import DEFAULT_STARTS, check_starts, solve_robust, solve_starts


def split(fractions: np.ndarray, errors: np.ndarray, tol: float, degree: int,
          max_pieces: int = 4, excess: np.ndarray | None = None,
          limit_tol: float = LIMIT_TOL) -> np.ndarray:
    """New mesh fractions: each interval with an error above ``tol`` is cut into equal pieces,
    as many as the local defect's h^(d+1) behaviour needs to get under ``tol``; each with a
    path-limit ``excess`` above ``limit_tol``, as many as an excess falling with h^2 needs
    (a bulge of the trajectory over a limit it rides); 2 to ``max_pieces``, the larger of the
    two; the others are kept."""
    fractions, errors = np.asarray(fractions, float), np.asarray(errors, float)
    excess = np.zeros_like(errors) if excess is None else np.asarray(excess, float)
    need = np.maximum(np.ceil((np.maximum(errors, tol) / tol) ** (1.0 / (degree + 1))),
                      np.ceil(np.sqrt(np.maximum(excess, limit_tol) / limit_tol)))
    cut = (errors > tol) | (excess > limit_tol)
    pieces = np.where(cut, np.clip(need, 2, max_pieces), 1).astype(int)
    out = np.repeat(fractions / pieces, pieces)
    return out / out.sum()


@dataclass(frozen=True)
class RefineStep:
    """One solve of the refinement: intervals, largest error estimate [-], largest path-limit
    excess between the points [-], T [s], R_eff [m]."""

    intervals: int
    max_error: float
    max_limit_excess: float
    """Largest path-limit excess between the collocation points, in units of the limit [-]."""
    final_time: float
    effective_radius: float
    iterations: int
    solve_time: float
    success: bool


def refine(problem: Problem, model: str, tol: float | None = None,
           max_iter: int | None = None, intervals: int | None = None,
           first: Solution | None = None, starts: int = DEFAULT_STARTS) -> Solution:
    """Solve on the problem's default mesh (graded by ``transcription.grading``), then split
    the intervals whose error estimate exceeds ``tol`` and re-solve, until every interval is
    under ``tol`` or ``max_iter`` re-meshes.

    Every solve is the default strategy on its mesh (``solve_starts`` with the first
    ``starts`` start points) and, after a re-mesh, also from the previous solution
    interpolated onto the new mesh; the best is kept. The interpolated solution alone can
    leave the best branch (a bang-bang exit moved onto new intervals), so ``starts=0``
    (the interpolated solution only, the first solve from the default start) is offered for
    studying the refinement itself, not as the answer.

    ``tol`` [-] and ``max_iter`` default to ``transcription.refine_tol`` and
    ``transcription.refine_max_iter``; ``first``: a solved Solution of this problem to start
    from instead of the default-mesh solve (e.g. ``solve_starts``' best). Returns the last
    successful Solution, its ``refinement`` holding the history, or the failed Solution if
    the first solve fails.
    """
    settings = problem.transcription
    tol = settings.refine_tol if tol is None else tol
    max_iter = settings.refine_max_iter if max_iter is None else max_iter
    if not (math.isfinite(tol) and tol > 0):
        raise ArgumentError("tol", tol, "must be a finite number > 0")
    if int(max_iter) != max_iter or max_iter < 0:
        raise ArgumentError("max_iter", max_iter, "must be an integer >= 0")
    if starts != 0:
        check_starts(starts)
    N = first.transcription.intervals if first is not None else intervals or settings.intervals
    fractions, start, history = None, None, []
    best, total_time = None, 0.0
    for iteration in range(max_iter + 1):
        if iteration == 0 and first is not None:
            result = first
        elif starts:
            result = solve_starts(problem, model, starts, N, fractions, previous=start)
        else:
            result = solve_robust(problem, model, N, fractions=fractions, start=start)
        total_time += result.solve_time
        if not result.success:
            history.append(RefineStep(N, math.nan, math.nan, math.nan, math.nan,
                                      result.iterations, result.solve_time, False))
            break
        tr = result.transcription
        errors = error_estimate(tr, result.w, result.P)
        excess = limit_excess(tr, result.w, result.P)
        history.append(RefineStep(N, float(errors.max()), float(excess.max()),
                                  result.final_time,
                                  result.metrics().get("effective_radius", math.nan),
                                  result.iterations, result.solve_time, True))
        best = result
        if (errors.max() <= tol and excess.max() <= LIMIT_TOL) or iteration == max_iter:
            break
        fractions = split(tr.fractions(result.P), errors, tol, tr.method.degree,
                          excess=excess)
        start = result.polynomial().start()
        N = fractions.size
    final = best if best is not None else result
    converged = (best is not None and history[-1].success and history[-1].max_error <= tol
                 and history[-1].max_limit_excess <= LIMIT_TOL)
    info = {"tolerance": tol, "limit_tolerance": LIMIT_TOL, "max_iter": max_iter,
            "converged": bool(converged),
            "total_solve_time": total_time, "steps": [asdict(s) for s in history]}
    return replace(final, refinement=info)
