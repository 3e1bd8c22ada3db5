"""The KKT system at a solution of the NLP and its adjoint solves: the pieces of K (the
Hessian of the Lagrangian, the Jacobian, the barrier's |lam|/slack of every row and bound,
:class:`_Point`), K itself for the three treatments of the weakly active set, and the total
derivatives dy/dP of linear functionals of w (:func:`parameter_derivatives`). The method is
that of ``analysis.sensitivity`` (its docstring, docs/sensitivities.md); the linear algebra is
``analysis.sparse``'s."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..solve import nlp
from ..solve.nlp import Solution
from ..transcription import Structure
from .sparse import ORDERS, RESIDUAL_TOL, Product, linear_solve, woodbury

SIGMA_ACTIVE = 1e6
"""An inequality (or bound) with |lam| / slack above this is a row of its own, with 1/sigma
on the multiplier block (:func:`_compliance`), rather than condensed into H as sigma a'a:
the same barrier treatment, better conditioned [-]."""
SIGMA_WEAK = 1e-3
"""The weakly active: |lam| / slack above this and at most SIGMA_ACTIVE [-]."""
WEAK_FACTOR = 10.0
"""The check: the weakly active rows' |lam| / slack times and divided by this [-]."""
BOUND_RELAX = 1e-8
"""IPOPT's ``bound_relax_factor`` (its default, not a user option): IPOPT relaxes every
inequality row's bounds by this times max(1, |bound|) and solves its barrier problem on the
relaxed bounds, so a row's slack, and with it |lam|/slack, is measured from there [-]."""
LOW_RANK_MAX = 64
"""Most weakly active rows and bounds for which the degeneracy check reuses the barrier
factorization (the Woodbury identity, one column per row); above, each check factorizes its
own K (cheaper: CasADi converts every dense column between numpy and DM) [-]."""
REGULARISATION = 1e-12
"""-delta on the multiplier block of the KKT matrix (IPOPT's delta_c): keeps it regular where
the active rows are linearly dependent [-]."""


