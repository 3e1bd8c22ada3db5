"""A solved primal-dual point moved onto another mesh, as a warm start for a re-mesh.

The primal point is the solution polynomial sampled on the new mesh
(:meth:`Polynomial.start`). The multipliers are moved by what they approximate (the costate
estimates of Radau collocation, Garg et al. 2010): a collocation equation's multiplier is
the costate times the point's quadrature weight w_j; a multiplier of a row or a bound that
holds at a collocation point (algebraic equations, path limits, bounds on the states,
controls and algebraics there) is a density times the quadrature weight h_k w_j of its point
(h_k for a control, held over its interval); a continuity or mesh-node multiplier is a value
at its node. Each density is interpolated linearly in time onto the new points and turned
back into multipliers with the new weights. IPOPT then starts near the new mesh's KKT point
(its ``warm`` option set) instead of far from it.
"""
from __future__ import annotations

import numpy as np

from .collocation import lagrange
from .mesh import Polynomial


def quadrature_weights(tau: np.ndarray) -> np.ndarray:
    """Weights w_j of the interpolatory quadrature on [0, 1] through the collocation points
    ``tau[1:]`` (the Radau or Gauss weights), (d,)."""
    nodes = np.asarray(tau, float)[1:]
    x, wx = np.polynomial.legendre.leggauss(nodes.size + 1)
    return 0.5 * wx @ lagrange(nodes, 0.5 * (x + 1.0))


def _interp(t_new: np.ndarray, t_old: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Columns of ``values`` (len(t_old), m), piecewise linear in t, at ``t_new``."""
    order = np.argsort(t_old, kind="stable")
    t_old, values = t_old[order], values[order]
    return np.column_stack([np.interp(t_new, t_old, values[:, i])
                            for i in range(values.shape[1])]) if values.shape[1] else \
        np.zeros((t_new.size, 0))


def move(tr_from, solution: dict, tr_to, P_to: np.ndarray) -> dict:
    """``solution`` ({w, lam_x, lam_g, P} of ``tr_from``) on the mesh of ``P_to`` (a parameter
    vector of ``tr_to``, the same model and manoeuvre): {w, lam_x, lam_g, P}, P being ``P_to``
    in the solution's variable scales (its multipliers are in those units)."""
    w, lam_x, lam_g = (np.asarray(solution[k], float) for k in ("w", "lam_x", "lam_g"))
    P = np.array(P_to, dtype=float)
    scales = tr_from.values(solution["P"])
    for name in tr_to.ocp.scale_names:  # by name: the two P layouts differ in the mesh
        P[tr_to.P.slice(name)] = scales[name]
    poly = Polynomial.of(tr_from, w, solution["P"])
    w_new = tr_to.start_point(P, poly.start())

    old = _Grid(tr_from, solution["P"], poly.T)
    new = _Grid(tr_to, P, poly.T)
    weights = quadrature_weights(tr_from.colloc.tau)

    # bounds on w
    ix_old, ix_new = tr_from.index, tr_to.index
    lx = np.zeros(tr_to.lbw.size)
    for name in set(ix_old) - {"X", "Xc", "U", "Z"}:  # the horizon and the globals
        lx[ix_new[name]] = lam_x[ix_old[name]]
    lx[ix_new["X"]] = new.at_nodes(old.nodes(lam_x[ix_old["X"]]))
    for block in ("Xc", "Z"):
        lx[ix_new[block]] = new.from_density(old.density(lam_x[ix_old[block]], weights),
                                             weights)
    lx[ix_new["U"]] = new.controls(old.control_density(lam_x[ix_old["U"]]))

    # rows of g
    lg = np.zeros(tr_to.lbg.size)
    nc = tr_from.collocated
    (points_old, continuity_old), (points_new, continuity_new) = \
        tr_from.interval_rows(), tr_to.interval_rows()
    colloc, points = lam_g[points_old[..., :nc]], lam_g[points_old[..., nc:]]
    lg[points_new[..., :nc]] = new.from_value(old.value(colloc, weights), weights)
    lg[points_new[..., nc:]] = new.from_density(old.density(points, weights), weights)
    lg[continuity_new] = _interp(new.t_mesh[1:], old.t_mesh[1:], lam_g[continuity_old])
    counts = tr_from.row_counts
    fixed = counts["terminal"] + counts["initial"]
    lg[new.interval_end:new.interval_end + fixed] = \
        lam_g[old.interval_end:old.interval_end + fixed]
    if counts["node"]:
        nodes = lam_g[old.interval_end + fixed:].reshape(old.N + 1, counts["node"])
        lg[new.interval_end + fixed:] = new.at_nodes(old.nodes(nodes)).ravel()
    return {"w": w_new, "lam_x": lx, "lam_g": lg, "P": P}


class _Grid:
    """The times of one transcription's nodes, collocation points and intervals."""

    def __init__(self, tr, P: np.ndarray, T: float):
        self.N, self.d = tr.intervals, tr.method.degree
        self.t_mesh, self.t_colloc = tr.node_times(P, T)
        self.h = np.diff(self.t_mesh)
        self.interval_end = self.N * tr.row_counts["interval"]

    # from this (old) grid: values per time
    def value(self, lam: np.ndarray, weights: np.ndarray) -> tuple:
        """(times, values) of point multipliers that are a value times w_j."""
        lam = lam.reshape(self.N, self.d, -1)
        return self.t_colloc.ravel(), (lam / weights[None, :, None]).reshape(self.N * self.d, -1)

    def density(self, lam: np.ndarray, weights: np.ndarray) -> tuple:
        """(times, densities) of point multipliers that are a density times h_k w_j."""
        lam = lam.reshape(self.N, self.d, -1)
        scale = self.h[:, None, None] * weights[None, :, None]
        return self.t_colloc.ravel(), (lam / scale).reshape(self.N * self.d, -1)

    def control_density(self, lam: np.ndarray) -> tuple:
        lam = lam.reshape(self.N, -1)
        return 0.5 * (self.t_mesh[:-1] + self.t_mesh[1:]), lam / self.h[:, None]

    def nodes(self, lam: np.ndarray) -> tuple:
        return self.t_mesh, lam.reshape(self.N + 1, -1)

    # onto this (new) grid
    def from_value(self, data: tuple, weights: np.ndarray) -> np.ndarray:
        values = _interp(self.t_colloc.ravel(), *data).reshape(self.N, self.d, -1)
        return values * weights[None, :, None]

    def from_density(self, data: tuple, weights: np.ndarray) -> np.ndarray:
        values = _interp(self.t_colloc.ravel(), *data).reshape(self.N, self.d, -1)
        return values * (self.h[:, None, None] * weights[None, :, None])

    def controls(self, data: tuple) -> np.ndarray:
        mid = 0.5 * (self.t_mesh[:-1] + self.t_mesh[1:])
        return _interp(mid, *data) * self.h[:, None]

    def at_nodes(self, data: tuple) -> np.ndarray:
        return _interp(self.t_mesh, *data)
