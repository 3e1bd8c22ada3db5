"""Parametric sensitivities of a solved turn: the derivatives of the final time T, the effective
radius R_eff and the width W with respect to every numeric YAML value of the vehicle, the tyre,
the road and the manoeuvre, from the KKT system at the optimum (no re-solve).

At a local optimum (w*, lam*) of the NLP min f(w, P) s.t. g(w, P) in [lbg, ubg], the
stationarity of the Lagrangian and the active constraints hold identically in P, so
differentiating them gives dw*/dP from one linear system with the KKT matrix
K = [[H, A'], [A, 0]] (H the Hessian of the Lagrangian, A the Jacobian of the active rows).
A metric y(w, P) then has dy/dP = dy/dP|_w - z' [d2L/dw dP ; dg_A/dP] with K z = [dy/dw; 0]:
one solve per metric (the adjoint) gives its derivative with respect to every parameter at
once. Inequalities are taken as IPOPT leaves them (sIPOPT's barrier form): a row with
|lam|/slack > SIGMA_ACTIVE is an active equality row, the others enter H as
J' diag(|lam|/slack) J, and a bounded variable adds |lam_x|/slack to its diagonal.

Two checks come with every result: the envelope theorem, dJ/dP = dL/dP, for the NLP's own
objective (the KKT solve against the multipliers), and the weakly active set (rows with
|lam|/slack between SIGMA_WEAK and SIGMA_ACTIVE): the derivatives are recomputed with those
rows' |lam|/slack times and divided by WEAK_FACTOR; the change is each entry's ``spread``,
and an entry it moves by more than DEGENERATE_TOL is reported as degenerate, with the range,
instead of as a number. YAML values map to P through the parameter layout
(``Entry.source``/``derive``), differentiated by central differences of that map (no solve).
docs/sensitivities.md states the method, the checks and their measured accuracy.
"""
from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..config.errors import ProblemError
from ..config.loader import override
from ..config.schema import Problem, unit_of, value_at
from ..solve import nlp
from ..solve.nlp import Solution
from ..transcription import Structure

OUTPUTS = ("final_time", "effective_radius", "width")
"""The metrics differentiated, where the manoeuvre defines them (free speed: final_time)."""
SECTIONS = ("vehicle", "tyre", "road", "manoeuvre")
"""The YAML sections whose numeric values are differentiated."""
EFFECTIVE = {"vehicle.load_transfer_front": lambda problem: problem.vehicle.lambda_f}
"""Optional values whose null means a value (the derivative is at that value)."""

SIGMA_ACTIVE = 1e6
"""An inequality (or bound) with |lam| / slack above this is a row of its own, with 1/sigma
on the multiplier block (:func:`_compliance`), rather than condensed into H as sigma a'a:
the same barrier treatment, better conditioned [-]."""
SIGMA_WEAK = 1e-3
"""The weakly active: |lam| / slack above this and at most SIGMA_ACTIVE [-]."""
WEAK_FACTOR = 10.0
"""The check: the weakly active rows' |lam| / slack times and divided by this [-]."""
DEGENERATE_TOL = 1e-2
"""An entry is degenerate (a range, not a number) when the check moves its derivative by more
than this fraction [-] (or than FLOOR y / max(|value|, 1) for a derivative near zero)."""
FLOOR = 1e-8
"""Absolute floor of the degeneracy test, relative to y / max(|value|, 1) [-]."""
BRANCH_GAP = 5e-3
"""Another optimum of the multistart within this relative final time is named in the note:
a design change of that order can switch the best turn to it [-]."""
MESH_JUMP = 1e-3
"""A change of the manoeuvre's mesh fractions over the step larger than this fraction of the
largest interval is a jump (an interval moved between road pieces), not a derivative [-]."""
STEP = 1e-6
"""Relative step of the central differences of the YAML -> P map [-]."""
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
RESIDUAL_TOL = 1e-6
"""Largest relative residual of a KKT solve that is accepted [-]."""
ENVELOPE_TOL = 1e-4
"""Largest relative error of the envelope check dJ/dP = dL/dP that is accepted [-]."""


