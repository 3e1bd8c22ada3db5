"""Adaptive mesh refinement: the splitting rule and the driver loop (the error estimates are
the transcription's, ``transcription.error``).

:func:`refine`: from a solve on the problem's default mesh, every interval whose error
estimate exceeds the tolerance, or whose path limits are exceeded between the collocation
points by more than ``LIMIT_TOL`` of the limit, is split and the problem re-solved, until
every interval is under both or the re-mesh budget is spent. :func:`place` is the same loop
on the path-limit excess (the collocation polynomial's and the re-integration's), and on the
defect too where the re-integration drifts: the default of the free-speed manoeuvres, so
that their default mesh passes ``--verify`` (``transcription.place``). After its first
``splits`` re-meshes (``transcription.place_splits``; none by default) the placement keeps
the mesh and *holds* the limits instead: each interval's limits are tightened at its
collocation points by ``HOLD_MARGIN`` times the excess found between them, and the same NLP
re-solved warm from its own primal-dual point (a back-off, ``Transcription.bounds``), until
none is exceeded between the points. A hold costs a few iterations where a split costs a new
NLP and a moved start, and its answer is on the safe side: it keeps the limits on the
re-integrated trajectory, and a tightened limit can only lengthen the optimal time.

Each re-solve starts warm from the previous primal-dual point moved onto the new mesh
(``transcription.remesh.move``). Where a manoeuvre's optima come in known branches
(``branches``: the U-turn's gentle and countersteer exits), the default strategy's starts are
solved on every new mesh too and the best kept, since a moved solution can leave the best
branch; elsewhere the starts are solved again only if the warm re-solve fails or its final
time jumps by more than ``BRANCH_JUMP`` (a change far beyond any mesh error: a branch).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Callable

import numpy as np

from ..config.errors import ArgumentError, ProblemError
from ..config.schema import Problem
from ..transcription import Structure, error_estimate, limit_excess
from ..transcription.error import LIMIT_TOL
from ..transcription.remesh import move
from . import nlp
from .nlp import Solution
from .strategies import DEFAULT_STARTS, better, check_starts, solve_robust, solve_starts

BRANCH_JUMP = 0.01
"""A warm re-solve whose final time moves by more than this fraction from the previous mesh's
is taken for a branch change and checked against the default starts [-]."""
PLACE_STEPS = 16
"""Largest number of re-meshes of :func:`place` [-]."""
PLACE_PIECES = 8
"""Most pieces :func:`place` cuts an interval into at once [-]."""
REFINE_PIECES = 4
"""Most pieces :func:`refine` cuts an interval into at once [-] (and :func:`place` once it
splits on the defect)."""
PLACE_DEFECT_TOL = 1e-3
"""The collocation-defect tolerance :func:`place` takes on once the re-integration drifts from
the collocated path (``check``), in units of the state scales [-]: the level at which the
bundled several-corner roads re-integrate within 1 cm (docs/hairpin.md §6)."""
HOLD_MARGIN = 1.0
"""A hold tightens an interval's limits by this times the excess found between its points [-]:
the bulge between the points stays where it was, so the excess itself lowers it under the
limit. Measured on the bundled hairpins: 1 holds each in one re-solve and costs the least
time; 1.2, 1.5 and 2 took as many re-solves or more (docs/log/free_speed.md)."""
HOLD_MAX = 0.1
"""Largest tightening of a hold, in units of each limit [-]: an excess that would need more is
no bulge between the points, and that interval is split instead."""
PLACE_GROWTH = 4
"""Largest placed mesh, in multiples of the first one's intervals [-]: where the limits are
exceeded by a drift of the whole re-integrated trajectory, not inside single intervals,
splitting would double N at every re-mesh (measured: the bicycle hairpin from N = 30)."""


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
    excess between the points [-], T [s], R_eff [m], IPOPT iterations, solve time [s], and
    how it was solved (``warm``: from the moved previous point; ``starts``: the default
    starts as well, or instead)."""

    intervals: int
    max_error: float
    max_limit_excess: float
    """Largest path-limit excess between the collocation points, in units of the limit [-]."""
    final_time: float
    effective_radius: float
    iterations: int
    solve_time: float
    success: bool
    how: str = "first"
    max_backoff: float = 0.0
    """The largest tightening of a path limit this solve had (a hold) [-]."""


