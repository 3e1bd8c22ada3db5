"""The transcribed NLP of one OCP (:class:`Transcription`, built by
``DirectCollocation.transcribe``): the NLP and its bounds, the layouts of its parameter vector
P and decision vector w, P packed from a problem, a start point, a solution read back by name,
and the derivatives at a point that the sensitivities need."""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..config.schema import Problem
from ..models.layout import Layout
from ..ocp.base import Ocp, Start
from . import quadrature, road_data
from .collocation import Collocation
from .kkt_functions import KktFunctions
from .mesh import graded


@dataclass(eq=False)
class Transcription:
    """The NLP of one OCP (``nlp`` with ``x`` = w, ``p`` = P), its bounds and its layouts."""

    ocp: Ocp
    method: "DirectCollocation"  # direct_collocation.py, not imported: it imports this module
    colloc: Collocation
    P: Layout
    index: dict = field(repr=False)
    nlp: dict = field(repr=False)
    lbw: np.ndarray = field(repr=False)
    ubw: np.ndarray = field(repr=False)
    lbg: np.ndarray = field(repr=False)
    ubg: np.ndarray = field(repr=False)
    interval: ca.Function | None = field(default=None, repr=False)
    """The one collocation interval the NLP maps over its N intervals
    (:func:`.interval.interval_function`)."""
    mayer: ca.SX | None = field(default=None, repr=False)
    """The objective without the control regularisations (the NLP's ``f`` less the weighted
    interval efforts and control jumps), for derivatives assembled interval by interval
    (``derivatives``)."""
    row_counts: dict = field(default_factory=dict, repr=False)
    """How the rows of g are laid out: ``interval`` rows per interval (N such blocks first),
    then ``terminal``, ``initial`` and ``node`` rows per mesh node (N + 1 such blocks)."""
    jumps: ca.SX | None = field(default=None, repr=False)
    """The sum of the squared jumps of the scaled controls between neighbouring intervals
    (``direct_collocation.control_jumps``), in the NLP's f with ``ocp.jump_weight``."""
    quadrature: ca.Function | None = field(default=None, repr=False)
    """The quadrature states at the collocation points of one interval, whose entries of w are
    placeholders (:func:`.interval.interval_function`); None without quadrature states."""
    quadrature_states: tuple = ()
    """Indices of the states integrated by quadrature (``Interval.quadrature_states``)."""

    @property
    def model(self):
        return self.ocp.model

    @property
    def intervals(self) -> int:
        return self.method.intervals

    @property
    def collocated(self) -> int:
        """How many states have collocation equations (all but the quadrature states)."""
        return self.model.x.size - len(self.quadrature_states)

    def jump_pairs(self) -> np.ndarray | None:
        """(k, 2) indices in w of each control and the next interval's, whose jumps the
        objective weighs (``jumps``); None where it does not (``ocp.jump_weight`` 0)."""
        if not self.ocp.jump_weight:
            return None
        U = self.index["U"]
        return np.column_stack([U[:-1].ravel(), U[1:].ravel()])

    # --- the parameter vector ---------------------------------------------------------------
    def parameters(self, problem: Problem, scales: dict,
                   fractions: np.ndarray | None = None) -> np.ndarray:
        """The NLP parameter vector P of ``problem``: every model and manoeuvre parameter from
        its YAML source, the variable scales (``scales``: scale_<name> -> value; extra names
        are ignored) and the mesh ``fractions`` (N positive values summing to 1; None: the
        problem's default mesh: the manoeuvre's ``fractions(problem, N)`` if it has one, else
        :func:`mesh.graded` by ``transcription.grading``)."""
        values = {e.name: e.value(problem) for e in self.model.p if e.road is None}
        values.update({e.name: e.value(problem) for e in self.ocp.parameters if e.road is None})
        values.update(self.ocp.complete_scales(scales))
        if fractions is None and hasattr(self.ocp.manoeuvre, "fractions"):
            fractions = self.ocp.manoeuvre.fractions(problem, self.intervals)
        values["mesh_fractions"] = self._checked_fractions(fractions,
                                                            problem.transcription.grading)
        length = None if self.ocp.horizon.free else values[self.ocp.horizon.length]
        values.update(road_data.values(self.ocp, problem, length, values["mesh_fractions"],
                                       self.colloc.tau[1:]))
        return self.P.pack(values)

    def _checked_fractions(self, fractions, grading: float) -> np.ndarray:
        N = self.intervals
        if fractions is None:
            return graded(N, grading)
        f = np.asarray(fractions, dtype=float).ravel()
        if f.size != N or not np.all(np.isfinite(f)) or np.any(f <= 0) \
                or abs(f.sum() - 1.0) > 1e-9:
            raise ValueError(f"mesh fractions must be {N} positive numbers summing to 1, "
                             f"got {f.size} summing to {f.sum():.12g}")
        return f

    def values(self, P: np.ndarray) -> dict:
        """P by name (``mesh_fractions`` as an array)."""
        return self.P.unpack(P)

    def model_parameters(self, P: np.ndarray) -> np.ndarray:
        """The model's parameter vector p out of P, for a model that reads no road data
        (else :meth:`point_parameters`, the data differing from point to point)."""
        if road_data.entries(self.ocp):
            raise ValueError("the model reads road data: its parameters differ from point to "
                             "point (Transcription.point_parameters)")
        v = self.values(P)
        return self.model.p.pack({e.name: v[e.name] for e in self.model.p})

    def point_parameters(self, P: np.ndarray, k, tau) -> np.ndarray:
        """The model's parameter vectors at local times ``tau`` (n,) of intervals ``k`` (n,),
        (n, n_p): P's values, and the road data on the interval's polynomial through its
        collocation points (``road_data``)."""
        v = self.values(P)
        k, tau = np.broadcast_arrays(np.asarray(k, int), np.asarray(tau, float))
        road = road_data.sampled(self.ocp, v, self.method.degree, self.colloc.tau[1:],
                                 k.ravel(), tau.ravel())
        n = k.size
        columns = {e.name: road[e.name] if e.road is not None else v[e.name]
                   for e in self.model.p}
        return np.column_stack([np.broadcast_to(np.asarray(columns[e.name], float).T,
                                                (n, e.size)) if e.size > 1
                                else np.broadcast_to(columns[e.name], (n,))[:, None]
                                for e in self.model.p])

    def interval_data(self, P):
        """What each interval is given besides its variables, one column per interval (a
        CasADi matrix, SX or MX like ``P``): its length as a fraction of the horizon, then the
        road data at its collocation points (``road_data``)."""
        q = self.P.split(P)
        return ca.vertcat(q["mesh_fractions"].T,
                          *road_data.per_interval(q, self.ocp, self.method.degree,
                                                  self.intervals))

    def fractions(self, P: np.ndarray) -> np.ndarray:
        """Interval lengths as fractions of the horizon [-], (N,)."""
        return np.asarray(P, float)[self.P.slice("mesh_fractions")]

    # --- the bounds of g ----------------------------------------------------------------------
    def interval_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the interval rows sit in g, the N blocks that come first: (per collocation
        point (N, d, m), continuity (N, nx)) row indices (``interval.interval_function``'s
        rows: per point the collocation equations (:attr:`collocated`), the algebraic
        equations, h and the manoeuvre's path rows; continuity last)."""
        N, nx = self.intervals, self.model.x.size
        rows = np.arange(N * self.row_counts["interval"]).reshape(N, -1)
        return rows[:, :-nx].reshape(N, self.method.degree, -1), rows[:, -nx:]

    def limit_rows(self) -> np.ndarray:
        """Where the model's path limits ``h`` sit in g: (N, d, nh) row indices, interval after
        interval, collocation point after point (:meth:`interval_rows`)."""
        m = self.model
        first = self.collocated + m.z.size
        return self.interval_rows()[0][..., first:first + m.h_bounds[0].size]

    def bounds(self, backoff: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg): the NLP's bounds with the path limits of each interval k tightened by
        ``backoff[k]`` [-] (N,), in units of each limit (its scale), at every collocation point
        of the interval: a finite upper bound lowered and a finite lower bound raised by it,
        a relaxation's bound left as it is (``PathLimit.relaxation``). None or zeros: the
        NLP's own bounds (the mesh placement's hold, ``solve.refinement``)."""
        if backoff is None:
            return self.lbg, self.ubg
        b = np.asarray(backoff, float)
        if b.shape != (self.intervals,) or not np.all(np.isfinite(b)) or np.any(b < 0):
            raise ValueError(f"backoff must be {self.intervals} finite numbers >= 0")
        if not np.any(b):
            return self.lbg, self.ubg
        held = np.concatenate([np.full(lim.size, not lim.relaxation)
                               for lim in self.model.path_limits] or [np.zeros(0, bool)])
        rows = self.limit_rows()
        amount = np.broadcast_to(b[:, None, None] * held, rows.shape).ravel()
        rows = rows.ravel()
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        ubg[rows] = np.where(np.isfinite(ubg[rows]), ubg[rows] - amount, ubg[rows])
        lbg[rows] = np.where(np.isfinite(lbg[rows]), lbg[rows] + amount, lbg[rows])
        if np.any(lbg[rows] > ubg[rows]):
            raise ValueError("backoff closes a path limit (its lower bound above its upper)")
        return lbg, ubg

    def with_scales(self, P: np.ndarray, scaled_in: np.ndarray) -> np.ndarray:
        """``P`` with the variable scales of ``scaled_in`` (for a warm start from it); the
        mesh and the design stay P's own."""
        out = np.array(P, dtype=float)
        for name in self.ocp.scale_names:
            out[self.P.slice(name)] = np.asarray(scaled_in, float)[self.P.slice(name)]
        return out

    def rescaled(self, w: np.ndarray, P_from: np.ndarray, P_to: np.ndarray) -> np.ndarray:
        """The same physical point ``w`` (scaled by the scales of ``P_from``) in the scales of
        ``P_to``: so that two solutions solved in different scales (a warm start keeps its
        neighbour's) can be compared on one objective."""
        out = np.array(w, dtype=float)
        for blocks, s_from, s_to in zip((("X", "Xc"), ("U",), ("Z",)),
                                        self.scale_values(P_from), self.scale_values(P_to)):
            for block in blocks:
                out[self.index[block]] = out[self.index[block]] * s_from / s_to
        v_from, v_to = self.values(P_from), self.values(P_to)
        names = (["T"] if self.ocp.horizon.free else []) + list(self.ocp.globals.names)
        for name in names:
            key = f"scale_{name}"
            out[self.index[name]] = out[self.index[name]] * v_from[key] / v_to[key]
        return out

    def scale_values(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric scales of the states, controls and algebraics (each in layout order)."""
        v = self.values(P)
        m = self.model
        return tuple(np.array([v[n] for n in self.ocp.scaled_by(lay)]) for lay in (m.x, m.u, m.z))

    def horizon(self, P: np.ndarray, w: np.ndarray | None = None) -> float:
        """The horizon length T of solution ``w`` (a fixed horizon: its parameter)."""
        h = self.ocp.horizon
        if not h.free:
            return self.values(P)[h.length]
        return float(np.asarray(w, float)[self.index["T"]][0]) * self.values(P)["scale_T"]

    def node_times(self, P: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
        """Interval boundaries t_mesh (N+1,) and collocation times (N, d) for horizon ``T``."""
        f = self.fractions(P)
        t_mesh = T * np.r_[0.0, np.cumsum(f)]
        t_mesh[-1] = T
        t_colloc = t_mesh[:-1, None] + T * f[:, None] * self.colloc.tau[None, 1:]
        return t_mesh, t_colloc

    # --- start points -----------------------------------------------------------------------
    def start_point(self, P: np.ndarray, start: Start) -> np.ndarray:
        """The scaled decision vector of a physical :class:`Start` on the mesh of P, clipped to
        the bounds; a variable the start does not give takes its declared ``start`` value
        (``Layout.complete``)."""
        idx, m = self.index, self.model
        N, d = self.intervals, self.method.degree
        sx, su, sz = self.scale_values(P)
        v = self.values(P)
        w0 = np.zeros(self.nlp["x"].numel())
        if self.ocp.horizon.free:
            w0[idx["T"]] = start.T / v["scale_T"]
        for g in self.ocp.globals.names:
            value = start.globals.get(g)
            w0[idx[g]] = 1.0 if value is None else value / v[f"scale_{g}"]
        t_mesh, t_colloc = self.node_times(P, start.T)
        t = t_colloc.ravel()
        w0[idx["X"]] = m.x.rows(m.x.complete(start.states(t_mesh), N + 1)) / sx
        w0[idx["Xc"]] = (m.x.rows(m.x.complete(start.states(t), t.size)) / sx).reshape(N, d, -1)
        w0[idx["Z"]] = (m.z.rows(m.z.complete(start.algebraics(t), t.size)) / sz
                        ).reshape(N, d, -1)
        w0[idx["U"]] = m.u.rows(m.u.complete(start.controls(t_mesh), N)) / su
        return np.clip(w0, self.lbw, self.ubw)

    # --- reading a solution -----------------------------------------------------------------
    def nodes(self, w: np.ndarray, P: np.ndarray) -> dict:
        """The physical decision variables in their layout: X (N+1, nx) interval boundaries,
        Xc (N, d, nx) collocation states, U (N, nu) controls, Z (N, d, nz) algebraics, T and
        each global variable by name [SI]."""
        idx = self.index
        w = np.asarray(w, dtype=float)
        sx, su, sz = self.scale_values(P)
        v = self.values(P)
        out = {"X": w[idx["X"]] * sx, "Xc": w[idx["Xc"]] * sx, "U": w[idx["U"]] * su,
               "Z": w[idx["Z"]] * sz, "T": self.horizon(P, w)}
        if self.quadrature_states:  # the placeholders' values
            quad = list(self.quadrature_states)
            out["Xc"][..., quad] = quadrature.points(self, w, P) * sx[quad]
        for g in self.ocp.globals.names:
            out[g] = float(w[idx[g]][0]) * v[f"scale_{g}"]
        return out

    def unpack(self, w: np.ndarray, P: np.ndarray) -> dict:
        """Samples in time order: the interval starts and collocation points (and the interval
        ends for Legendre). Returns t [s], X (n, nx), U (n, nu), Z (n, nz) (nan where z is not
        a decision variable), ``is_colloc`` per sample, T, the mesh boundaries t_mesh (N+1,)
        and the controls held on each interval U_mesh (N, nu), the interval and local time of
        each sample (``interval``, ``tau``), and the globals."""
        n = self.nodes(w, P)
        N, d = self.intervals, self.method.degree
        t_mesh, t_colloc = self.node_times(P, n["T"])
        nz = self.model.z.size
        nan = np.full(nz, np.nan)
        t, X, U, Z, is_colloc = [0.0], [n["X"][0]], [n["U"][0]], [nan], [False]
        where = [(0, 0.0)]
        for k in range(N):
            for j in range(d):
                t.append(t_colloc[k, j])
                X.append(n["Xc"][k, j])
                U.append(n["U"][k])
                Z.append(n["Z"][k, j])
                is_colloc.append(True)
                where.append((k, self.colloc.tau[j + 1]))
            if self.colloc.tau[-1] < 1.0:
                t.append(t_mesh[k + 1])
                X.append(n["X"][k + 1])
                U.append(n["U"][min(k + 1, N - 1)])
                Z.append(nan)
                is_colloc.append(False)
                where.append((k, 1.0))
        out = {"t": np.array(t), "X": np.array(X), "U": np.array(U), "Z": np.array(Z),
               "is_colloc": np.array(is_colloc), "T": n["T"], "t_mesh": t_mesh,
               "U_mesh": n["U"], "interval": np.array([k for k, _ in where]),
               "tau": np.array([tau for _, tau in where])}
        out.update({g: n[g] for g in self.ocp.globals.names})
        return out

    def sample(self, w: np.ndarray, P: np.ndarray) -> dict:
        """The trajectory as named columns at every sample of :meth:`unpack`: the independent
        variable (``Horizon.variable``: ``t``, or ``s`` which is then also a state), every
        state, control, algebraic and model output [SI]. Where z is not a decision variable
        (t = 0, Legendre interval ends) the algebraic loop is closed by Newton's method."""
        m = self.model
        raw = self.unpack(w, P)
        p = self.point_parameters(P, raw["interval"], raw["tau"])
        X, U, Z = raw["X"], raw["U"], raw["Z"].copy()
        for i in np.flatnonzero(~raw["is_colloc"]):
            after = Z[i + 1] if i + 1 < len(Z) and np.all(np.isfinite(Z[i + 1])) \
                else np.zeros(m.z.size)
            Z[i] = m.solve_algebraic(after, X[i], U[i], p[i])
        out = m.evaluate(X, U, Z, p)
        return {self.ocp.horizon.variable: raw["t"], **m.x.columns(X), **m.u.columns(U),
                **m.z.columns(Z), **m.y.columns(out["y"])}

    def control_mesh(self, w: np.ndarray, P: np.ndarray) -> dict:
        """The mesh boundaries ``t`` (N+1,) [s] and each control held on every interval, (N,)
        by name: the control exactly as the transcription defines it."""
        raw = self.unpack(w, P)
        return {self.ocp.horizon.variable: raw["t_mesh"], **self.model.u.columns(raw["U_mesh"])}

    def objective(self, w: np.ndarray, P: np.ndarray) -> float:
        """The NLP objective at ``w`` (the Mayer term plus the control regularisation)."""
        return float(self._objective(w, P))

    # --- derivatives at a point (analysis.sensitivity) ---------------------------------------
    def sample_index(self) -> np.ndarray:
        """Where each sample of :meth:`unpack` (rows) of each state (columns) sits in w,
        (n_samples, nx): the interval starts, the collocation points and, for Legendre, the
        interval ends."""
        idx, N = self.index, self.intervals
        rows = [idx["X"][0]]
        for k in range(N):
            rows.extend(idx["Xc"][k])
            if self.colloc.tau[-1] < 1.0:
                rows.append(idx["X"][k + 1])
        return np.array(rows)

    def functional_gradient(self, weights: dict, w: np.ndarray,
                            P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dy/dw, dy/dP) of y = sum over columns c of weights[c] . c(samples): a linear
        functional of sampled state columns (weights over the samples of :meth:`unpack`) and
        of the horizon ``T`` (a scalar weight), in physical units. The states are w times
        their scale; a scale that is a limit parameter (``Entry.limit``) is part of P."""
        gw, gP = np.zeros(self.lbw.size), np.zeros(self.P.size)
        v = self.values(P)
        for column, weight in weights.items():
            if column == "T":
                if not self.ocp.horizon.free:
                    raise ValueError("T is a decision variable only for a free horizon")
                gw[self.index["T"][0]] += float(weight) * v["scale_T"]
                continue
            i = self.model.x.index(column)
            scale = self.ocp.scaled_by(self.model.x)[i]
            rows = self.sample_index()[:, i]
            weight = np.broadcast_to(np.asarray(weight, float), rows.shape)
            if i in self.quadrature_states:  # through the quadrature at the placeholders
                held = np.isin(rows, self.index["Xc"][..., i])
                qw, qP = quadrature.gradient(self, rows[held], weight[held] * v[scale], w, P)
                gw, gP = gw + qw, gP + qP
                rows, weight = rows[~held], weight[~held]
            np.add.at(gw, rows, weight * v[scale])
            if self.model.x.entry(column).limit is not None:
                gP[self.P.index(scale)] += float(weight @ np.asarray(w, float)[rows])
        return gw, gP

    @property
    def kkt_functions(self) -> KktFunctions:
        """CasADi Functions of the NLP for its KKT system at a point, each built on first use
        and kept with this transcription: ``g(w, P)``; ``grad_f(w, P) -> (df/dw, df/dP)``;
        ``hess_L(w, P, lam_g)``, the Hessian in w of L = f + lam_g'g (both triangles);
        ``jac_g(w, P)``; ``grad_L_P(w, P, lam_g)`` = dL/dP; ``cross(w, P, lam_g, dw, dlam)``
        = d/dP (dw' dL/dw + dlam' g), the mixed second derivatives applied to a direction."""
        if "_kkt" not in self.__dict__:
            self.__dict__["_kkt"] = KktFunctions(self.nlp)
        return self.__dict__["_kkt"]

    def fingerprint(self) -> str:
        """A digest of this NLP: its interval Function, the rows outside the mapped intervals
        (terminal, node constraints) and the objective, the bounds and the variable layout.
        It changes whenever the equations do; cheap, since the N mapped intervals are hashed
        through the one Function they share."""
        digest = hashlib.sha256()
        mapped = self.intervals * self.interval.size1_out(0)
        x, p = self.nlp["x"], self.nlp["p"]
        rest = ca.Function("rest", [x, p], [self.nlp["f"], self.nlp["g"][mapped:]])
        for part in (self.interval.serialize(), rest.serialize(),
                     repr(sorted((k, v.shape) for k, v in self.index.items()))):
            digest.update(part.encode())
        for a in (self.lbw, self.ubw, self.lbg, self.ubg):
            digest.update(np.ascontiguousarray(a, dtype=float).tobytes())
        return digest.hexdigest()

    @property
    def _objective(self) -> ca.Function:
        if "_J" not in self.__dict__:
            self.__dict__["_J"] = ca.Function("J", [self.nlp["x"], self.nlp["p"]],
                                              [self.nlp["f"]])
        return self.__dict__["_J"]