@dataclass(frozen=True)
class Derivative:
    """The derivatives of the metrics with respect to one YAML value [SI per SI].

    ``derivatives[y]``: dy/dvalue (None where it is not defined or degenerate);
    ``elasticities[y]``: (dy/y) / (dvalue/value), percent per percent (None for a zero value);
    ``spread[y]``: how far the derivative moves when the weakly active constraints are made
    nearly active or nearly inactive (WEAK_FACTOR), an estimate of its accuracy [SI per SI];
    ``ranges[y]``: that range, for a degenerate entry; ``note`` says why an entry is None."""

    key: str
    value: float
    unit: str
    derivatives: dict
    elasticities: dict
    spread: dict
    ranges: dict = field(default_factory=dict)
    note: str | None = None


@dataclass
class Sensitivities:
    """Every YAML value's :class:`Derivative` for one model's solution, with the checks."""

    model: str
    values: dict
    """The differentiated metrics at the solution [SI]."""
    entries: dict
    """YAML key -> Derivative, in schema order."""
    checks: dict
    """``envelope_residual`` (relative, dJ/dP of the KKT solve against dL/dP),
    ``kkt_residual`` and ``kkt_residual_check`` (relative, of the derivative's and of the
    check's solves), ``weakly_active`` (rows and bounds), ``active_rows`` (``compliant``:
    the active inequalities with their barrier compliance 1/sigma; ``exact``: as exact
    equalities, the fallback where that form is not solvable), ``time`` [s]."""
    note: str | None = None

    @property
    def outputs(self) -> tuple:
        return tuple(self.values)

    def ranked(self, output: str = "effective_radius") -> list:
        """The entries by the size of their elasticity of ``output`` (undefined last)."""
        def size(d: Derivative) -> float:
            e = d.elasticities.get(output)
            return -abs(e) if e is not None and math.isfinite(e) else math.inf
        return sorted(self.entries.values(), key=size)

    def as_dict(self) -> dict:
        """The JSON form, two keys of a model's results: ``sensitivities`` {key: {output:
        dy/dvalue, "elasticity": {output: %/%}, "spread": {output: ...}, "value", "unit", and
        "range"/"note" where they apply}} and ``sensitivity_checks`` (``checks``, ``note``)."""
        out = {}
        for key, d in self.entries.items():
            entry = {name: d.derivatives.get(name) for name in OUTPUTS}
            entry.update(value=d.value, unit=d.unit, elasticity=dict(d.elasticities),
                         spread=dict(d.spread))
            if d.ranges:
                entry["range"] = {k: list(v) for k, v in d.ranges.items()}
            if d.note:
                entry["note"] = d.note
            out[key] = entry
        return {"sensitivities": out,
                "sensitivity_checks": {**self.checks, "values": dict(self.values),
                                       "note": self.note}}


# --- the KKT system --------------------------------------------------------------------------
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

    @classmethod
    def at(cls, tr, w, P, lam_g, lam_x, solver_functions: dict) -> "_Point":
        """The KKT pieces at (w, P, lam): the Hessian and the Jacobian from the solver's own
        Functions where ``solver_functions`` has them (``solve.nlp.derivative_functions``:
        nothing to build), else from ``tr.kkt_functions``."""
        H, J, g = _derivatives(tr, w, P, lam_g, solver_functions)
        equality = tr.lbg == tr.ubg
        bound = np.where(lam_g >= 0, tr.ubg, tr.lbg)
        slack_g = (np.where(lam_g >= 0, tr.ubg - g, g - tr.lbg)
                   + BOUND_RELAX * np.maximum(1.0, np.abs(bound)))
        slack_x = np.where(lam_x >= 0, tr.ubw - w, w - tr.lbw)
        return cls(H=H, J=J,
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
        X, _, seconds = linear_solve(K, b, orders)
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
                                         target=RESIDUAL_TOL)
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