def refine(problem: Problem, model: str, tol: float | None = None,
           max_iter: int | None = None, intervals: int | None = None,
           first: Solution | None = None, starts: int = DEFAULT_STARTS) -> Solution:
    """Solve on the problem's default mesh (graded by ``transcription.grading``), then split
    the intervals whose error estimate exceeds ``tol`` or whose path limits are exceeded
    between the points, and re-solve, until every interval is under both or ``max_iter``
    re-meshes.

    Every re-solve starts from the previous solution moved onto the new mesh (primal and
    dual); where the manoeuvre's optima come in branches, or the warm re-solve fails or
    jumps (module docstring), the default strategy (``solve_starts`` with the first
    ``starts`` start points and the moved solution as a further start) too, the best kept.
    ``starts=0``: the moved solution only, for studying the refinement itself.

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
    return _loop(problem, model, tol, int(max_iter), intervals, first, starts,
                 max_pieces=REFINE_PIECES, kind="refinement")


def place(problem: Problem, model: str, first: Solution, max_iter: int = PLACE_STEPS,
          starts: int = DEFAULT_STARTS, check: Callable | None = None,
          splits: int = PLACE_STEPS) -> Solution:
    """``first`` on a mesh that keeps the path limits between the collocation points and
    whose re-integration stays on the collocated path: the intervals whose limits are
    exceeded there by more than ``LIMIT_TOL`` are split (up to ``PLACE_PIECES`` pieces each)
    and the problem re-solved warm, at most ``max_iter`` times (the loop of :func:`refine`).
    ``check(solution) -> (excess (N,), drifts)``: the re-integration's view
    (``analysis.verify.mesh_check``), asked of the first solution and then once the
    polynomial keeps the limits: a further excess per interval in the same units, so that
    the true dynamics keep the limits too, and whether the re-integrated path drifts from
    the collocated one. From the first drift on, the loop is :func:`refine`'s, the
    collocation defect a criterion at ``PLACE_DEFECT_TOL`` (a road of several corners or a
    weave, whose yaw transients the limits alone do not resolve). After ``splits`` re-meshes
    that split, the limits are held on the last mesh instead (module docstring); the
    defect's re-meshes always split."""
    if not first.success:
        return first
    return _loop(problem, model, math.inf, max_iter, None, first, starts,
                 max_pieces=PLACE_PIECES, kind="placement", check=check, splits=splits)


def _loop(problem: Problem, model: str, tol: float, max_iter: int, intervals: int | None,
          first: Solution | None, starts: int, max_pieces: int, kind: str,
          check: Callable | None = None, splits: int = PLACE_STEPS) -> Solution:
    N = first.transcription.intervals if first is not None else \
        intervals or problem.transcription.intervals
    history, best, total_time, result, stopped = [], None, 0.0, first, None
    backoff, split_count, held_excess = None, 0, None
    for iteration in range(max_iter + 1):
        if iteration == 0:
            how = "first"
            if result is None:
                result = solve_starts(problem, model, starts, N) if starts else \
                    solve_robust(problem, model, N)
        elif backoff is not None:
            result, how = _hold(problem, model, best, backoff), "hold"
        else:
            result, how = _resolve(problem, model, best, fractions, starts)
        total_time += result.solve_time
        if not result.success:
            history.append(RefineStep(N, math.nan, math.nan, math.nan, math.nan,
                                      result.iterations, result.solve_time, False, how))
            break
        tr = result.transcription
        errors = error_estimate(tr, result.w, result.P) if math.isfinite(tol) else \
            np.zeros(tr.intervals)
        excess = limit_excess(tr, result.w, result.P)
        if check is not None and (iteration == 0 or excess.max() <= LIMIT_TOL):
            found, drifts = check(result)
            excess = np.maximum(excess, found)
            if drifts and not math.isfinite(tol):  # the dynamics too, from now on, as
                tol, max_pieces = PLACE_DEFECT_TOL, REFINE_PIECES  # refine does
                kind = "placement+defect"
                errors = error_estimate(tr, result.w, result.P)
        history.append(RefineStep(N, float(errors.max()), float(excess.max()),
                                  result.final_time,
                                  result.metrics().get("effective_radius", math.nan),
                                  result.iterations, result.solve_time, True, how,
                                  0.0 if result.backoff is None else
                                  float(result.backoff.max())))
        best = result
        if (errors.max() <= tol and excess.max() <= LIMIT_TOL) or iteration == max_iter:
            break
        backoff = _held(result, excess, held_excess if how == "hold" else None) \
            if kind == "placement" and split_count >= splits else None
        if backoff is not None:
            held_excess = excess
            continue
        split_count += 1
        fractions = split(tr.fractions(result.P), errors, min(tol, 1.0), tr.method.degree,
                          max_pieces=max_pieces, excess=excess)
        if kind.startswith("placement") and \
                fractions.size > PLACE_GROWTH * history[0].intervals:
            stopped = (f"{fractions.size} intervals: more than {PLACE_GROWTH} times the first "
                       "mesh's (the excess is not local; refine or a finer -N)")
            break
        try:  # a mesh beyond the resource bounds ends the refinement, with the last one kept
            nlp.check_resources(Structure.of(problem, model, fractions.size),
                                problem.solver.max_wall_time)
        except ProblemError as exc:
            stopped = f"{fractions.size} intervals: {exc.allowed}"
            break
        N = fractions.size
    final = best if best is not None else result
    converged = (best is not None and history[-1].success and history[-1].max_error <= tol
                 and history[-1].max_limit_excess <= LIMIT_TOL)
    info = {"kind": kind, "tolerance": tol if math.isfinite(tol) else None,
            "limit_tolerance": LIMIT_TOL, "max_iter": max_iter, "converged": bool(converged),
            "stopped": stopped, "held": _held_summary(final),
            "total_solve_time": total_time, "steps": [asdict(s) for s in history]}
    return replace(final, refinement=info)


