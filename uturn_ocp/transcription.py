"""(vehicle model, manoeuvre, settings) -> parametric collocation NLP, its guess and ``unpack``.

Knows nothing of YAML or IPOPT. The NLP is built once per :class:`Structure`; every number
that may change between solves — vehicle and tyre parameters, speed, steering limits, the
heading change and the variable scales — is an NLP parameter, so a new parameter set re-solves
without rebuilding.

Decision variables are scaled: x = s_x * x~ with nominal values from the steady-state limit.
The steer angle is scaled by delta_max and the steer rate by delta_rate_max, so their limits are
the simple bounds [-1, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import vehicles
from .collocation import Collocation, coefficients
from .problem import G, Problem
from .tyres import TyreModel

NX, NU, NZ = 6, 1, 1
IX, IY, IPSI, IBETA, IR, IDELTA = range(NX)
SCALE_NAMES = ("s_x", "s_y", "s_psi", "s_beta", "s_r", "s_ay", "s_T", "s_W")
RHO = 1e-2
WIDTH_TIME_WEIGHT = 0.1
OCP_PARAMS = ("delta_max", "delta_rate_max", "heading_change") + SCALE_NAMES


@dataclass(frozen=True)
class Structure:
    """Everything that changes the shape of the NLP (so needs a new build)."""

    model: str
    tyre: TyreModel
    scheme: str
    degree: int
    intervals: int
    objective: str
    exit: str

    @classmethod
    def of(cls, problem: Problem, model: str, intervals: int | None = None) -> "Structure":
        t, m = problem.transcription, problem.manoeuvre
        return cls(model, TyreModel.of(problem.tyre), t.scheme, t.degree,
                   intervals or t.intervals, m.objective, m.exit)


@dataclass(frozen=True)
class Guess:
    """A steady-state turn to start from: radius [m], sideslip [rad], yaw rate [rad/s],
    steer [rad], lateral acceleration [m/s^2]."""

    radius: float
    beta: float
    r: float
    delta: float
    ay: float


@dataclass
class Transcription:
    structure: Structure
    model: vehicles.VehicleModel
    colloc: Collocation
    nlp: dict
    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    index: dict = field(repr=False)

    # --- numbers for one problem ------------------------------------------------------
    def parameters(self, problem: Problem, guess: Guess,
                   fractions: np.ndarray | None = None) -> np.ndarray:
        """The NLP parameter vector P = [p, OCP_PARAMS, mesh fractions].

        ``fractions``: length of each interval as a fraction of T (N values > 0 summing to 1);
        None is the problem's default mesh, :func:`graded` by ``transcription.grading``.
        """
        v, man = problem.vehicle, problem.manoeuvre
        T0 = self._nominal_time(problem, guess)
        scales = [guess.radius, guess.radius, math.pi, max(abs(guess.beta), 0.02),
                  man.speed / guess.radius, guess.ay, T0, 2 * guess.radius]
        return np.r_[self.model.param_values(problem), v.max_steer, v.max_steer_rate,
                     man.heading_change, scales,
                     self._checked_fractions(fractions, problem.transcription.grading)]

    def _checked_fractions(self, fractions, grading: float) -> np.ndarray:
        N = self.structure.intervals
        if fractions is None:
            return graded(N, grading)
        f = np.asarray(fractions, dtype=float).ravel()
        if f.size != N or not np.all(np.isfinite(f)) or np.any(f <= 0) \
                or abs(f.sum() - 1.0) > 1e-9:
            raise ValueError(f"mesh fractions must be {N} positive numbers summing to 1, "
                             f"got {f.size} summing to {f.sum():.12g}")
        return f

    def fractions(self, P: np.ndarray) -> np.ndarray:
        """Interval lengths as fractions of T [-], (N,), out of P."""
        return np.asarray(P[self._n_fixed():], dtype=float)

    def _n_fixed(self) -> int:
        """Entries of P before the mesh fractions: model parameters and OCP_PARAMS."""
        return self.model.f.size1_in(3) + len(OCP_PARAMS)

    def node_times(self, P: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
        """Interval boundaries t_mesh (N+1,) [s] and collocation times (N, d) [s] for final
        time ``T`` [s] on the mesh of P."""
        f = self.fractions(P)
        t_mesh = T * np.r_[0.0, np.cumsum(f)]
        t_mesh[-1] = T
        t_colloc = t_mesh[:-1, None] + T * f[:, None] * self.colloc.tau[None, 1:]
        return t_mesh, t_colloc

    @staticmethod
    def _nominal_time(problem: Problem, guess: Guess) -> float:
        return problem.manoeuvre.heading_change * guess.radius / problem.manoeuvre.speed

    def initial_guess(self, problem: Problem, guess: Guess, P: np.ndarray) -> np.ndarray:
        """The steady-state circle, with the steer ramped in (and out, for a straight exit)
        at the steer-rate limit so the guess starts and ends near the boundary conditions."""
        s = self.structure
        chi_f = problem.manoeuvre.heading_change
        T = self._nominal_time(problem, guess)
        ramp = max(abs(guess.delta) / problem.vehicle.max_steer_rate, 1e-6)

        def profile(t):
            up = np.clip(t / ramp, 0, 1)
            return np.minimum(up, np.clip((T - t) / ramp, 0, 1)) if s.exit == "straight" else up

        def state(t):
            chi = chi_f * t / T
            w = profile(t)
            R = guess.radius
            return np.array([R * np.sin(chi), R * (1 - np.cos(chi)), chi - w * guess.beta,
                             w * guess.beta, w * guess.r, w * guess.delta])

        t_mesh = self.node_times(P, T)[0]
        u = np.diff(profile(t_mesh)) * guess.delta / np.diff(t_mesh)
        return self.guess_from(P, T, state, lambda t: profile(t) * guess.ay, u)

    def guess_from(self, P: np.ndarray, T: float, state, ay, u: np.ndarray,
                   W: float | None = None) -> np.ndarray:
        """A scaled start point from physical functions of time on the mesh of P.

        ``state(t)`` -> (6,) states, ``ay(t)`` -> lateral acceleration [m/s^2], ``u`` (N,) the
        steer rate of each interval [rad/s], ``T`` the final time [s], ``W`` the road width [m]
        (width objective; None: the nominal 2 R). Clipped to the bounds.
        """
        s, idx = self.structure, self.index
        w0 = np.zeros(self.nlp["x"].numel())
        sx, sz = self._state_scale(P), self._ocp(P, "s_ay")
        w0[idx["T"]] = T / self._ocp(P, "s_T")
        if "W" in idx:
            w0[idx["W"]] = 1.0 if W is None else W / self._ocp(P, "s_W")
        t_mesh, t_colloc = self.node_times(P, T)
        for k in range(s.intervals + 1):
            w0[idx["X"][k]] = state(t_mesh[k]) / sx
        for k in range(s.intervals):
            for j in range(s.degree):
                w0[idx["Xc"][k, j]] = state(t_colloc[k, j]) / sx
                w0[idx["Z"][k, j]] = ay(t_colloc[k, j]) / sz
        w0[idx["U"][:, 0]] = np.asarray(u, dtype=float) / self._ocp(P, "delta_rate_max")
        return np.clip(w0, self.lbw, self.ubw)

    def with_scales(self, P: np.ndarray, scaled_in: np.ndarray) -> np.ndarray:
        """``P`` with the variable scales of ``scaled_in`` (for a warm start from it)."""
        out = np.array(P, dtype=float)
        first = self.model.f.size1_in(3) + OCP_PARAMS.index(SCALE_NAMES[0])
        last = first + len(SCALE_NAMES)  # the mesh fractions after the scales stay P's own
        out[first:last] = scaled_in[first:last]
        return out

    def _ocp(self, P, name: str) -> float:
        """One of the OCP parameters (limits, heading change, scales) out of P."""
        return float(P[self.model.f.size1_in(3) + OCP_PARAMS.index(name)])

    def _state_scale(self, P) -> np.ndarray:
        return np.array([self._ocp(P, n) for n in ("s_x", "s_y", "s_psi", "s_beta", "s_r",
                                                    "delta_max")])

    # --- reading a solution -------------------------------------------------------------
    def nodes(self, w: np.ndarray, P: np.ndarray) -> dict:
        """The physical decision variables in their layout: X (N+1, 6) interval starts (and
        end), Xc (N, d, 6) collocation states, U (N,) steer rate [rad/s], Z (N, d) a_y
        [m/s^2], T [s] and W [m] (width objective)."""
        idx = self.index
        sx = self._state_scale(P)
        out = {"X": w[idx["X"]] * sx, "Xc": w[idx["Xc"]] * sx,
               "U": w[idx["U"][:, 0]] * self._ocp(P, "delta_rate_max"),
               "Z": w[idx["Z"][..., 0]] * self._ocp(P, "s_ay"),
               "T": float(w[idx["T"]][0]) * self._ocp(P, "s_T")}
        if "W" in idx:
            out["W"] = float(w[idx["W"]][0]) * self._ocp(P, "s_W")
        return out

    def unpack(self, w: np.ndarray, P: np.ndarray) -> dict:
        """Sampled trajectory: interval starts and collocation points in time order.

        Returns arrays t [s], X (n, 6), U (n,), Z (n,), and a flag per sample whether it is a
        collocation point (where the algebraic a_y is a decision variable); also the mesh:
        interval boundaries t_mesh (N+1,) [s] and the steer rate held on each interval
        U_mesh (N,) [rad/s] (the control is piecewise constant).
        """
        n = self.nodes(w, P)
        N = self.structure.intervals
        t_mesh, t_colloc = self.node_times(P, n["T"])
        t, X, U, Z, is_colloc = [0.0], [n["X"][0]], [n["U"][0]], [np.nan], [False]
        for k in range(N):
            for j in range(self.structure.degree):
                t.append(t_colloc[k, j])
                X.append(n["Xc"][k, j])
                U.append(n["U"][k])
                Z.append(n["Z"][k, j])
                is_colloc.append(True)
            if self.colloc.tau[-1] < 1.0:
                t.append(t_mesh[k + 1])
                X.append(n["X"][k + 1])
                U.append(n["U"][min(k + 1, N - 1)])
                Z.append(np.nan)
                is_colloc.append(False)
        out = {"t": np.array(t), "X": np.array(X), "U": np.array(U), "Z": np.array(Z),
               "is_colloc": np.array(is_colloc), "T": n["T"], "t_mesh": t_mesh,
               "U_mesh": n["U"]}
        if "W" in n:
            out["W"] = n["W"]
        return out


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


def build(structure: Structure) -> Transcription:
    model = vehicles.build(structure.model, structure.tyre)
    colloc = coefficients(structure.degree, structure.scheme)
    N, d = structure.intervals, structure.degree
    n_p = model.f.size1_in(3)
    # P = [p, OCP_PARAMS, mesh fractions]: a re-mesh with the same N re-solves without a rebuild
    P = ca.SX.sym("P", n_p + len(OCP_PARAMS) + N)
    p = P[:n_p]
    q = dict(zip(model.param_names, ca.vertsplit(p)))
    o = dict(zip(OCP_PARAMS, ca.vertsplit(P[n_p:n_p + len(OCP_PARAMS)])))
    fraction = P[n_p + len(OCP_PARAMS):]
    s_x = ca.vertcat(o["s_x"], o["s_y"], o["s_psi"], o["s_beta"], o["s_r"], o["delta_max"])
    s_u, s_z = o["delta_rate_max"], o["s_ay"]

    # decision-vector layout
    counter = iter(range(10 ** 9))

    def take(*shape):
        return np.fromiter((next(counter) for _ in range(int(np.prod(shape)))), int).reshape(shape)

    index = {"T": take(1)}
    if structure.objective == "width":
        index["W"] = take(1)
    index["X"] = take(N + 1, NX)
    index["Xc"] = take(N, d, NX)
    index["U"] = take(N, NU)
    index["Z"] = take(N, d, NZ)
    n_w = next(counter)
    w = ca.SX.sym("w", n_w)
    lbw, ubw = np.full(n_w, -np.inf), np.full(n_w, np.inf)

    T_scaled = w[index["T"][0]]
    T = T_scaled * o["s_T"]
    # T in (0.01, 5) times the steady-state half-circle time: a constant-speed turn gains
    # nothing from taking longer, and an unbounded T lets the width objective stretch the mesh
    lbw[index["T"]], ubw[index["T"]] = 1e-2, 5.0

    def X_of(i):
        return w[i.tolist()] * s_x

    # simple bounds: steer and steer rate scaled by their limits, y >= 0 for the width objective
    for block in ("X", "Xc"):
        lbw[index[block][..., IDELTA]], ubw[index[block][..., IDELTA]] = -1, 1
        if structure.objective == "width":
            lbw[index[block][..., IY]] = 0
    lbw[index["U"]], ubw[index["U"]] = -1, 1
    lbw[index["X"][0]] = ubw[index["X"][0]] = 0  # straight running at the origin
    if structure.exit == "straight":
        for i in (IBETA, IR, IDELTA):
            lbw[index["X"][N, i]] = ubw[index["X"][N, i]] = 0

    g, lbg, ubg = [], [], []

    def constrain(expr, lo, hi):
        g.append(expr)
        n = expr.numel()
        lbg.append(np.broadcast_to(lo, n))
        ubg.append(np.broadcast_to(hi, n))

    slip_lim = structure.tyre.slip_limit(q)
    W = w[index["W"][0]] if "W" in index else None
    for k in range(N):
        X0 = X_of(index["X"][k])
        Xc = [X0] + [X_of(index["Xc"][k, j]) for j in range(d)]
        u = w[index["U"][k].tolist()] * s_u
        h = T * fraction[k]
        for j in range(1, d + 1):
            z = w[index["Z"][k, j - 1].tolist()] * s_z
            out = model.f(x=Xc[j], u=u, z=z, p=p)
            slope = sum(colloc.C[r, j] * Xc[r] for r in range(d + 1))
            constrain((slope - h * out["xdot"]) / s_x, 0, 0)
            constrain(out["alg"] / s_z, 0, 0)
            constrain(out["alpha"] / slip_lim, -1, 1)
            if structure.model != "bicycle":
                constrain(out["Fz"] / (q["m"] * G), 0, np.inf)
            if W is not None:
                constrain(Xc[j][IY] / o["s_W"] - W, -np.inf, 0)
        end = sum(colloc.D[r] * Xc[r] for r in range(d + 1))
        constrain((X_of(index["X"][k + 1]) - end) / s_x, 0, 0)
    XN = X_of(index["X"][N])
    constrain((XN[IPSI] + XN[IBETA] - o["heading_change"]) / math.pi, 0, 0)
    if W is not None:
        for k in range(N + 1):
            constrain(X_of(index["X"][k])[IY] / o["s_W"] - W, -np.inf, 0)

    # a small steer-rate penalty (relative weight RHO) picks one of the many near-equal
    # bang-bang optima that the time objective alone leaves to chance. The width objective
    # also weighs time (WIDTH_TIME_WEIGHT): W alone is flat in T (straight running costs no
    # width), and a stretched T coarsens the uniform mesh until the path cheats between nodes
    # weighted by interval length: the mean of (u/u_max)^2 over time, on any mesh
    effort = sum(fraction[k] * ca.sumsqr(w[index["U"][k].tolist()]) for k in range(N))
    objective = (T_scaled if W is None else W + WIDTH_TIME_WEIGHT * T_scaled) + RHO * effort
    nlp = {"x": w, "p": P, "f": objective, "g": ca.vertcat(*g)}
    return Transcription(structure, model, colloc, nlp, lbw, ubw,
                         np.concatenate(lbg).astype(float), np.concatenate(ubg).astype(float),
                         index)