def woodbury(Y: np.ndarray, YU: np.ndarray, U: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """(K + [U; 0] diag(delta) [U; 0]')^-1 b from Y = K^-1 b and YU = K^-1 [U; 0] (its first
    nw rows: only the w block of U is non-zero), by the Woodbury identity; nan where the
    capacitance matrix diag(1/delta) + U' YU is singular."""
    if not len(delta):
        return Y
    capacitance = np.diag(1.0 / delta) + U.T @ YU[:U.shape[0]]
    try:
        return Y - YU @ np.linalg.solve(capacitance, U.T @ Y[:U.shape[0]])
    except np.linalg.LinAlgError:
        return np.full_like(Y, np.nan)


def linear_solve(K: ca.DM, b: np.ndarray, orders: tuple = ("band", "amd"),
                 refinements: int = 4, target: float = None) -> tuple[np.ndarray, float, dict]:
    """(x, relative residual; nan and inf where K is singular, {order: seconds, inf where it
    did not reach RESIDUAL_TOL}) of K x = b for the sparse, symmetric indefinite KKT matrix
    K (:class:`_Lu`: sparse LU with partial pivoting, CSparse, in the first of ``orders``,
    :data:`ORDERS`), with up to ``refinements`` steps of iterative refinement while the
    relative residual is above ``target`` (SOLVE_TOL; each step factorizes again: CasADi's
    Linsol does on every solve); the next order where the residual is not below
    RESIDUAL_TOL. With ``orders`` ``all`` (to time them), every order in turn until one
    reaches the target. Measured (docs/sensitivities.md): CasADi's MUMPS Linsol returns
    wrong solutions from N = 80 on, and in the natural order the LU fills in (2-17 s)."""
    target = SOLVE_TOL if target is None else target
    timing = orders == "all"
    best, seconds = None, {}
    for name in (tuple(ORDERS) if timing else orders):
        began = time.perf_counter()
        attempt = _Lu(K, b, ORDERS[name])
        for _ in range(refinements):
            if not (math.isfinite(attempt.residual) and attempt.residual > target):
                break
            attempt.refine()
        seconds[name] = (time.perf_counter() - began if attempt.residual <= RESIDUAL_TOL
                         else math.inf)
        if best is None or attempt.residual < best.residual:
            best = attempt
        if timing and attempt.residual <= target:
            break
        if not timing and best.residual <= RESIDUAL_TOL:
            break
    return best.x, best.residual, seconds


ORDERS = {"band": lambda sparsity: _remembered("band", sparsity, band_order),
          "amd": lambda sparsity: _remembered(
              "amd", sparsity, lambda sp: np.array(sp.amd(), dtype=int))}
"""Orderings of the LU: the stage-wise band (fastest on the free-speed problems, 3-27 times
faster than minimum degree, which also lost accuracy there) and approximate minimum degree."""
_ORDER_CACHE: dict = {}
"""(order or "triplet", pattern) -> permutation (or the non-zeros' rows and columns): the
derivative and the checks of one solution (and the solutions of one NLP structure) share a
pattern."""


def _triplet(sparsity: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the non-zeros, in CasADi's (column-major) order."""
    return tuple(np.asarray(a, dtype=int) for a in sparsity.get_triplet())


def _remembered(name: str, sparsity: ca.Sparsity, compute):
    """``compute(sparsity)``, kept for the next call with the same pattern (the hash finds the
    entry, the pattern itself is compared)."""
    key = (name, sparsity.size1(), sparsity.nnz(), sparsity.hash())
    kept = _ORDER_CACHE.get(key)
    if kept is None or not kept[0].is_equal(sparsity):
        if len(_ORDER_CACHE) >= 32:
            _ORDER_CACHE.clear()
        kept = _ORDER_CACHE[key] = (sparsity, compute(sparsity))
    return kept[1]


_PREFERRED: dict = {}
"""id(transcription) -> the order that was fastest on its first KKT system."""


def _orders_for(tr) -> tuple | str:
    """The orders to try for a transcription: the first time ``all`` (timed, the fastest that
    met RESIDUAL_TOL remembered), then the remembered one first."""
    first = _PREFERRED.get(id(tr))
    if first is None:
        return "all"
    return (first,) + tuple(n for n in ORDERS if n != first)


SOLVE_TOL = 1e-9
"""Relative residual at which a KKT solve needs no other order or refinement [-]."""


class _Lu:
    """One solve of K x = b and its refinement steps: CSparse LU of K0, K without its dense
    rows and columns (the free horizon T couples every interval; without it the LU of the
    band is 5-10 times cheaper), in the order ``order(K0)``, and the Schur complement
    S = K_dd - C' K0^-1 C of the dense block (C = K[rest, dense]):
    x_d = S^-1 (b_d - C' K0^-1 b_r), x_r = K0^-1 b_r - K0^-1 C x_d."""

    def __init__(self, K: ca.DM, b: np.ndarray, order):
        self.K_times, self.b = Product(K), b
        dense = _dense(self.K_times.rows, K.size1())
        self.rest, self.dense = np.flatnonzero(~dense), np.flatnonzero(dense)
        K0 = K[self.rest.tolist(), self.rest.tolist()] if len(self.dense) else K
        self.perm = order(K0.sparsity())
        self.K0 = K0[self.perm.tolist(), self.perm.tolist()]
        self.solver = ca.Linsol("kkt", "csparse", self.K0.sparsity())
        C = np.asarray(ca.densify(K[self.rest.tolist(), self.dense.tolist()]))
        try:
            both = self._rest_solve(np.column_stack([b[self.rest], C]))
        except RuntimeError:  # CSparse: structurally or numerically singular
            self.x, self.residual = np.full(b.shape, np.nan), math.inf
            return
        c = b.shape[1]
        self.C, self.K0C = C, both[:, c:]
        self.S = np.asarray(ca.densify(K[self.dense.tolist(), self.dense.tolist()])) \
            - C.T @ self.K0C
        try:
            self.x = self._combine(b, both[:, :c])
        except np.linalg.LinAlgError:
            self.x, self.residual = np.full(b.shape, np.nan), math.inf
            return
        self._measure()

    def _rest_solve(self, b_rest: np.ndarray) -> np.ndarray:
        out = np.empty_like(b_rest)
        out[self.perm] = np.asarray(self.solver.solve(self.K0, ca.DM(b_rest[self.perm])))
        return out

    def _combine(self, b: np.ndarray, y: np.ndarray) -> np.ndarray:
        """x from b and y = K0^-1 b_rest, through the Schur complement."""
        x = np.empty_like(b)
        x_d = np.linalg.solve(self.S, b[self.dense] - self.C.T @ y)
        x[self.dense] = x_d
        x[self.rest] = y - self.K0C @ x_d
        return x

    def _measure(self) -> None:
        self.r = self.b - self.K_times(self.x)
        self.residual = float(np.max(np.abs(self.r)) / max(np.max(np.abs(self.b)), 1e-300))

    def refine(self) -> None:
        try:
            self.x = self.x + self._combine(self.r, self._rest_solve(self.r[self.rest]))
        except (RuntimeError, np.linalg.LinAlgError):
            self.residual = math.inf
            return
        self._measure()


class Product:
    """X -> K X for a sparse DM K and a dense numpy X, in numpy: CasADi's own product would
    convert X to and from a DM, which costs more than the product here."""

    def __init__(self, K: ca.DM):
        self.rows, self.cols = _remembered("triplet", K.sparsity(), _triplet)
        self.values, self.n = np.asarray(K.nonzeros()), K.size1()

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return np.column_stack([np.bincount(self.rows, weights=self.values * X[self.cols, c],
                                            minlength=self.n) for c in range(X.shape[1])])


def dense_rows(sparsity: ca.Sparsity) -> np.ndarray:
    """The rows (and, K being symmetric, columns) with more than DENSE times the median count
    of non-zeros."""
    return _dense(np.asarray(sparsity.get_triplet()[0], dtype=int), sparsity.size1())


def _dense(rows: np.ndarray, n: int) -> np.ndarray:
    degree = np.bincount(rows, minlength=n)
    return degree > DENSE * max(np.median(degree), 1.0)


DENSE = 20
"""A row of K with more than this many times the median count of non-zeros is dense (the free
horizon T couples every interval) and is solved by its Schur complement [-]."""


def band_order(sparsity: ca.Sparsity) -> np.ndarray:
    """A permutation of the symmetric pattern ``sparsity`` that makes it banded: reverse
    Cuthill-McKee (breadth first from a node of least degree, neighbours by increasing
    degree), dense rows last. A collocation NLP's KKT matrix is stage-wise, so the band is a
    few stages wide and the LU's fill stays within it."""
    n = sparsity.size1()
    rows, cols = (np.asarray(a, dtype=int) for a in sparsity.get_triplet())
    dense = dense_rows(sparsity)
    keep = ~dense[rows] & ~dense[cols] & (rows != cols)
    rows, cols = rows[keep], cols[keep]
    order = np.argsort(rows, kind="stable")
    rows, cols = rows[order], cols[order]
    first = np.searchsorted(rows, np.arange(n + 1))
    degree = np.bincount(rows, minlength=n)
    seen = dense.copy()
    out = []
    for root in np.argsort(degree, kind="stable"):
        if seen[root]:
            continue
        seen[root] = True
        queue = collections.deque([root])
        while queue:
            node = queue.popleft()
            out.append(node)
            near = cols[first[node]:first[node + 1]]
            near = near[~seen[near]]
            near = near[np.argsort(degree[near], kind="stable")]
            seen[near] = True
            queue.extend(near.tolist())
    return np.array(out[::-1] + np.flatnonzero(dense).tolist(), dtype=int)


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
        Structure.of(solution.problem, solution.model, tr.intervals)))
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


