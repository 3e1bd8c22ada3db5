"""Direct collocation as a method object: ``DirectCollocation(...).transcribe(ocp)`` -> the
parametric NLP of any model over any manoeuvre, its start point and its named unpack.

Knows nothing of YAML files or IPOPT. The NLP is built once per :class:`Structure`; every
number that may change between solves (the model's and the manoeuvre's parameters, the
variable scales and the mesh) is an NLP parameter, laid out by name in
:attr:`Transcription.P`, so a new design re-solves without rebuilding.

Decision vector w: the scaled horizon T~ (free horizon), the scaled globals, the states X at
the N + 1 interval boundaries, the states Xc at the d collocation points of each interval,
the controls U (constant on an interval) and the algebraics Z at the collocation points;
x = s * x~ with the scale of each variable (``Ocp.scaled_by``). Constraints, per interval and
collocation point: the collocation equations, the algebraic equations, the model's path
limits and the manoeuvre's path constraints; then continuity; then the terminal and the
mesh-node constraints. The intervals' rows come from one interval Function
(:func:`interval_function`) mapped over the N intervals: the same SX NLP as a loop over them,
built in a fifth of the time.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..config.schema import Problem
from ..models import registry
from ..models.layout import Entry, Layout
from ..models.tyres import TyreModel
from ..ocp import manoeuvre
from ..ocp.base import Ocp, Start
from . import road_data
from .collocation import Collocation, coefficients
from .mesh import graded


MEMORY_BASE = 100e6
"""Memory of the interpreter, CasADi and a small NLP [bytes]."""
MEMORY_PER_POINT = 0.12e6
"""Memory per collocation point of the NLP, its derivatives and IPOPT's KKT data [bytes]:
the larger of the measured 0.047 MB (four-wheel U-turn) and 0.11 MB (free-speed hairpin)."""
BUILD_TIME_PER_POINT = 0.0002
"""Build time per collocation point, on the low side of what was measured [s]."""


@dataclass(frozen=True)
class DirectCollocation:
    """Collocation of ``degree`` points per interval (``scheme`` radau or legendre) on
    ``intervals`` intervals whose lengths are NLP parameters (fractions of the horizon)."""

    scheme: str = "radau"
    degree: int = 4
    intervals: int = 40

    def transcribe(self, ocp: Ocp) -> "Transcription":
        return _transcribe(self, ocp)


@dataclass(frozen=True)
class Structure:
    """Everything that changes the shape of the NLP (so needs a new build)."""

    model: str
    tyre: TyreModel
    manoeuvre: object
    method: DirectCollocation

    @classmethod
    def of(cls, problem: Problem, model: str, intervals: int | None = None) -> "Structure":
        t = problem.transcription
        structure = manoeuvre(problem)
        registry.check_speed(model, structure.speed, structure.name)
        return cls(model, TyreModel.of(problem.tyre), structure,
                   DirectCollocation(t.scheme, t.degree, intervals or t.intervals))

    def ocp(self) -> Ocp:
        return self.manoeuvre.ocp(registry.build(self.model, self.tyre))

    def build(self) -> "Transcription":
        return self.method.transcribe(self.ocp())

    def memory_estimate(self) -> float:
        """Memory to build and solve this NLP [bytes]: a base for the interpreter and
        CasADi, and MEMORY_PER_POINT per collocation point. Measured peak RSS of a build
        and a cold solve, Radau degree 4, with the derivatives assembled per interval:
        the four-wheel U-turn 138 MB at N = 320 and 319 MB at N = 1280; the four-wheel
        hairpin 155 MB at N = 160 and 369 MB at N = 640."""
        return MEMORY_BASE + MEMORY_PER_POINT * self.method.intervals * self.method.degree

    def build_time_estimate(self) -> float:
        """Time to build this NLP [s], a lower estimate: BUILD_TIME_PER_POINT per collocation
        point. Radau degree 4, the derivatives assembled per interval: the four-wheel U-turn
        measured 0.28 s at N = 320 and 1.67 s at N = 1280, the four-wheel hairpin 0.30 s at
        N = 160 and 1.43 s at N = 640, on a 2-core machine."""
        return BUILD_TIME_PER_POINT * self.method.intervals * self.method.degree

    def parameter_layout(self) -> Layout:
        """The layout of the NLP parameter vector P, without building the NLP."""
        return parameter_layout(self.ocp(), self.method.intervals, self.method.degree)


@dataclass(eq=False)
class Transcription:
    """The NLP of one OCP (``nlp`` with ``x`` = w, ``p`` = P), its bounds and its layouts."""

    ocp: Ocp
    method: DirectCollocation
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
    (:func:`interval_function`)."""
    mayer: ca.SX | None = field(default=None, repr=False)
    """The objective without the control regularisation (the NLP's ``f`` less the weighted
    interval efforts), for derivatives assembled interval by interval (``derivatives``)."""
    row_counts: dict = field(default_factory=dict, repr=False)
    """How the rows of g are laid out: ``interval`` rows per interval (N such blocks first),
    then ``terminal``, ``initial`` and ``node`` rows per mesh node (N + 1 such blocks)."""

    @property
    def model(self):
        return self.ocp.model

    @property
    def intervals(self) -> int:
        return self.method.intervals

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
        values.update({name: scales[name] for name in self.ocp.scale_names})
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
        the bounds."""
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
        w0[idx["X"]] = m.x.rows(start.states(t_mesh)) / sx
        t = t_colloc.ravel()
        w0[idx["Xc"]] = (m.x.rows(start.states(t)) / sx).reshape(N, d, -1)
        w0[idx["Z"]] = (m.z.rows(start.algebraics(t)) / sz).reshape(N, d, -1)
        w0[idx["U"]] = m.u.rows(start.controls(t_mesh)) / su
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
            np.add.at(gw, rows, weight * v[scale])
            if self.model.x.entry(column).limit is not None:
                gP[self.P.index(scale)] += float(weight @ np.asarray(w, float)[rows])
        return gw, gP

    @property
    def kkt_functions(self) -> "KktFunctions":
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


class KktFunctions:
    """The KKT Functions of one NLP (:meth:`Transcription.kkt_functions`), each built on its
    first ``[name]``: building all of them costs about as much as the solver's own
    derivatives (0.6 s on the NVF U-turn, 1.7 s on the hairpin)."""

    NAMES = ("g", "grad_f", "hess_L", "jac_g", "grad_L_P", "cross")

    def __init__(self, nlp: dict):
        self.nlp, self.built = nlp, {}
        self.lam = ca.SX.sym("lam_g", nlp["g"].numel())
        self._grad_L_P = None

    def __getitem__(self, name: str) -> ca.Function:
        if name not in self.built:
            if name not in self.NAMES:
                raise KeyError(name)
            self.built[name] = self._build(name)
        return self.built[name]

    def _build(self, name: str) -> ca.Function:
        w, P, f, g, lam = self.nlp["x"], self.nlp["p"], self.nlp["f"], self.nlp["g"], self.lam
        L = f + ca.dot(lam, g)
        if name == "g":
            return ca.Function("g", [w, P], [g])
        if name == "grad_f":
            return ca.Function("grad_f", [w, P], [ca.gradient(f, w), ca.gradient(f, P)])
        if name == "hess_L":
            return ca.Function("hess_L", [w, P, lam], [ca.hessian(L, w)[0]])
        if name == "jac_g":
            return ca.Function("jac_g", [w, P], [ca.jacobian(g, w)])
        if self._grad_L_P is None:
            self._grad_L_P = ca.gradient(L, P)
        if name == "grad_L_P":
            return ca.Function("grad_L_P", [w, P, lam], [self._grad_L_P])
        # d/dP (dw' dL/dw + dlam' g) = the directional derivative of dL/dP along (dw, dlam):
        # one forward sweep over dL/dP, cheaper to build than a second reverse one
        dw, dlam = ca.SX.sym("dw", w.numel()), ca.SX.sym("dlam", g.numel())
        return ca.Function("cross", [w, P, lam, dw, dlam],
                           [ca.jtimes(self._grad_L_P, ca.vertcat(w, lam), ca.vertcat(dw, dlam))])


def parameter_layout(ocp: Ocp, intervals: int, degree: int) -> Layout:
    """P = [model parameters, manoeuvre parameters, variable scales, mesh fractions, road data
    per collocation point]: a re-mesh with the same N re-solves without a rebuild."""
    scales = Layout(tuple(Entry(name, description="variable scale") for name in ocp.scale_names))
    own = Layout(tuple(e for e in tuple(ocp.model.p) + tuple(ocp.parameters) if e.road is None))
    return own + scales + Layout.of(
        Entry("mesh_fractions", "-", "interval lengths as fractions of the horizon",
              size=intervals)) + road_data.layout(ocp, intervals, degree)


def _transcribe(method: DirectCollocation, ocp: Ocp) -> Transcription:
    model = ocp.model
    colloc = coefficients(method.degree, method.scheme)
    N, d = method.intervals, method.degree
    nx, nu, nz = model.x.size, model.u.size, model.z.size
    P_layout = parameter_layout(ocp, N, d)
    P, q = P_layout.symbols("P")
    s_x = ca.vertcat(*[q[n] for n in ocp.scaled_by(model.x)])

    # decision-vector layout
    counter = iter(range(10 ** 9))

    def take(*shape):
        return np.fromiter((next(counter) for _ in range(int(np.prod(shape)))), int).reshape(shape)

    index = {"T": take(1)} if ocp.horizon.free else {}
    for g in ocp.globals.names:
        if g in ("T", "X", "Xc", "U", "Z"):
            raise ValueError(f"global variable name {g!r} is reserved")
        index[g] = take(1)
    index["X"] = take(N + 1, nx)
    index["Xc"] = take(N, d, nx)
    index["U"] = take(N, nu)
    index["Z"] = take(N, d, nz)
    n_w = next(counter)
    w = ca.SX.sym("w", n_w)
    lbw, ubw = np.full(n_w, -np.inf), np.full(n_w, np.inf)

    if ocp.horizon.free:
        T_scaled = w[index["T"][0]]
        lbw[index["T"]], ubw[index["T"]] = ocp.horizon.lower, ocp.horizon.upper
    else:
        T_scaled = None
    globals_ = {g: w[index[g][0]] for g in ocp.globals.names}

    def X_of(i):
        return w[i.tolist()] * s_x

    # simple bounds: a limited variable within [-1, 1] of its limit; the manoeuvre's signs
    for layout, blocks in ((model.x, ("X", "Xc")), (model.u, ("U",)), (model.z, ("Z",))):
        for e in layout:
            i = layout.index(e.name)
            for block in blocks:
                if e.limit is not None:
                    lbw[index[block][..., i]], ubw[index[block][..., i]] = -1, 1
                if e.name in ocp.signs:
                    lo, hi = ocp.signs[e.name]
                    lbw[index[block][..., i]] = np.maximum(lbw[index[block][..., i]], lo)
                    ubw[index[block][..., i]] = np.minimum(ubw[index[block][..., i]], hi)
    for node, values in ((0, ocp.initial), (N, ocp.final)):
        for name in values:
            lbw[index["X"][node, model.x.index(name)]] = 0
            ubw[index["X"][node, model.x.index(name)]] = 0

    # every interval through ONE interval Function, mapped over the N intervals: evaluated on
    # the SX symbols of w and P, the map inlines into the same SX NLP (same variables, rows and
    # values) as a loop over the intervals, in a fraction of the Python graph-building time
    interval, lo_k, hi_k = interval_function(method, ocp, colloc, P_layout)
    T_in = ca.repmat(T_scaled, 1, N) if ocp.horizon.free else ca.SX(0, N)
    G_in = ca.repmat(ca.vertcat(*globals_.values()), 1, N) if globals_ else ca.SX(0, N)
    X = _columns(w, index["X"])
    road = road_data.per_interval(q, ocp, d, N)  # (d, N) per road entry
    g_k, effort_k = interval.map(N, "serial")(
        X[:, :N], X[:, 1:], _columns(w, index["Xc"]), _columns(w, index["U"]),
        _columns(w, index["Z"]), T_in, G_in, ca.vertcat(q["mesh_fractions"].T, *road),
        ca.repmat(P, 1, N))
    g, lbg, ubg = [ca.vec(g_k)], [np.tile(lo_k, N)], [np.tile(hi_k, N)]

    def add(constraints) -> int:
        count = 0
        for expr, lo, hi in constraints:
            g.append(expr)
            n = expr.numel()
            lbg.append(np.broadcast_to(lo, n))
            ubg.append(np.broadcast_to(hi, n))
            count += n
        return count

    def at_node(k: int) -> dict:
        """The parameters at node k, the road data on the polynomial of the interval that
        ends there (the first interval's at the first node)."""
        if not road:
            return q
        k_int, tau = (k - 1, 1.0) if k > 0 else (0, 0.0)
        column = ca.vertcat(*[block[:, k_int] for block in road])
        return {**q, **road_data.between(column, ocp, d, colloc.tau[1:], tau)}

    row_counts = {"interval": interval.size1_out(0),
                  "terminal": add(ocp.terminal(model.x.split(X_of(index["X"][N])), globals_,
                                               at_node(N))),
                  "initial": add(ocp.initial_constraints(model.x.split(X_of(index["X"][0])),
                                                         globals_, at_node(0)))}
    row_counts["node"] = [add(ocp.nodes(model.x.split(X_of(index["X"][k])), globals_,
                                        at_node(k)))
                          for k in range(N + 1)][0]

    mayer = objective = ocp.objective(T_scaled, globals_)
    if ocp.control_weight:
        # weighted by interval length: the time-mean of the squared scaled controls, any mesh
        objective = objective + ocp.control_weight * ca.sum2(effort_k)
    nlp = {"x": w, "p": P, "f": objective, "g": ca.vertcat(*g)}
    return Transcription(ocp, method, colloc, P_layout, index, nlp, lbw, ubw,
                         np.concatenate(lbg).astype(float), np.concatenate(ubg).astype(float),
                         interval, ca.SX(mayer), row_counts)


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


def interval_function(method: DirectCollocation, ocp: Ocp, colloc: Collocation,
                      P_layout: Layout) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """One collocation interval as an SX Function:

    ``(X0, X1, Xc, U, Z, T~, G, data, P) -> (g, effort)`` with the scaled states at the
    interval's start and end (nx each), at its d collocation points (d nx, point after point),
    its control (nu), the algebraics at the collocation points (d nz), the scaled horizon
    (1 for a free horizon, else 0 entries), the scaled globals, the interval's data (its
    length as a fraction of the horizon, then the road data at its collocation points:
    ``Transcription.interval_data``) and the NLP parameter vector. ``g``: per collocation point the
    collocation equations, the algebraic equations, the model's path limits and the
    manoeuvre's path constraints, then continuity; ``effort``: fraction * |U|^2 (scaled).
    Also returns the numeric bounds of ``g``.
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

    Xc = [X0 * s_x] + [Xc_[j * nx:(j + 1) * nx] * s_x for j in range(d)]
    u = U * s_u
    h = T * frac
    for j in range(1, d + 1):
        z = Z[(j - 1) * nz:j * nz] * s_z
        q_j = {**q, **at_point[j - 1]}
        p = ca.vertcat(*[q_j[e.name] for e in model.p])
        out = model.f(x=Xc[j], u=u, z=z, p=p)
        slope = sum(colloc.C[r, j] * Xc[r] for r in range(d + 1))
        constrain((slope - h * out["xdot"]) / s_x, 0, 0)
        constrain(out["alg"] / s_z, 0, 0)
        if lo_h.size:
            constrain(out["h"], lo_h, hi_h)
        for expr, lower, upper in ocp.path(model.x.split(Xc[j]), globals_, q_j):
            constrain(expr, lower, upper)
    end = sum(colloc.D[r] * Xc[r] for r in range(d + 1))
    constrain((X1 * s_x - end) / s_x, 0, 0)
    g = ca.vertcat(*rows)
    if ocp.merge_subexpressions:  # not for the U-turn: its rounding moves a multi-start optimum
        g = ca.cse(g)
    effort = frac * ca.sumsqr(U)
    F = ca.Function("interval", [X0, X1, Xc_, U, Z, T_scaled, G, data, P], [g, effort],
                    ["X0", "X1", "Xc", "U", "Z", "T", "G", "data", "P"], ["g", "effort"])
    return F, np.concatenate(lo).astype(float), np.concatenate(hi).astype(float)
