"""The mesh (interval lengths as fractions of the horizon) and a collocated solution as
piecewise polynomials of time, which can be sampled anywhere and moved onto another mesh.

The collocation polynomial of interval k runs through the state at its start and at its d
collocation points; the algebraics are known at the collocation points only and the controls
are constant on the interval (``direct_collocation``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..models.layout import Layout
from ..ocp.base import Start
from .collocation import lagrange


def graded(intervals: int, grading: float) -> np.ndarray:
    """Interval lengths as fractions of T [-] for the default mesh: t/T = s - a sin(2 pi s)/(2 pi)
    at s = k/N, so intervals at the entry and the exit are (1 - a)/(1 + a) times those in
    the middle of the turn (a = ``grading``; 0 is uniform). The entry and exit hold the steer
    switches and the fast sideslip/yaw transients, and the exit is open-loop unstable."""
    s = np.linspace(0.0, 1.0, intervals + 1)
    t = s - grading * np.sin(2 * np.pi * s) / (2 * np.pi)
    t[0], t[-1] = 0.0, 1.0
    f = np.diff(t)
    return f / f.sum()


@dataclass(frozen=True)
class Polynomial:
    """A solution of a transcription as piecewise polynomials of time (SI units).

    ``t_mesh`` (N+1,) interval boundaries [s]; ``nodes`` (N, d+1, nx) physical states at each
    interval's start and collocation points; ``z_nodes`` (N, d, nz) algebraics at the
    collocation points; ``u`` (N, nu) controls per interval; ``T`` [s]; ``globals`` the global
    variables by name; the layouts name the columns.
    """

    tau: np.ndarray
    t_mesh: np.ndarray
    nodes: np.ndarray
    z_nodes: np.ndarray
    u: np.ndarray
    T: float
    x: Layout
    u_layout: Layout
    z: Layout
    globals: dict = field(default_factory=dict)

    @classmethod
    def of(cls, tr, w: np.ndarray, P: np.ndarray) -> "Polynomial":
        """The polynomials of solution ``w`` of transcription ``tr`` at parameters ``P``."""
        n = tr.nodes(np.asarray(w, dtype=float), P)
        nodes = np.concatenate([n["X"][:-1, None, :], n["Xc"]], axis=1)
        m = tr.model
        return cls(tr.colloc.tau, tr.node_times(P, n["T"])[0], nodes, n["Z"], n["U"], n["T"],
                   m.x, m.u, m.z, {g: n[g] for g in tr.ocp.globals.names})

    @property
    def intervals(self) -> int:
        return self.u.shape[0]

    def locate(self, t, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """Interval index k and local time tau in [0, 1] of each time t [s]; a time on a mesh
        boundary is the start of the interval after it (``side`` 'right') or the end of the
        one before it ('left')."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.T)
        # within round-off of a boundary is on it (a point at tau = 1 computed as t_k + h_k)
        nudge = 1e-12 * self.T * (1 if side == "right" else -1)
        k = np.clip(np.searchsorted(self.t_mesh, t + nudge, side=side) - 1, 0,
                    self.intervals - 1)
        h = np.diff(self.t_mesh)[k]
        return k, np.clip((t - self.t_mesh[k]) / h, 0.0, 1.0)

    def state(self, t) -> np.ndarray:
        """The states (n, nx) at n times t [s] (layout order)."""
        k, tau = self.locate(t)
        return np.einsum("ij,ijn->in", lagrange(self.tau, tau), self.nodes[k])

    def algebraic(self, t) -> np.ndarray:
        """The algebraics (n, nz) at t [s] from the polynomial through the collocation points
        (a mesh boundary belongs to the interval it ends: a Radau interval's last collocation
        point)."""
        k, tau = self.locate(t, side="left")
        return np.einsum("ij,ijn->in", lagrange(self.tau[1:], tau), self.z_nodes[k])

    def control(self, t) -> np.ndarray:
        """The piecewise-constant controls (n, nu) at t [s]."""
        k, _ = self.locate(t)
        return self.u[k]

    def start(self) -> Start:
        """This solution as a start point for any mesh, N or objective with the same model:
        states and algebraics evaluated at the new nodes, each new interval taking the
        controls at its midpoint; T and the globals kept."""
        return Start(self.T, lambda t: self.x.columns(self.state(t)),
                     lambda t: self.z.columns(self.algebraic(t)),
                     lambda t_mesh: self.u_layout.columns(
                         self.control(0.5 * (t_mesh[:-1] + t_mesh[1:]))),
                     dict(self.globals))