# --- YAML values -> P ------------------------------------------------------------------------
def design_keys(problem: Problem) -> list[tuple[str, float]]:
    """(key path, value) of every numeric value in SECTIONS, table entries as ``key[i]``, and
    the EFFECTIVE values of optional keys left null."""
    data = problem.model_dump()
    out = []

    def walk(node, path):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{path}.{k}")
        elif isinstance(node, list):
            if all(_is_number(v) for v in node):
                out.extend((f"{path}[{i}]", float(v)) for i, v in enumerate(node))
        elif _is_number(node):
            out.append((path, float(node)))
        elif node is None and path in EFFECTIVE:
            out.append((path, float(EFFECTIVE[path](problem))))

    for section in SECTIONS:
        walk(data.get(section), section)
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def with_value(problem: Problem, key: str, value: float) -> Problem:
    """``problem`` with the value at ``key`` (``a.b`` or a table entry ``a.b[i]``) replaced,
    schema checked (``config.override``)."""
    path = key
    if key.endswith("]"):
        path, index = key[:-1].split("[")
        items = list(value_at(problem, path))
        items[int(index)] = value
        value = items
    return override(problem, {path: value}, "<sensitivity>")


def parameter_map(solution: Solution) -> list[tuple[str, float, np.ndarray | None, str | None]]:
    """(key, value, dP/dvalue or None, note) for every design key: the central difference of
    ``Transcription.parameters`` with the scales held (a one-sided one at a schema bound),
    and the mesh held too unless it is the manoeuvre's own (the free-speed manoeuvres put
    nodes on the arc's ends: there the mesh follows the road, as for any new design); None
    where the value changes the NLP's structure (then it is not a parameter of this NLP),
    would move the manoeuvre's mesh away from a refined one, or no step is valid."""
    problem, tr, P = solution.problem, solution.transcription, solution.P
    v = tr.values(P)
    scales = {name: v[name] for name in tr.ocp.scale_names}
    fractions = tr.fractions(P)
    structure = Structure.of(problem, solution.model, tr.intervals)
    mesh = _manoeuvre_mesh(tr, problem)
    # on the manoeuvre's own mesh (nodes on the road's arc ends) the mesh follows the design,
    # as it does for every new design: its fractions are part of P and of the derivative
    follow = mesh is not None and np.allclose(fractions, mesh, rtol=0.0, atol=1e-12)
    out = []
    for key, value in design_keys(problem):
        h = STEP * max(abs(value), 1e-3)
        sides, why = {}, None
        for sign in (1, -1):
            try:
                changed = with_value(problem, key, value + sign * h)
            except ProblemError:
                continue
            if Structure.of(changed, solution.model, tr.intervals) != structure:
                why = "changes the NLP's structure: not a parameter"
            elif mesh is not None and not follow and not np.allclose(
                    _manoeuvre_mesh(tr, changed), mesh, rtol=0.0, atol=1e-12):
                why = ("moves the manoeuvre's mesh (its nodes follow the road), which a "
                       "refined mesh does not: no derivative on this mesh")
            if why:
                break
            sides[sign] = tr.parameters(changed, scales, None if follow else fractions)
        if not why and follow and len(sides) == 2 and np.max(np.abs(
                tr.fractions(sides[1]) - tr.fractions(sides[-1]))) > MESH_JUMP * np.max(mesh):
            why = ("the manoeuvre's mesh jumps here (its interval counts per road piece change "
                   "with this value): T is not differentiable in it")
        if why:
            out.append((key, value, None, why))
        elif len(sides) == 2:
            out.append((key, value, (sides[1] - sides[-1]) / (2 * h), None))
        elif len(sides) == 1:
            sign, Pk = next(iter(sides.items()))
            out.append((key, value, (Pk - P) / (sign * h), None))
        else:
            out.append((key, value, None, "no valid step: the value sits on a schema bound"))
    return out