@dataclass
class _Point:
    """The numeric pieces of the KKT system at a solution."""

    H: ca.DM
    J: ca.DM
    sigma_g: np.ndarray
    sigma_x: np.ndarray
    equality: np.ndarray
    fixed: np.ndarray
    compliant: bool = True
    """Active inequality rows with their barrier compliance 1/sigma (:func:`_compliance`);
    False: as exact equalities (the fallback where that system is not solvable)."""
    unordered: np.ndarray | None = None
    """(k, 2) variable pairs whose coupling the LU's order does not follow: each control and
    the next interval's, where the objective weighs their jumps (``Transcription.jump_pairs``,
    ``sparse.ordering_pattern``)."""

    @classmethod
    def at(cls, tr, w, P, lam_g, lam_x, solver_functions: dict,
           bounds: tuple | None = None) -> "_Point":
        """The KKT pieces at (w, P, lam): the Hessian and the Jacobian from the solver's own
        Functions where ``solver_functions`` has them (``solve.nlp.derivative_functions``:
        nothing to build), else from ``tr.kkt_functions``; ``bounds``: the (lbg, ubg) the
        point was solved with (``Solution.bounds``; None: the NLP's own)."""
        H, J, g = _derivatives(tr, w, P, lam_g, solver_functions)
        lbg, ubg = (tr.lbg, tr.ubg) if bounds is None else bounds
        equality = lbg == ubg
        bound = np.where(lam_g >= 0, ubg, lbg)
        slack_g = (np.where(lam_g >= 0, ubg - g, g - lbg)
                   + BOUND_RELAX * np.maximum(1.0, np.abs(bound)))
        slack_x = np.where(lam_x >= 0, tr.ubw - w, w - tr.lbw)
        return cls(H=H, J=J, unordered=tr.jump_pairs(),
                   sigma_g=np.where(equality, 0.0, _ratio(lam_g, slack_g)),
                   sigma_x=_ratio(lam_x, slack_x), equality=equality,
                   fixed=tr.lbw == tr.ubw)

    def weakly_active(self) -> int:
        return int(np.sum(_weak(self.sigma_g)) + np.sum(_weak(self.sigma_x) & ~self.fixed))

    def _partition(self) -> dict:
        """The rows and bounds by their role: ``rows`` (equalities and active inequalities),
        ``cond`` (the other inequalities, condensed), ``bounds`` (fixed and active bounds),
        ``sig_x`` (the other bounds' sigma), ``weak_g``/``weak_x`` (the weakly active
        condensed rows and bounds)."""
        strong_x = self.fixed | (self.sigma_x > SIGMA_ACTIVE)
        sig_x = np.where(strong_x, 0.0, self.sigma_x)
        cond = np.flatnonzero(~self.equality & (self.sigma_g <= SIGMA_ACTIVE))
        return {"rows": np.flatnonzero(self.equality | (self.sigma_g > SIGMA_ACTIVE)),
                "cond": cond, "bounds": np.flatnonzero(strong_x), "sig_x": sig_x,
                "weak_g": cond[_weak(self.sigma_g[cond])],
                "weak_x": np.flatnonzero(_weak(sig_x))}

    def matrix(self, factor: float = 1.0) -> ca.DM:
        """K with the weakly active rows' and bounds' sigma times ``factor``: equalities,
        fixed bounds and the active rows and bounds as rows of K, with -(1/sigma +
        REGULARISATION) on the multiplier block for an active inequality (its compliance,
        :func:`_compliance`; -REGULARISATION alone for the others and when not
        ``compliant``); the other inequalities as J' diag(sigma) J in H, the other bounds as
        sigma on its diagonal."""
        part = self._partition()
        rows, cond, bounds = part["rows"], part["cond"], part["bounds"]
        sig_g = self._sigma_g(factor)
        sig_x = np.where(_weak(part["sig_x"]), factor, 1.0) * part["sig_x"]
        nw = self.H.size1()
        Jc = self.J[cond.tolist(), :]
        H = self.H + ca.diag(ca.DM(sig_x)) + ca.mtimes([Jc.T, ca.diag(ca.DM(sig_g[cond])), Jc])
        E = ca.DM(ca.Sparsity.triplet(len(bounds), nw, list(range(len(bounds))),
                                      bounds.tolist()), 1.0)
        A = ca.vertcat(self.J[rows.tolist(), :], E)
        exact_g, exact_x = self.equality[rows], self.fixed[bounds]
        if not self.compliant:
            exact_g, exact_x = np.ones_like(exact_g), np.ones_like(exact_x)
        compliance = np.concatenate([_compliance(self.sigma_g[rows], exact_g),
                                     _compliance(self.sigma_x[bounds], exact_x)])
        return ca.blockcat([[H, A.T], [A, ca.diag(ca.DM(-compliance))]])

    def solve(self, rhs: np.ndarray, orders="all") -> tuple[dict, dict]:
        """({treatment: (z_w, z_lam over all rows, relative residual)}, {order: seconds}) of
        the adjoint K z = [rhs; 0] for the three treatments of the weakly active set:
        ``barrier`` (sigma = |lam|/slack), ``stiff`` (the weakly active rows' and bounds'
        sigma times WEAK_FACTOR: nearly active) and ``soft`` (divided by it: nearly
        inactive). A check treatment's K is the barrier K plus U diag((f - 1) sigma) U'
        (:meth:`_weak_columns`). With at most LOW_RANK_MAX weakly active rows and bounds, one
        factorization serves all three (:func:`woodbury` from K^-1 [rhs, U]); with more, or
        where the update's residual in its own K is not below RESIDUAL_TOL, a check
        factorizes its own K (``orders``: :func:`linear_solve`)."""
        part = self._partition()
        nw, m, c = self.H.size1(), len(part["rows"]) + len(part["bounds"]), rhs.shape[1]
        shared = len(part["weak_g"]) + len(part["weak_x"]) <= LOW_RANK_MAX
        U, sigma = self._weak_columns(part) if shared else (np.zeros((nw, 0)), np.zeros(0))
        K = self.matrix()
        K_times = Product(K)
        b = np.vstack([np.column_stack([rhs, U]), np.zeros((m, c + U.shape[1]))])
        X, _, seconds = linear_solve(K, b, orders, unordered=self.unordered)
        b, Y, YU = b[:, :c], X[:, :c], X[:, c:]

        def updated(factor):  # Z -> K_t Z: the barrier K plus the low-rank term
            def apply(Z):
                KZ = K_times(Z)
                KZ[:nw] += U @ ((factor - 1.0) * sigma[:, None] * (U.T @ Z[:nw]))
                return KZ
            return apply

        out = {"barrier": self._adjoint(Y, b, updated(1.0), 1.0, part)}
        for treatment, factor in (("stiff", WEAK_FACTOR), ("soft", 1.0 / WEAK_FACTOR)):
            z = None
            if shared:
                Y_t = woodbury(Y, YU, U, (factor - 1.0) * sigma)
                z = self._adjoint(Y_t, b, updated(factor), factor, part)
            if z is None or not z[2] <= RESIDUAL_TOL:
                K_t = self.matrix(factor)
                # a check estimates the spread: RESIDUAL_TOL is accurate enough for it
                Y_t, _, _ = linear_solve(K_t, b, orders if orders != "all" else tuple(ORDERS),
                                         target=RESIDUAL_TOL, unordered=self.unordered)
                z = self._adjoint(Y_t, b, Product(K_t), factor, part)
            out[treatment] = z
        return out, seconds

    def _sigma_g(self, factor: float) -> np.ndarray:
        """The rows' |lam|/slack with the weakly active ones' times ``factor``."""
        return np.where(_weak(self.sigma_g), factor, 1.0) * self.sigma_g

    def _weak_columns(self, part: dict) -> tuple[np.ndarray, np.ndarray]:
        """(U, sigma): the weakly active condensed rows' Jacobian rows and the weakly active
        bounds' unit vectors as the columns of U (nw x k), and their |lam|/slack."""
        weak_g, weak_x = part["weak_g"], part["weak_x"]
        U = np.zeros((self.H.size1(), len(weak_g) + len(weak_x)))
        U[:, :len(weak_g)] = np.asarray(ca.densify(self.J[weak_g.tolist(), :])).T
        U[weak_x, len(weak_g) + np.arange(len(weak_x))] = 1.0
        return U, np.concatenate([self.sigma_g[weak_g], part["sig_x"][weak_x]])

    def _adjoint(self, Z: np.ndarray, b: np.ndarray, apply, factor: float,
                 part: dict) -> tuple[np.ndarray, np.ndarray, float]:
        """(z_w, z_lam over all rows, relative residual of K Z = b, ``apply``: Z -> K Z)
        from a solution Z."""
        residual = (float(np.max(np.abs(b - apply(Z))) / max(np.max(np.abs(b)), 1e-300))
                    if np.all(np.isfinite(Z)) else math.inf)
        nw, rows, cond = self.H.size1(), part["rows"], part["cond"]
        z_w = Z[:nw]
        z_lam = np.zeros((self.J.size1(), Z.shape[1]))
        z_lam[rows] = Z[nw:nw + len(rows)]
        # a condensed row's multiplier follows its slack: d lam = sigma d g
        Jc = self.J[cond.tolist(), :]
        z_lam[cond] = self._sigma_g(factor)[cond, None] * np.asarray(ca.mtimes(Jc, ca.DM(z_w)))
        return z_w, z_lam, residual


