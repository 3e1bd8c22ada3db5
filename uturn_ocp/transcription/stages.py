"""The NLP of a transcription in stage order, for a solver that factorises stage by stage
(fatrop's Riccati recursion): :func:`stage_layout` -> :class:`Stages`.

Stage k (k = 0..N) has a state: the states X_k at mesh node k, then the scaled horizon (a
free one) and the globals, repeated in every stage (a variable shared by all intervals would
couple all stages; the copies are tied by ``copy_{k+1} = copy_k``), and, where the objective
weighs the control jumps between intervals (``Ocp.jump_weight``), at 0 < k < N a copy of
interval k - 1's control (tied by ``copy_k = U_{k-1}``), so that the jump into interval k is
local to stage k. Stage k < N has controls:
interval k's collocation states, control and algebraics. Its rows are the dynamics first,
interval k's continuity (whose coefficient of X_{k+1} is the identity) and the copies' ties,
then its other rows: interval k's collocation, algebraic and path rows, the node rows at
node k and, at k = 0, the initial rows; stage N has the terminal and the last node's rows.

The equations are the transcription's own: the interval rows from its one interval Function
on the stage's variables, every other row and the Mayer term from its NLP with the shared
variables replaced by the stage's copies. ``where``, ``rows`` and :meth:`Stages.point` /
:meth:`Stages.multipliers` map a stage-ordered primal-dual point to the transcription's w,
lam_x and lam_g and back, so a stage-wise solve comes back as any other.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .direct_collocation import control_jumps
from .transcription import Transcription

COPY = -1
"""``Stages.rows`` of a row that ties two copies of a shared variable (no row of g)."""


@dataclass(eq=False)
class Stages:
    """A transcription's NLP in stage order: ``nlp`` (x: the stage-ordered vector v, p: the
    transcription's P), its bounds, the stage sizes and which rows are equalities."""

    nlp: dict = field(repr=False)
    lbx: np.ndarray = field(repr=False)
    ubx: np.ndarray = field(repr=False)
    lbg: np.ndarray = field(repr=False)
    ubg: np.ndarray = field(repr=False)
    nx: list
    """Per stage (N + 1): the size of its state (X_k, the shared copies and a previous
    control's copy)."""
    nu: list
    """Per stage: the size of its controls (0 in the last)."""
    ng: list
    """Per stage: its rows other than the dynamics."""
    where: np.ndarray = field(repr=False)
    """The index in w of every entry of v (each copy of a shared variable at its index)."""
    rows: np.ndarray = field(repr=False)
    """The row of g of every row of the stage NLP (:data:`COPY` for a copies' tie)."""
    n_w: int = 0
    n_g: int = 0

    @property
    def N(self) -> int:
        return len(self.nu) - 1

    @property
    def equality(self) -> np.ndarray:
        return self.lbg == self.ubg

    def bounds(self, lbw, ubw, lbg, ubg) -> dict:
        """Bounds of the transcription's w and g as the stage NLP's lbx, ubx, lbg, ubg (a
        copies' tie is an equality, 0)."""
        return _bounds(self.where, self.rows, lbw, ubw, lbg, ubg)

    def stage_point(self, w: np.ndarray) -> np.ndarray:
        """The stage-ordered vector v of the transcription's ``w``."""
        return np.asarray(w, float).ravel()[self.where]

    def point(self, v: np.ndarray) -> np.ndarray:
        """The transcription's w of a stage-ordered ``v``: a copied variable from its first
        occurrence (a shared one from stage 0, a control from its own stage)."""
        _, first = np.unique(self.where, return_index=True)  # one per index of w, in order
        return np.asarray(v, float).ravel()[first]

    def multipliers(self, lam_v: np.ndarray, lam_rows: np.ndarray) -> tuple[np.ndarray,
                                                                             np.ndarray]:
        """(lam_x, lam_g) of the transcription from the stage NLP's multipliers: a shared
        variable's bound multiplier is the sum over its copies (the ties' multipliers drop
        out: their rows vanish on every point with equal copies), a row's is its own."""
        lam_x = np.bincount(self.where, weights=np.asarray(lam_v, float).ravel(),
                            minlength=self.n_w)
        lam_g = np.zeros(self.n_g)
        own = self.rows != COPY
        lam_g[self.rows[own]] = np.asarray(lam_rows, float).ravel()[own]
        return lam_x, lam_g


def _bounds(where, rows, lbw, ubw, lbg, ubg) -> dict:
    own = rows != COPY
    out = {"lbx": np.asarray(lbw, float)[where], "ubx": np.asarray(ubw, float)[where]}
    for key, value in (("lbg", lbg), ("ubg", ubg)):
        out[key] = np.zeros(rows.size)
        out[key][own] = np.asarray(value, float)[rows[own]]
    return out


def shared_indices(tr: Transcription) -> np.ndarray:
    """Where in w the variables every interval shares sit: the scaled horizon (a free one),
    then the globals."""
    idx, ocp = tr.index, tr.ocp
    blocks = ([idx["T"]] if ocp.horizon.free else []) + [idx[g] for g in ocp.globals.names]
    return np.concatenate(blocks).astype(int) if blocks else np.zeros(0, int)