def _held_summary(solution: Solution | None) -> dict | None:
    """{largest tightening [-], intervals tightened [-]} of a held solution, else None."""
    b = None if solution is None else solution.backoff
    if b is None or not np.any(b):
        return None
    return {"max_backoff": float(b.max()), "intervals": int(np.count_nonzero(b))}


def _held(result: Solution, excess: np.ndarray,
          before: np.ndarray | None = None) -> np.ndarray | None:
    """The tightening of a hold after ``result`` (N,) [-]: its own plus ``HOLD_MARGIN`` times
    each interval's ``excess`` above ``LIMIT_TOL``. None (that mesh must be split) where some
    interval would need more than ``HOLD_MAX``, its re-integration failed (inf), or, after a
    hold, an interval it tightened still exceeds by at least as much as ``before`` it (the
    excess of a limit the hold does not tighten, a simple bound, or no bulge between the
    points)."""
    previous = np.zeros(excess.size) if result.backoff is None else result.backoff
    if before is not None and np.any((before > LIMIT_TOL) & (excess > LIMIT_TOL)
                                     & (excess >= before)):
        return None
    backoff = previous + np.where(excess > LIMIT_TOL, HOLD_MARGIN * excess, 0.0)
    return backoff if np.all(np.isfinite(backoff)) and backoff.max() <= HOLD_MAX else None


def _hold(problem: Problem, model: str, previous: Solution, backoff: np.ndarray) -> Solution:
    """The problem on ``previous``'s own mesh with its path limits tightened by ``backoff``,
    warm from its primal-dual point (the same NLP: no build, no move; the solver's 'hold'
    option set)."""
    tr = previous.transcription
    return solve_robust(problem, model, tr.intervals, warm=previous.warm,
                        fractions=tr.fractions(previous.P), backoff=backoff, warm_kind="hold")


def _resolve(problem: Problem, model: str, previous: Solution, fractions: np.ndarray,
             starts: int) -> tuple[Solution, str]:
    """The problem on the mesh ``fractions``, from ``previous``; (the solution, how).

    Where the manoeuvre's optima come in branches: the default strategy with the previous
    solution moved onto the mesh as a further start, the best kept ('starts'). Elsewhere:
    warm from the previous primal-dual point moved onto the mesh ('warm'), and the default
    strategy too if that fails or jumps ('warm+starts'). ``starts=0``: warm only."""
    N = fractions.size
    branches = getattr(previous.transcription.ocp.manoeuvre, "branches", False)
    if starts and branches:
        return solve_starts(problem, model, starts, N, fractions,
                            previous=previous.polynomial().start()), "starts"
    tr = nlp.transcription(problem, model, N)
    _, _, P = nlp.parameters(problem, tr, fractions)
    warm = move(previous.transcription, previous.warm, tr, P)
    result = solve_robust(problem, model, N, warm=warm, fractions=fractions)
    jumped = (not result.success or abs(result.final_time - previous.final_time)
              > BRANCH_JUMP * abs(previous.final_time))
    if not (starts and jumped):
        return result, "warm"
    others = solve_starts(problem, model, starts, N, fractions,
                          previous=previous.polynomial().start())
    best = better(result, others)
    return replace(best, iterations=result.iterations + others.iterations,
                   solve_time=result.solve_time + others.solve_time), "warm+starts"
