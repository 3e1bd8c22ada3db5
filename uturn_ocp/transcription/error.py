"""The error estimates of a collocated solution between the collocation points.

Between the collocation points the interval polynomial need not satisfy the dynamics: its
residual there, in units of the state scales (the units of the collocation constraints), is
the per-interval error estimate that drives mesh refinement (``solve.refinement``). Nor need
it keep the path limits, imposed at the collocation points only: :func:`limit_excess` is the
largest excess of each interval, with the algebraics solved from the polynomial's states (the
ones the dynamics give, not the interpolated ones), the second criterion of the refinement.
"""
from __future__ import annotations

import numpy as np

from .collocation import lagrange
from .mesh import Polynomial


def test_points(tau: np.ndarray) -> np.ndarray:
    """Local times between the collocation nodes (midpoints of the gaps between 0, the
    collocation points and 1), where the collocation equations are not imposed."""
    knots = np.unique(np.r_[tau, 1.0])
    return 0.5 * (knots[:-1] + knots[1:])


def defects(tr, w: np.ndarray, P: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
    """Collocation defect at local times ``tau`` (default ``test_points``) of every interval,
    (N, len(tau), nx) [-].

    ``(dX/dtau - h_k f(X, u_k, z)) / s_x``: the residual of the discretised dynamics, in the
    same scaled units as the collocation constraints, at points where they are not imposed;
    z there closes the algebraic loop (Newton from the interpolated value); 0 where none does
    (see :func:`limit_excess`).
    """
    poly = Polynomial.of(tr, w, P)
    N, nx = poly.intervals, tr.model.x.size
    tau = test_points(poly.tau) if tau is None else np.atleast_1d(np.asarray(tau, float))
    dX = np.einsum("ij,kjn->kin", lagrange(poly.tau, tau, derivative=True), poly.nodes)
    out = _between(tr, poly, P, tau)
    h = np.diff(poly.t_mesh)
    scale = tr.scale_values(P)[0]
    defect = (dX - h[:, None, None] * out["xdot"].reshape(N, tau.size, nx)) / scale
    defect[~out["closed"].reshape(N, tau.size)] = 0.0  # no z there: as limit_excess
    return defect


LIMIT_TOL = 1e-3
"""Allowed excess over a path limit between the collocation points, in units of the limit
(its scale) [-]: the refinement's second criterion, and the re-integration check's
(``analysis.verify.CONSTRAINT_TOL``)."""
LIMIT_POINTS = np.linspace(0.0, 1.0, 11)[1:-1]
"""Local times at which :func:`limit_excess` looks (the collocation points themselves keep the
limits)."""


UNCLOSED = 1e-6
"""An algebraic residual above this, in units of the algebraics' scales, means Newton found no
z at a sample [-] (``_between``)."""


def limit_excess(tr, w: np.ndarray, P: np.ndarray, tau: np.ndarray = LIMIT_POINTS) -> np.ndarray:
    """Largest excess of each interval over the model's path limits at local times ``tau``,
    (N,) [-], in units of each limit (``h`` is in units of its scale): max(h - upper,
    lower - h), 0 where every limit is kept; the algebraics closed from the polynomial's
    states (Newton from the interpolated value), as the dynamics give them. A sample where
    no z closes the loop (the combined-slip magic formula's fold: a longitudinal force at
    the tyre's peak, docs/hairpin.md §7) counts as no excess: splitting does not remove a
    fold, and ``--verify`` reports it."""
    model = tr.model
    lower, upper = (np.asarray(b, float) for b in model.h_bounds)
    if lower.size == 0:
        return np.zeros(tr.intervals)
    poly = Polynomial.of(tr, w, P)
    tau = np.atleast_1d(np.asarray(tau, float))
    out = _between(tr, poly, P, tau)
    h = np.asarray(out["h"]).reshape(poly.intervals, tau.size, -1)
    excess = np.maximum(h - upper, lower - h).max(axis=2)
    excess[~out["closed"].reshape(poly.intervals, tau.size)] = 0.0
    return np.maximum(excess.max(axis=1), 0.0)


def _between(tr, poly: Polynomial, P: np.ndarray, tau: np.ndarray) -> dict:
    """The model's outputs (``VehicleModel.evaluate``) at local times ``tau`` of every interval
    (rows interval after interval), from the polynomial's states and the interval's control,
    the algebraics closed by Newton from the interpolated value, and ``closed`` (N m,): where
    they are (residual within UNCLOSED)."""
    model = tr.model
    N, nx, m = poly.intervals, model.x.size, tau.size
    X = np.einsum("ij,kjn->kin", lagrange(poly.tau, tau), poly.nodes).reshape(N * m, nx)
    z0 = np.einsum("ij,kjn->kin", lagrange(poly.tau[1:], tau), poly.z_nodes)
    p = tr.point_parameters(P, np.repeat(np.arange(N), m), np.tile(tau, N))  # (N m, n_p)
    U = np.repeat(poly.u, m, axis=0)
    xup = np.vstack([X.T, U.T, p.T])
    z = np.asarray(model.algebraic_solver.map(N * m)(z0.reshape(N * m, -1).T, xup)).T
    out = model.evaluate(X, U, z, p)
    residual = np.asarray(out["alg"], float).reshape(N * m, -1) / tr.scale_values(P)[2]
    return {**out, "closed": np.all(np.abs(residual) <= UNCLOSED, axis=1)}


def error_estimate(tr, w: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Largest scaled collocation defect of each interval, (N,) [-] (see ``defects``)."""
    return np.max(np.abs(defects(tr, w, P)), axis=(1, 2))