def _manoeuvre_mesh(tr, problem: Problem) -> np.ndarray | None:
    """The manoeuvre's own mesh fractions for ``problem`` (None if it has none)."""
    manoeuvre = tr.ocp.manoeuvre
    if not hasattr(manoeuvre, "fractions"):
        return None
    return np.asarray(manoeuvre.fractions(problem, tr.intervals), float)


# --- the entry point -------------------------------------------------------------------------
def of(solution: Solution) -> Sensitivities | None:
    """The sensitivities of a successful solution (None without one)."""
    if not (solution.success and solution.has_point):
        return None
    began = time.perf_counter()
    weights = dict(solution.transcription.ocp.manoeuvre.metric_weights(solution.trajectory()))
    ties = weights.pop("ties", ())
    names = [n for n in OUTPUTS if n in weights]
    functionals = {n: weights[n] for n in names}
    d = parameter_derivatives(solution, functionals)
    tr = solution.transcription
    F = tr.kkt_functions
    dL = np.asarray(F["grad_L_P"](solution.w, solution.P, solution.lam_g)).ravel()
    envelope = float(np.max(np.abs(d["barrier"][-1] - dL)) / max(np.max(np.abs(dL)), 1e-300))
    metrics = {"final_time": solution.final_time, **solution.metrics()}
    values = {n: float(metrics[n]) for n in names}
    residual = d["residual"]
    failed = None
    if not (residual["barrier"] <= RESIDUAL_TOL and envelope <= ENVELOPE_TOL):
        failed = (f"the KKT system could not be solved (relative residual "
                  f"{residual['barrier']:.1e}, envelope check {envelope:.1e}): no derivatives")
    checked = max(residual["stiff"], residual["soft"]) <= RESIDUAL_TOL
    entries = {}
    for key, value, dP, note in parameter_map(solution):
        entries[key] = _entry(key, value, None if failed else dP, failed or note, d, names,
                              values, ties, checked)
    checks = {"envelope_residual": envelope,
              "kkt_residual": d["residual"]["barrier"],
              "kkt_residual_check": max(d["residual"]["stiff"], d["residual"]["soft"]),
              "weakly_active": d["point"].weakly_active(),
              "active_rows": "compliant" if d["point"].compliant else "exact",
              "time": time.perf_counter() - began}
    notes = [n for n in (_branch_note(solution), _smoothness_note(tr)) if n]
    if not d["point"].compliant:
        notes.append("the active rows' barrier form could not be solved to the KKT tolerance; "
                     "they are taken as exact equalities")
    return Sensitivities(solution.model, values, entries, checks, "; ".join(notes) or None)


