"""Sparse linear algebra for the KKT systems of ``analysis.kkt``: K x = b for a sparse,
symmetric indefinite K (:func:`linear_solve`: CSparse LU in a band or minimum-degree order,
the dense rows by their Schur complement, iterative refinement), the Woodbury update of such a
solve (:func:`woodbury`) and the product K X in numpy (:class:`Product`). It knows numpy and
CasADi, nothing of problems, transcriptions or solutions."""
from __future__ import annotations

import collections
import math
import time

import casadi as ca
import numpy as np

RESIDUAL_TOL = 1e-6
"""Largest relative residual of a KKT solve that is accepted [-]."""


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
                 refinements: int = 4, target: float = None,
                 unordered: np.ndarray | None = None) -> tuple[np.ndarray, float, dict]:
    """(x, relative residual; nan and inf where K is singular, {order: seconds, inf where it
    did not reach RESIDUAL_TOL}) of K x = b for the sparse, symmetric indefinite KKT matrix
    K (:class:`_Lu`: sparse LU with partial pivoting, CSparse, in the first of ``orders``,
    :data:`ORDERS`), with up to ``refinements`` steps of iterative refinement while the
    relative residual is above ``target`` (SOLVE_TOL; each step factorizes again: CasADi's
    Linsol does on every solve); the next order where the residual is not below
    RESIDUAL_TOL. With ``orders`` ``all`` (to time them), every order in turn until one
    reaches the target. ``unordered``: (k, 2) entries of K the order does not follow (a
    coupling that would widen the band, :func:`ordering_pattern`). Measured
    (docs/sensitivities.md): CasADi's MUMPS Linsol returns wrong solutions from N = 80 on,
    and in the natural order the LU fills in (2-17 s)."""
    target = SOLVE_TOL if target is None else target
    timing = orders == "all"
    best, seconds = None, {}
    for name in (tuple(ORDERS) if timing else orders):
        began = time.perf_counter()
        attempt = _Lu(K, b, ORDERS[name], unordered)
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


SOLVE_TOL = 1e-9
"""Relative residual at which a KKT solve needs no other order or refinement [-]."""


class _Lu:
    """One solve of K x = b and its refinement steps: CSparse LU of K0, K without its dense
    rows and columns (the free horizon T couples every interval; without it the LU of the
    band is 5-10 times cheaper), in the order ``order(K0)``, and the Schur complement
    S = K_dd - C' K0^-1 C of the dense block (C = K[rest, dense]):
    x_d = S^-1 (b_d - C' K0^-1 b_r), x_r = K0^-1 b_r - K0^-1 C x_d."""

    def __init__(self, K: ca.DM, b: np.ndarray, order, unordered=None):
        self.K_times, self.b = Product(K), b
        dense = _dense(self.K_times.rows, K.size1())
        self.rest, self.dense = np.flatnonzero(~dense), np.flatnonzero(dense)
        K0 = K[self.rest.tolist(), self.rest.tolist()] if len(self.dense) else K
        self.perm = order(ordering_pattern(K0.sparsity(), self.rest, unordered))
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


def ordering_pattern(sparsity: ca.Sparsity, kept: np.ndarray,
                     unordered: np.ndarray | None) -> ca.Sparsity:
    """The pattern an order is worked out on: ``sparsity`` (K's rows and columns ``kept``)
    without the entries ``unordered`` (pairs of K's indices, both ways). A control's
    coupling to the next interval's (the free-speed objective's control jumps) is one step
    per interval where the rows take two: followed, it pulls the band order's levels out of
    step with the stages and doubles the band (the four-wheel hairpin at N = 40: 277 against
    141); left out, its entries fall inside the band of the rest."""
    if unordered is None or not len(unordered):
        return sparsity
    where = np.full(int(max(kept.max(), np.max(unordered))) + 1, -1)
    where[kept] = np.arange(kept.size)
    pairs = where[np.asarray(unordered, dtype=int)]
    pairs = pairs[(pairs >= 0).all(axis=1)]
    n = sparsity.size1()
    drop = np.concatenate([pairs[:, 0] * n + pairs[:, 1], pairs[:, 1] * n + pairs[:, 0]])
    rows, cols = (np.asarray(a, dtype=int) for a in sparsity.get_triplet())
    keep = ~np.isin(cols * n + rows, drop)
    return ca.Sparsity.triplet(n, n, rows[keep].tolist(), cols[keep].tolist())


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
