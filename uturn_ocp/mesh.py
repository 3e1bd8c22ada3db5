"""A collocated solution as functions of time; moving it onto another mesh; the per-interval
error estimate and adaptive mesh refinement.

The collocation polynomial of interval k runs through the state at its start and at its d
collocation points; a_y is known at the collocation points only and the steer rate is constant
on the interval (``transcription``). Between the collocation points the polynomial need not
satisfy the dynamics: its defect there, in units of the state scales, is the error estimate
that drives the refinement.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import vehicles
from .collocation import lagrange
from .problem import Problem
from .result import Result
from .transcription import NX, Transcription


@dataclass(frozen=True)
class Polynomial:
    """A solution of a :class:`Transcription` as piecewise polynomials of time (SI units).

    ``t_mesh`` (N+1,) interval boundaries [s]; ``nodes`` (N, d+1, 6) physical states at each
    interval's start and collocation points; ``ay`` (N, d) lateral acceleration at the
    collocation points [m/s^2]; ``u`` (N,) steer rate per interval [rad/s]; ``T`` [s];
    ``W`` road width [m] or None.
    """

    tau: np.ndarray
    t_mesh: np.ndarray
    nodes: np.ndarray
    ay_nodes: np.ndarray
    u: np.ndarray
    T: float
    W: float | None

    @classmethod
    def of(cls, tr: Transcription, w: np.ndarray, P: np.ndarray) -> "Polynomial":
        n = tr.nodes(np.asarray(w, dtype=float), P)
        nodes = np.concatenate([n["X"][:-1, None, :], n["Xc"]], axis=1)
        return cls(tr.colloc.tau, tr.node_times(P, n["T"])[0], nodes, n["Z"], n["U"], n["T"],
                   n.get("W"))

    @classmethod
    def of_result(cls, tr: Transcription, result: Result) -> "Polynomial":
        return cls.of(tr, result.warm["w"], result.warm["P"])

    @property
    def intervals(self) -> int:
        return self.u.size

    def locate(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Interval index k and local time tau in [0, 1] of each time t [s]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.T)
        k = np.clip(np.searchsorted(self.t_mesh, t, side="right") - 1, 0, self.intervals - 1)
        h = np.diff(self.t_mesh)[k]
        return k, np.clip((t - self.t_mesh[k]) / h, 0.0, 1.0)

    def state(self, t):
        """The states (6,) at a scalar t [s], or (n, 6) at n times."""
        k, tau = self.locate(t)
        out = np.einsum("ij,ijn->in", lagrange(self.tau, tau), self.nodes[k])
        return out[0] if np.ndim(t) == 0 else out

    def ay(self, t):
        """a_y [m/s^2] at t [s] from the polynomial through the collocation points."""
        k, tau = self.locate(t)
        out = np.einsum("ij,ij->i", lagrange(self.tau[1:], tau), self.ay_nodes[k])
        return float(out[0]) if np.ndim(t) == 0 else out

    def steer_rate(self, t):
        """The piecewise-constant steer rate [rad/s] at t [s]."""
        k, _ = self.locate(t)
        return float(self.u[k[0]]) if np.ndim(t) == 0 else self.u[k]


def interpolator(poly: Polynomial):
    """``initial(tr, P) -> x0``: ``poly`` moved onto the mesh of another transcription (any N,
    mesh fractions or objective with the same states), for ``solver.solve(initial=...)``.

    The states and a_y are evaluated on the new nodes; each new interval takes the steer rate
    at its midpoint; T (and W) are kept.
    """
    def initial(tr: Transcription, P: np.ndarray) -> np.ndarray:
        t_mesh = tr.node_times(P, poly.T)[0]
        u = poly.steer_rate(0.5 * (t_mesh[:-1] + t_mesh[1:]))
        return tr.guess_from(P, poly.T, poly.state, poly.ay, u, poly.W)
    return initial


# --- error estimate ---------------------------------------------------------------------
def test_points(tau: np.ndarray) -> np.ndarray:
    """Local times between the collocation nodes (midpoints of the gaps between 0, the
    collocation points and 1), where the collocation equations are not imposed."""
    knots = np.unique(np.r_[tau, 1.0])
    return 0.5 * (knots[:-1] + knots[1:])


def defects(tr: Transcription, w: np.ndarray, P: np.ndarray,
            tau: np.ndarray | None = None) -> np.ndarray:
    """Collocation defect at local times ``tau`` (default ``test_points``) of every interval,
    (N, len(tau), 6) [-].

    ``(dX/dtau - h_k f(X, u_k, a_y)) / s_x``: the residual of the discretised dynamics, in the
    same scaled units as the collocation constraints, at points where they are not imposed;
    a_y there solves the algebraic loop (Newton from the interpolated value).
    """

    poly = Polynomial.of(tr, w, P)
    N = poly.intervals
    tau = test_points(poly.tau) if tau is None else np.atleast_1d(np.asarray(tau, float))
    L, dL = lagrange(poly.tau, tau), lagrange(poly.tau, tau, derivative=True)
    X = np.einsum("ij,kjn->kin", L, poly.nodes)            # (N, m, 6)
    dX = np.einsum("ij,kjn->kin", dL, poly.nodes)
    z0 = np.einsum("ij,kj->ki", lagrange(poly.tau[1:], tau), poly.ay_nodes)
    m = tau.size
    n_p = tr.model.f.size1_in(3)
    p = np.asarray(P[:n_p], dtype=float)
    Xf = X.reshape(N * m, NX)
    u = np.repeat(poly.u, m)
    xup = np.vstack([Xf.T, u[None, :], np.tile(p[:, None], (1, N * m))])
    z = np.asarray(vehicles.ay_solver(tr.model).map(N * m)(z0.reshape(1, -1), xup))
    xdot = np.asarray(tr.model.f.map(N * m)(Xf.T, u[None, :], z, xup[NX + 1:])[0]).T
    h = np.diff(poly.t_mesh)
    scale = tr._state_scale(P)
    return (dX - h[:, None, None] * xdot.reshape(N, m, NX)) / scale


def error_estimate(tr: Transcription, w: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Largest scaled collocation defect of each interval, (N,) [-] (see ``defects``)."""
    return np.max(np.abs(defects(tr, w, P)), axis=(1, 2))


