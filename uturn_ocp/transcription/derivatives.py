"""IPOPT's derivative Functions of a transcription, assembled from one interval's.

The NLP maps one collocation interval Function over its N intervals
(``interval.interval_function``), inlined into an SX graph. Left to itself, nlpsol
differentiates that whole graph: the same interval's Jacobian and Hessian worked out N times
over, most of a build (docs/performance.md §4). Here the interval's constraint
Jacobian and Lagrangian Hessian are built once, in the interval's own variables
(:func:`interval_columns`), mapped over the N intervals and scattered into the NLP's sparsity
by index arithmetic. The rows outside the intervals (boundary, node and terminal
constraints), the Mayer objective and the control jumps between intervals touch a few
variables each and are differentiated directly.

:func:`for_ipopt` returns the NLP for nlpsol on MX symbols (g the interval's rows mapped, and
the rest: given the whole SX graph, nlpsol spends a tenth of a second analysing it again)
and the three Functions under the nlpsol options that take them, with nlpsol's own
signatures. A solver built with them solves the same NLP, the derivatives' values those of
the symbolic ones (bitwise on the U-turn; within 1e-13 where the free-speed interval's
merged subexpressions sum in another order).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .transcription import Transcription


def interval_columns(tr: Transcription) -> np.ndarray:
    """(n_v, N) indices into w of each interval's own variables, in the order of the interval
    Function's inputs: X0, X1, Xc (point after point), U, Z, the scaled horizon (a free one)
    and the globals."""
    idx, ocp = tr.index, tr.ocp
    shared = ([idx["T"]] if ocp.horizon.free else []) + [idx[g] for g in ocp.globals.names]
    columns = [np.concatenate([np.ravel(block) for block in
                               (idx["X"][k], idx["X"][k + 1], idx["Xc"][k], idx["U"][k],
                                idx["Z"][k], *shared)]).astype(int)
               for k in range(tr.intervals)]
    return np.column_stack(columns)


def _interval_derivatives(tr: Transcription, n_v: int):
    """The interval's rows g_k; g_k and its Jacobian's nonzeros; the nonzeros of the Hessian
    of lam_k'g_k + sigma w_u effort_k in its variables v: SX Functions of (v, data, P[,
    lam_k, sigma]) (``data``: the interval's, ``Transcription.interval_data``), and the two
    sparsities."""
    F = tr.interval
    v, P = ca.SX.sym("v", n_v), ca.SX.sym("P", tr.P.size)
    frac = ca.SX.sym("data", F.size1_in("data"))
    sizes = [F.size1_in(i) for i in range(F.n_in() - 2)]  # all but data and P
    g, effort = F(*ca.vertsplit(v, np.cumsum([0] + sizes).tolist()), frac, P)
    lam, sigma = ca.SX.sym("lam", g.numel()), ca.SX.sym("sigma")
    J = ca.jacobian(g, v)
    H = ca.hessian(ca.dot(lam, g) + sigma * (tr.ocp.control_weight or 0.0) * effort, v)[0]
    rows = ca.Function("interval_g", [v, frac, P], [g])
    jac = ca.Function("interval_jac", [v, frac, P], [g, _nonzeros(J)])
    hess = ca.Function("interval_hess", [v, frac, P, lam, sigma], [_nonzeros(H)])
    return rows, jac, hess, J.sparsity(), H.sparsity()


def _nonzeros(M: ca.SX) -> ca.SX:
    """The structural nonzeros of ``M`` as a column, in CasADi's (column-major) order."""
    return ca.vertcat(*M.nonzeros()) if M.nnz() else ca.SX(0, 1)


def _triplet(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sp.get_triplet()
    return np.asarray(rows, int), np.asarray(cols, int)


def _sparsity(n_rows: int, n_cols: int, rows, cols) -> ca.Sparsity:
    return ca.Sparsity.triplet(n_rows, n_cols, [int(i) for i in rows], [int(i) for i in cols])


def jacobian_pattern(interval: ca.Sparsity, rest: ca.Sparsity, V: np.ndarray,
                     n_w: int) -> tuple[ca.Sparsity, np.ndarray]:
    """(pattern, order): the NLP's constraint Jacobian pattern, and the permutation taking the
    nonzeros stacked as [interval 0, ..., interval N-1, the rest] into its column-major
    order. Interval k's rows are k m + its own rows (m rows an interval), its columns
    ``V[:, k]``; the rest's rows follow the N m interval rows."""
    m, N = interval.size1(), V.shape[1]
    jr, jc = _triplet(interval)
    rr, rc = _triplet(rest)
    rows = np.concatenate([jr + k * m for k in range(N)] + [rr + N * m])
    cols = np.concatenate([V[jc, k] for k in range(N)] + [rc])
    order = np.lexsort((rows, cols))
    pattern = _sparsity(N * m + rest.size1(), n_w, rows[order], cols[order])
    if pattern.nnz() != rows.size:
        raise AssertionError("two Jacobian entries on one element")
    return pattern, order


def hessian_pattern(interval: ca.Sparsity, rest: ca.Sparsity, V: np.ndarray,
                    n_w: int) -> tuple[ca.Sparsity, np.ndarray, ca.DM]:
    """(pattern, upper, summing) of the Lagrangian Hessian's upper triangle: its pattern, the
    entries of the stacked interval Hessians (interval after interval, each its full
    symmetric pattern ``interval``) that fall on or above the diagonal, and the 0/1 matrix
    that sums those and the rest's entries (already upper, pattern ``rest``) into the
    pattern's nonzeros, where intervals share a variable (the nodes, the horizon, the
    globals)."""
    hr, hc = _triplet(interval)
    gr, gc = V[hr, :].T.ravel(), V[hc, :].T.ravel()
    upper = np.flatnonzero(gr <= gc)
    sr, sc = _triplet(rest)
    rows = np.concatenate([gr[upper], sr])
    cols = np.concatenate([gc[upper], sc])
    element, where = np.unique(cols.astype(np.int64) * n_w + rows, return_inverse=True)
    pattern = _sparsity(n_w, n_w, element % n_w, element // n_w)
    summing = ca.DM(_sparsity(element.size, rows.size, where, np.arange(rows.size)), 1.0)
    return pattern, upper, summing


def for_ipopt(tr: Transcription) -> tuple[dict, dict]:
    """(nlp, options) for ``ca.nlpsol(name, "ipopt", nlp, {**ipopt_options, **options})``:
    ``nlp`` is ``tr.nlp`` on MX symbols, ``options`` the derivative Functions
    ``grad_f(x, p) -> (f, df/dx)``, ``jac_g(x, p) -> (g, dg/dx)`` and ``hess_lag(x, p, lam_f,
    lam_g)`` -> the upper triangle of the Hessian of lam_f f + lam_g'g in x. They are named
    as nlpsol names its own, so that a compiled library of the solver (``solve.compiled``)
    exports them under the names nlpsol looks for when it loads one."""
    w, P, f, g = (tr.nlp[k] for k in ("x", "p", "f", "g"))
    N, n_w, n_g = tr.intervals, w.numel(), g.numel()
    V = interval_columns(tr)
    n_v = V.shape[0]
    rows_k, jac_k, hess_k, J_sp, H_sp = _interval_derivatives(tr, n_v)
    m = J_sp.size1()  # rows per interval: the NLP's first N m rows, interval after interval
    # the rest: boundary, node and terminal rows, the Mayer objective (a few variables) and
    # the control jumps between intervals (the controls)
    g_rest = g[N * m:]
    lam_rest, sigma = ca.SX.sym("lam_rest", g_rest.numel()), ca.SX.sym("sigma")
    J_rest = ca.jacobian(g_rest, w)
    outside = tr.mayer + tr.ocp.jump_weight * tr.jumps if tr.ocp.jump_weight else tr.mayer
    H_rest = ca.triu(ca.hessian(sigma * outside + ca.dot(lam_rest, g_rest), w)[0])
    # three Functions, so that each of IPOPT's evaluations computes only its own part
    rest_g = ca.Function("rest_g", [w, P], [g_rest])
    rest_jac = ca.Function("rest_jac", [w, P], [_nonzeros(J_rest)])
    rest_hess = ca.Function("rest_hess", [w, P, lam_rest, sigma], [_nonzeros(H_rest)])
    J_global, order = jacobian_pattern(J_sp, J_rest.sparsity(), V, n_w)
    H_global, upper, summing = hessian_pattern(H_sp, H_rest.sparsity(), V, n_w)

    x, p = ca.MX.sym("x", n_w), ca.MX.sym("p", P.numel())
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
    v = ca.reshape(x[V.ravel(order="F").tolist()], n_v, N)
    fractions = tr.interval_data(p)  # one column per interval
    g_r = rest_g(x, p)
    g_of_jac, J_k = jac_k.map(N, [False, False, True], [False, False])(v, fractions, p)
    jac_g = ca.Function("nlp_jac_g", [x, p],
                        [ca.vertcat(ca.vec(g_of_jac), g_r),
                         ca.MX(J_global, ca.vertcat(ca.vec(J_k), rest_jac(x, p))[
                             order.tolist()])],
                        ["x", "p"], ["g", "jac_g_x"])
    H_k = hess_k.map(N, [False, False, True, False, True], [False])(
        v, fractions, p, ca.reshape(lam_g[:N * m], m, N), lam_f)
    entries = ca.vertcat(ca.vec(H_k)[upper.tolist()], rest_hess(x, p, lam_g[N * m:], lam_f))
    hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g],
                           [ca.MX(H_global, ca.mtimes(summing, entries))],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    grad_f = ca.Function("nlp_grad_f", [w, P], [f, ca.gradient(f, w)], ["x", "p"],
                         ["f", "grad_f_x"])
    g_mapped = rows_k.map(N, [False, False, True], [False])(v, fractions, p)
    nlp = {"x": x, "p": p, "f": ca.Function("f", [w, P], [f])(x, p),
           "g": ca.vertcat(ca.vec(g_mapped), g_r)}
    return nlp, {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}