def _row_blocks(tr: Transcription) -> tuple[np.ndarray, list, np.ndarray]:
    """The rows of g outside the intervals: (terminal, node rows per node (N + 1), initial),
    as laid out by ``direct_collocation`` (``Transcription.row_counts``)."""
    c, N = tr.row_counts, tr.intervals
    base = N * c["interval"]
    terminal = base + np.arange(c["terminal"])
    initial = base + c["terminal"] + np.arange(c["initial"])
    first = base + c["terminal"] + c["initial"]
    nodes = [first + k * c["node"] + np.arange(c["node"]) for k in range(N + 1)]
    return terminal, nodes, initial


def _local(expr: ca.SX, w: ca.SX, allowed: np.ndarray, values: ca.SX, what: str) -> ca.SX:
    """``expr`` (in w) with the entries ``allowed`` of w replaced by ``values``; a ValueError
    if it depends on any other entry (a row that is not local to its node)."""
    if expr.numel() == 0:
        return ca.SX(0, 1)
    used = np.unique(np.asarray(ca.jacobian_sparsity(expr, w).get_triplet()[1], int))
    stray = np.setdiff1d(used, allowed)
    if stray.size:
        raise ValueError(f"the {what} depend on w entries {stray[:5].tolist()} outside their "
                         "stage: no stage-wise layout")
    return ca.substitute(expr, w[allowed.tolist()], values) if allowed.size else expr


def stage_layout(tr: Transcription) -> Stages:
    """``tr``'s NLP in stage order (the module docstring)."""
    idx, ocp, N = tr.index, tr.ocp, tr.intervals
    nx, nk = tr.model.x.size, tr.row_counts["interval"]
    w, P, g = tr.nlp["x"], tr.nlp["p"], tr.nlp["g"]
    shared = shared_indices(tr)
    n_T = 1 if ocp.horizon.free else 0
    data = tr.interval_data(P)
    terminal, nodes, initial = _row_blocks(tr)
    continuity = np.arange(nk - nx, nk)
    others = np.arange(nk - nx)

    jumps = bool(ocp.jump_weight) and N > 1
    n_u = tr.model.u.size
    v, where = [], []

    def variable(name: str, at: np.ndarray) -> ca.SX:
        at = np.asarray(at, int).ravel()
        v.append(ca.SX.sym(name, at.size))
        where.append(at)
        return v[-1]

    X, S, C, before = [], [], [], {}
    for k in range(N + 1):
        X.append(variable(f"X{k}", idx["X"][k]))
        S.append(variable(f"S{k}", shared))
        if jumps and 0 < k < N:
            before[k] = variable(f"Ub{k}", idx["U"][k - 1])  # interval k - 1's control
        if k < N:
            C.append((variable(f"Xc{k}", idx["Xc"][k]), variable(f"U{k}", idx["U"][k]),
                      variable(f"Z{k}", idx["Z"][k])))

    expr, rows, ng = [], [], []

    def add(e: ca.SX, at: np.ndarray) -> int:
        expr.append(e)
        rows.append(np.asarray(at, int))
        return int(np.size(at))

    def at_node(k: int, block: np.ndarray, what: str) -> int:
        allowed = np.concatenate([idx["X"][k], shared]).astype(int)
        return add(_local(g[block.tolist()], w, allowed, ca.vertcat(X[k], S[k]), what), block)

    effort = jump = 0
    for k in range(N):
        Xc, U, Z = C[k]
        g_k, e_k = tr.interval(X[k], X[k + 1], Xc, U, Z, S[k][:n_T], S[k][n_T:], data[:, k], P)
        effort += e_k
        add(g_k[continuity.tolist()], k * nk + continuity)            # the dynamics
        add(S[k + 1] - S[k], np.full(shared.size, COPY))               # and the copies' ties
        if k + 1 in before:
            add(before[k + 1] - U, np.full(n_u, COPY))
        if k in before:
            jump += control_jumps(before[k], U)
        n = add(g_k[others.tolist()], k * nk + others)
        n += at_node(k, nodes[k], f"node rows at node {k}")
        if k == 0:
            n += at_node(0, initial, "initial rows")
        ng.append(n)
    ng.append(at_node(N, terminal, "terminal rows") + at_node(N, nodes[N], f"node rows at node {N}"))
    mayer = _local(tr.mayer, w, shared, S[N], "objective")
    f = mayer + ocp.control_weight * effort if ocp.control_weight else mayer
    f = f + ocp.jump_weight * jump if jumps else f
    where_, rows_ = np.concatenate(where).astype(int), np.concatenate(rows).astype(int)
    return Stages(nlp={"x": ca.vertcat(*v), "p": P, "f": f, "g": ca.vertcat(*expr)},
                  **_bounds(where_, rows_, tr.lbw, tr.ubw, tr.lbg, tr.ubg),
                  nx=[nx + shared.size + (n_u if k in before else 0) for k in range(N + 1)],
                  nu=[int(sum(c.numel() for c in C[k])) for k in range(N)] + [0], ng=ng,
                  where=where_, rows=rows_, n_w=w.numel(), n_g=g.numel())