def _entry(key, value, dP, note, d, names, values, ties, checked) -> Derivative:
    unit = unit_of(key.split("[")[0]) or "-"
    if dP is None:
        none = {n: None for n in names}
        return Derivative(key, value, unit, none, dict(none), dict(none), note=note)
    derivs, elast, spread, ranges, notes = {}, {}, {}, {}, []
    for i, name in enumerate(names):
        central = float(d["barrier"][i] @ dP)
        stiff, soft = float(d["stiff"][i] @ dP), float(d["soft"][i] @ dP)
        spread[name] = max(abs(stiff - central), abs(soft - central)) if checked else None
        floor = FLOOR * abs(values[name]) / max(abs(value), 1.0)
        if checked and spread[name] > DEGENERATE_TOL * abs(central) + floor:
            ranges[name] = (min(stiff, soft), max(stiff, soft))
            central = None
        if name in ties:
            central = None
            notes.append(f"{name}: another local extreme is as large to the manoeuvre's tie "
                         "tolerance (one-sided: a small change can make it the extreme)")
        derivs[name] = central
        elast[name] = (central * value / values[name]
                       if central is not None and value != 0 and values[name] != 0 else None)
    if not checked:
        notes.append("degeneracy check not solvable: spread unknown")
    if ranges:
        notes.append("degenerate active set: the derivative depends on whether the weakly "
                     "active constraints hold (range: their |lam|/slack times and over "
                     f"{WEAK_FACTOR:g})")
    return Derivative(key, value, unit, derivs, elast, spread, ranges,
                      "; ".join(notes) or None)


def _smoothness_note(tr) -> str | None:
    """A note when the model's tyre law is not twice differentiable (the KKT system assumes
    it is)."""
    tyre = tr.model.tyre
    if tyre.twice_differentiable:
        return None
    return (f"the {tyre.law_kind} tyre law's curvature jumps at saturation: where tyres cross "
            "it the derivatives are approximate (on the bundled Dugoff problem they match "
            "finite differences to 2e-5 at solver.tol 1e-12, docs/sensitivities.md)")


def _branch_note(solution: Solution) -> str | None:
    """A note naming the other optima of the multistart within BRANCH_GAP of the best."""
    starts = solution.starts or {}
    T = solution.final_time
    close = [(r["start"], r["final_time"]) for r in starts.get("runs", ())
             if r.get("success") and r.get("final_time") is not None
             and 1e-4 < abs(r["final_time"] - T) / T <= BRANCH_GAP]
    if not close:
        return None
    named = ", ".join(f"{name} at {t:.4f} s" for name, t in close)
    return (f"another optimum is within {BRANCH_GAP:.1%} of this one ({named}): a design change "
            "of that order can make it the best; these derivatives hold on this branch")