def split(fractions: np.ndarray, errors: np.ndarray, tol: float, degree: int,
          max_pieces: int = 4) -> np.ndarray:
    """New mesh fractions: each interval with an error above ``tol`` is cut into equal pieces,
    as many as the local defect's h^(d+1) behaviour needs to get under ``tol`` (2 to
    ``max_pieces``); the others are kept."""
    fractions, errors = np.asarray(fractions, float), np.asarray(errors, float)
    need = np.ceil((np.maximum(errors, tol) / tol) ** (1.0 / (degree + 1)))
    pieces = np.where(errors > tol, np.clip(need, 2, max_pieces), 1).astype(int)
    out = np.repeat(fractions / pieces, pieces)
    return out / out.sum()


# --- refinement ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RefineStep:
    """One solve of the refinement: intervals, largest error estimate [-], T [s], R_eff [m]."""

    intervals: int
    max_error: float
    final_time: float
    effective_radius: float
    iterations: int
    solve_time: float
    success: bool

    def as_dict(self) -> dict:
        return {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                for k, v in self.__dict__.items()}


def refine(problem: Problem, model: str, tol: float | None = None,
           max_iter: int | None = None, intervals: int | None = None,
           first: Result | None = None) -> Result:
    """Solve on the problem's default mesh (graded by ``transcription.grading``), then split
    the intervals whose error estimate (``error_estimate``) exceeds ``tol`` and re-solve, warm-started from the interpolated
    previous solution, until every interval is under ``tol`` or ``max_iter`` re-meshes.

    ``tol`` [-] and ``max_iter`` default to ``transcription.refine_tol`` and
    ``transcription.refine_max_iter``; ``first``: a solved Result of this problem to start
    from instead of the default-mesh solve (e.g. the best of several starts). Returns the last
    successful Result, its ``refinement`` holding the history, or the failed Result if the
    first solve fails.
    """
    from . import solver

    settings = problem.transcription
    tol = settings.refine_tol if tol is None else tol
    max_iter = settings.refine_max_iter if max_iter is None else max_iter
    if not (math.isfinite(tol) and tol > 0) or int(max_iter) != max_iter or max_iter < 0:
        raise ValueError(f"tol must be > 0 and max_iter an integer >= 0, got {tol}, {max_iter}")
    N = first.intervals if first is not None else intervals or settings.intervals
    fractions, initial, history = None, None, []
    best, total_time = None, 0.0
    for iteration in range(max_iter + 1):
        if iteration == 0 and first is not None:
            result = first
        else:
            result = solver.solve_robust(problem, model, N, fractions=fractions,
                                         initial=initial)
        total_time += result.solve_time
        if not result.success:
            history.append(RefineStep(N, math.nan, math.nan, math.nan, result.iterations,
                                      result.solve_time, False))
            break
        tr = solver.transcription(problem, model, N)
        errors = error_estimate(tr, result.warm["w"], result.warm["P"])
        history.append(RefineStep(N, float(errors.max()), result.final_time,
                                  result.effective_radius, result.iterations,
                                  result.solve_time, True))
        best = result
        if errors.max() <= tol or iteration == max_iter:
            break
        fractions = split(tr.fractions(result.warm["P"]), errors, tol, tr.structure.degree)
        initial = interpolator(Polynomial.of_result(tr, result))
        N = fractions.size
    final = best if best is not None else result
    converged = best is not None and history[-1].success and history[-1].max_error <= tol
    info = {"tolerance": tol, "max_iter": max_iter, "converged": bool(converged),
            "total_solve_time": total_time, "steps": [s.as_dict() for s in history]}
    return replace(final, refinement=info)