def _derivatives(tr, w, P, lam_g, solver_functions: dict) -> tuple[ca.DM, ca.DM, np.ndarray]:
    """(H, J, g): the Hessian of the Lagrangian in w (both triangles), the constraint
    Jacobian and the constraints at (w, P, lam_g)."""
    if "hess_lag" in solver_functions and "jac_g" in solver_functions:
        g, J = solver_functions["jac_g"](w, P)
        H = solver_functions["hess_lag"](w, P, 1.0, lam_g)
        if H.sparsity().is_triu():  # IPOPT's Hessian is its upper triangle
            H = H + ca.triu(H, False).T
        return H, J, np.asarray(g).ravel()
    F = tr.kkt_functions
    return F["hess_L"](w, P, lam_g), F["jac_g"](w, P), np.asarray(F["g"](w, P)).ravel()


_PREFERRED: dict = {}
"""id(transcription) -> the order that was fastest on its first KKT system."""


def _orders_for(tr) -> tuple | str:
    """The orders to try for a transcription: the first time ``all`` (timed, the fastest that
    met RESIDUAL_TOL remembered), then the remembered one first."""
    first = _PREFERRED.get(id(tr))
    if first is None:
        return "all"
    return (first,) + tuple(n for n in ORDERS if n != first)


def _compliance(sigma: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """The multiplier block's diagonal for active rows (or bounds): 1/sigma + REGULARISATION
    for an inequality, REGULARISATION for an equality or a fixed bound. Row i of
    [[H, a'], [a, -1/sigma]] [dw; dlam] = [r; 0] is dlam = sigma a dw: the barrier treatment
    of a condensed row, written as a row (well conditioned where sigma is large) instead of
    as sigma a'a in H; sigma -> infinity is the exact equality."""
    with np.errstate(divide="ignore"):
        inverse = np.where(exact, 0.0, 1.0 / np.maximum(sigma, 1e-300))
    return inverse + REGULARISATION


def _weak(sigma: np.ndarray) -> np.ndarray:
    return (sigma > SIGMA_WEAK) & (sigma <= SIGMA_ACTIVE)


def _ratio(lam: np.ndarray, slack: np.ndarray) -> np.ndarray:
    """|lam| / slack, 0 for an infinite slack, huge for a zero (or violated) one."""
    s = np.where(np.isfinite(slack), np.maximum(slack, 1e-300), np.inf)
    return np.abs(lam) / s


def parameter_derivatives(solution: Solution, functionals: dict) -> dict:
    """{treatment: (n_outputs + 1, nP) array}: the total derivatives dy/dP of each functional
    (``{name: weights}``, Transcription.functional_gradient) and, last, of the NLP objective,
    for the three treatments of the weakly active set (``barrier``, ``stiff``, ``soft``:
    _Point.solve); plus ``residual`` (the relative KKT residual of each treatment) and
    ``point`` (the _Point)."""
    tr, w, P = solution.transcription, solution.w, solution.P
    F = tr.kkt_functions
    point = _Point.at(tr, w, P, solution.lam_g, solution.lam_x, nlp.derivative_functions(
        Structure.of(solution.problem, solution.model, tr.intervals)), solution.bounds)
    grads = [tr.functional_gradient(weights, w, P) for weights in functionals.values()]
    df_w, df_P = (np.asarray(a).ravel() for a in F["grad_f"](w, P))
    rhs = np.column_stack([g for g, _ in grads] + [df_w])
    direct = np.vstack([p for _, p in grads] + [df_P])
    out, residual = {"point": point}, {}
    solved, seconds = point.solve(rhs, _orders_for(tr))
    if not solved["barrier"][2] <= RESIDUAL_TOL:  # the exact-equality form, as a fallback
        point = replace(point, compliant=False)
        solved, seconds = point.solve(rhs, _orders_for(tr))
        out["point"] = point
    if id(tr) not in _PREFERRED and solved["barrier"][2] <= RESIDUAL_TOL:
        _PREFERRED[id(tr)] = min(seconds, key=seconds.get)
    for treatment, (z_w, z_lam, residual[treatment]) in solved.items():
        # one call for every column: CasADi maps a Function over horizontally repeated inputs
        cross = np.asarray(F["cross"](w, P, solution.lam_g, z_w, z_lam))
        out[treatment] = direct - cross.T
    out["residual"] = residual
    return out
