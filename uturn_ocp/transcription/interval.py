"""One collocation interval as an SX Function (:func:`interval_function`), which the NLP maps
over its N intervals (``direct_collocation._transcribe``), and the decision-vector blocks it
is given, one column per interval (:func:`_columns`)."""
from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ..models.layout import Layout
from ..ocp.base import Ocp
from . import road_data
from .collocation import Collocation


def _columns(w: ca.SX, index: np.ndarray) -> ca.SX:
    """The block of ``w`` at ``index`` (N or N + 1 consecutive rows of a contiguous block) as a
    matrix with one column per row of ``index``."""
    rows = index.shape[0]
    n = index.size
    if n == 0:
        return ca.SX(0, rows)
    first = int(index.flat[0])
    if not np.array_equal(index.ravel(), np.arange(first, first + n)):
        raise ValueError("decision-vector block is not contiguous")
    return ca.reshape(w[first:first + n], n // rows, rows)


def mapped_inputs(w: ca.SX, P: ca.SX, index: dict, ocp: Ocp, data: ca.SX) -> dict:
    """The inputs of the interval Function for all N intervals at once, one column per
    interval, by input name (for ``Function.map(N)``): the blocks of the decision vector
    ``w`` laid out by ``index``, the horizon and the globals repeated, the intervals' ``data``
    (``Transcription.interval_data``) and ``P`` repeated."""
    N = index["U"].shape[0]
    X = _columns(w, index["X"])
    names = ocp.globals.names
    return {"X0": X[:, :N], "X1": X[:, 1:], "Xc": _columns(w, index["Xc"]),
            "U": _columns(w, index["U"]), "Z": _columns(w, index["Z"]),
            "T": ca.repmat(w[index["T"][0]], 1, N) if ocp.horizon.free else ca.SX(0, N),
            "G": ca.repmat(ca.vertcat(*[w[index[g][0]] for g in names]), 1, N) if names
            else ca.SX(0, N),
            "data": data, "P": ca.repmat(P, 1, N)}


class Interval(NamedTuple):
    """One interval's rows (:func:`interval_function`)."""

    function: ca.Function
    """(X0, X1, Xc, U, Z, T~, G, data, P) -> (g, effort)."""
    lower: np.ndarray
    upper: np.ndarray
    """The numeric bounds of g."""
    quadrature: ca.Function | None
    """(X0, Xc, U, Z, T~, G, data, P) -> Xq: the quadrature states at the collocation points
    (d nq, scaled, point after point); None without quadrature states."""
    quadrature_states: tuple[int, ...]
    """Indices of the states integrated by quadrature, in the state layout."""


def interval_function(method: "DirectCollocation", ocp: Ocp, colloc: Collocation,
                      P_layout: Layout, quad: tuple[int, ...] | None = None) -> Interval:
    """One collocation interval as an SX Function:

    ``(X0, X1, Xc, U, Z, T~, G, data, P) -> (g, effort)`` with the scaled states at the
    interval's start and end (nx each), at its d collocation points (d nx, point after point),
    its control (nu), the algebraics at the collocation points (d nz), the scaled horizon
    (1 for a free horizon, else 0 entries), the scaled globals, the interval's data (its
    length as a fraction of the horizon, then the road data at its collocation points:
    ``Transcription.interval_data``) and the NLP parameter vector. ``g``: per collocation point the
    collocation equations of the collocated states, the algebraic equations, the model's path
    limits and the manoeuvre's path constraints, then continuity (every state);
    ``effort``: fraction * |U|^2 (scaled).

    With ``method.quadrature`` a state the model marks ``Entry.quadrature`` (distance and
    time along a road, the U-turn's position) is integrated by the collocation quadrature
    where no row of this OCP reads it and it has no bound: no collocation equations, its
    values at the collocation points following from the others' derivatives there,
    x_j = x_0 + h sum_l A_jl f_l with A the inverse of the collocation matrix (exact: the
    collocated polynomial's), and its continuity row the quadrature x_1 = x_0 + h (D A) f.
    Its entries of Xc are placeholders no row depends on (fixed in the NLP,
    ``direct_collocation``), whose values ``Interval.quadrature`` gives
    (``Transcription.nodes``). ``quad``: the states to try (default: every marked one); one
    that a row reads after all is collocated.
    """
    model = ocp.model
    d = method.degree
    nx, nu, nz = model.x.size, model.u.size, model.z.size
    free = ocp.horizon.free
    X0, X1 = ca.SX.sym("X0", nx), ca.SX.sym("X1", nx)
    Xc_, U, Z = ca.SX.sym("Xc", d * nx), ca.SX.sym("U", nu), ca.SX.sym("Z", d * nz)
    T_scaled = ca.SX.sym("T", 1 if free else 0)
    G = ca.SX.sym("G", ocp.globals.size)
    road = road_data.entries(ocp)
    data = ca.SX.sym("data", 1 + len(road) * d)
    frac = data[0]
    P, q = P_layout.symbols("P")
    at_point = road_data.at_points(data[1:], ocp, d)
    s_x, s_u, s_z = (ca.vertcat(*[q[n] for n in ocp.scaled_by(lay)])
                     for lay in (model.x, model.u, model.z))
    T = T_scaled * q["scale_T"] if free else q[ocp.horizon.length]
    globals_ = ocp.globals.split(G)
    lo_h, hi_h = model.h_bounds

    rows, lo, hi = [], [], []

    def constrain(expr, lower, upper):
        rows.append(expr)
        n = expr.numel()
        lo.append(np.broadcast_to(lower, n))
        hi.append(np.broadcast_to(upper, n))

    if quad is None:
        quad = quadrature_candidates(method, ocp)
    quad = list(quad)
    kept = [k for k in range(nx) if k not in quad]
    Xc = [X0 * s_x] + [Xc_[j * nx:(j + 1) * nx] * s_x for j in range(d)]
    u = U * s_u
    h = T * frac
    slopes = []
    for j in range(1, d + 1):
        z = Z[(j - 1) * nz:j * nz] * s_z
        q_j = {**q, **at_point[j - 1]}
        p = ca.vertcat(*[q_j[e.name] for e in model.p])
        out = model.f(x=Xc[j], u=u, z=z, p=p)
        slopes.append(out["xdot"])
        slope = sum(colloc.C[r, j] * Xc[r] for r in range(d + 1))
        constrain(((slope - h * out["xdot"]) / s_x)[kept], 0, 0)
        constrain(out["alg"] / s_z, 0, 0)
        if lo_h.size:
            constrain(out["h"], lo_h, hi_h)
        for expr, lower, upper in ocp.path(model.x.split(Xc[j]), globals_, q_j):
            constrain(expr, lower, upper)
    end = sum(colloc.D[r] * Xc[r] for r in range(d + 1))
    quadrature = None
    if quad:
        A = integration_matrix(colloc)
        f = ca.horzcat(*slopes)[quad, :]  # (nq, d): the quadrature states' derivatives
        points = [X0[quad] * s_x[quad] + h * ca.mtimes(f, A[j, :].reshape((-1, 1)))
                  for j in range(d)]
        through = colloc.D[1:] @ A  # the end of the interval, as weights of the derivatives
        end_q = X0[quad] * s_x[quad] + h * ca.mtimes(f, through.reshape((-1, 1)))
        end = ca.vertcat(*[end_q[quad.index(k)] if k in quad else end[k] for k in range(nx)])
        Xq = ca.vertcat(*[x / s_x[quad] for x in points])
        quadrature = ca.Function("quadrature", [X0, Xc_, U, Z, T_scaled, G, data, P], [Xq],
                                 ["X0", "Xc", "U", "Z", "T", "G", "data", "P"], ["Xq"])
    constrain((X1 * s_x - end) / s_x, 0, 0)
    g = ca.vertcat(*rows)
    read = [k for k in quad if ca.depends_on(g, Xc_[[j * nx + k for j in range(d)]])]
    if read:  # a row reads it at the collocation points: collocated after all
        return interval_function(method, ocp, colloc, P_layout,
                                 tuple(k for k in quad if k not in read))
    if ocp.merge_subexpressions:  # not for the U-turn: its rounding moves a multi-start optimum
        g = ca.cse(g)
    effort = frac * ca.sumsqr(U)
    F = ca.Function("interval", [X0, X1, Xc_, U, Z, T_scaled, G, data, P], [g, effort],
                    ["X0", "X1", "Xc", "U", "Z", "T", "G", "data", "P"], ["g", "effort"])
    return Interval(F, np.concatenate(lo).astype(float), np.concatenate(hi).astype(float),
                    quadrature, tuple(quad))


def quadrature_candidates(method: "DirectCollocation", ocp: Ocp) -> tuple[int, ...]:
    """The states :func:`interval_function` tries to integrate by quadrature: with
    ``method.quadrature``, those the model marks (``Entry.quadrature``) that have no limit
    and no sign bound (a bound at the collocation points is a row that reads them)."""
    if not method.quadrature:
        return ()
    x = ocp.model.x
    return tuple(x.index(e.name) for e in x
                 if e.quadrature and e.limit is None and e.name not in ocp.signs)


def integration_matrix(colloc: Collocation) -> np.ndarray:
    """A (d, d): the state at collocation point j is x_0 + h sum_l A_jl f_l for the collocated
    polynomial (the inverse of the collocation equations' matrix C[l, j], l, j >= 1; the
    columns of C sum to 0, so a constant passes through)."""
    return np.linalg.inv(colloc.C[1:, 1:].T)
