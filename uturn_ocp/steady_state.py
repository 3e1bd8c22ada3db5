"""Steady-state cornering limits: a closed form (small angles) and the model's own numerics.

Both answer: the largest constant lateral acceleration a_y [m/s^2] the car can hold at speed V,
and the radius V^2 / a_y [m] that follows.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from . import vehicles
from .problem import G, LinearLoadSensitivity, Problem
from .tyres import TyreModel


def axle_limit_closed_form(N: float, c: float, mu0: float, k: float) -> float:
    """a_i* [g] of one axle with D = mu0 F - k F^2, static tyre load N [N] and load transfer
    c [N per g] per tyre: the root of k c^2 a^2 + N a - N (mu0 - k N) = 0, written without
    cancellation (k = 0 or c = 0 give a = mu0 - k N)."""
    return 2 * N * (mu0 - k * N) / (N + math.sqrt(N * N + 4 * k * c * c * N * (mu0 - k * N)))


@dataclass(frozen=True)
class ClosedForm:
    ay: float            # a_y,max [m/s^2]
    front: float         # a_f* [g]
    rear: float          # a_r* [g]
    valid: bool          # the inner tyres keep a non-negative load at the limit


def closed_form(problem: Problem, model: str) -> ClosedForm:
    """a_y,max = g min(a_f*, a_r*) for the linear-load-sensitivity curve (cos delta -> 1)."""
    grip = problem.tyre.grip
    if not isinstance(grip, LinearLoadSensitivity) or problem.tyre.law.type != "magic_formula":
        # Dugoff only approaches D(F_z); its slip bound, not D, sets its limit
        raise ValueError("the closed form needs tyre.grip.type: linear_load_sensitivity and "
                         "tyre.law.type: magic_formula (a law that reaches D(F_z))")
    v = problem.vehicle
    mu0, k = grip.mu_nom - grip.k_mu, -grip.k_mu / grip.fz_nom
    Nf, Nr = v.static_wheel_loads
    if model == "bicycle":
        cf = cr = 0.0
    else:
        cf = v.lambda_f * v.mass * G * v.cg_height / v.track_front
        cr = (1 - v.lambda_f) * v.mass * G * v.cg_height / v.track_rear
    af = axle_limit_closed_form(Nf, cf, mu0, k)
    ar = axle_limit_closed_form(Nr, cr, mu0, k)
    a = min(af, ar)
    valid = Nf - cf * a >= 0 and Nr - cr * a >= 0
    return ClosedForm(G * a, af, ar, valid)


@dataclass(frozen=True)
class SteadyState:
    success: bool
    ay: float            # [m/s^2]
    radius: float        # V^2 / a_y [m]
    beta: float          # [rad]
    r: float             # [rad/s]
    delta: float         # [rad]
    alpha: tuple         # (alpha_f, alpha_r) [rad]
    Fz: tuple            # (fl, fr, rl, rr) [N]
    limited_by: str      # front_grip | rear_grip | wheel_lift | steer_limit


@lru_cache(maxsize=None)
def _solver(model_name: str, tyre: TyreModel):
    """max a_y s.t. beta_dot = r_dot = 0, a_y loop closed, |alpha| <= limit, F_z >= 0,
    |delta| <= delta_max. Decision w = (beta, r, delta, a_y / g); parameters (p, delta_max)."""
    model = vehicles.build(model_name, tyre)
    n_p = model.f.size1_in(3)
    w = ca.SX.sym("w", 4)
    par = ca.SX.sym("par", n_p + 1)
    p, delta_max = par[:n_p], par[n_p]
    q = dict(zip(model.param_names, ca.vertsplit(p)))
    x = ca.vertcat(0, 0, 0, w[0], w[1], w[2])
    out = model.f(x=x, u=0, z=w[3] * G, p=p)
    lim = tyre.slip_limit(q)
    g = ca.vertcat(out["xdot"][3] * q["V"] / G, out["xdot"][4] / 10.0, out["alg"] / G,
                   out["alpha"] / lim, out["Fz"] / (q["m"] * G), w[2] / delta_max)
    nlp = {"x": w, "p": par, "f": -w[3], "g": g}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10}
    solver = ca.nlpsol(f"steady_{model_name}", "ipopt", nlp, opts)
    lbg = np.r_[0, 0, 0, -1, -1, np.zeros(4), -1]
    ubg = np.r_[0, 0, 0, 1, 1, np.full(4, np.inf), 1]
    return model, solver, lbg, ubg


def numerical(problem: Problem, model_name: str) -> SteadyState:
    """The steady-state limit from the model's own equations (no small-angle assumption)."""
    tyre = TyreModel.of(problem.tyre)
    model, solver, lbg, ubg = _solver(model_name, tyre)
    V, L = problem.manoeuvre.speed, problem.vehicle.wheelbase
    r0 = G / V
    par = np.r_[model.param_values(problem), problem.vehicle.max_steer]
    sol = solver(x0=[0.0, r0, min(L * r0 / V, 0.5 * problem.vehicle.max_steer), 1.0],
                 p=par, lbg=lbg, ubg=ubg)
    success = bool(solver.stats()["success"])
    beta, r, delta, ay_g = (float(v) for v in np.asarray(sol["x"]).ravel())
    out = model.f(x=[0, 0, 0, beta, r, delta], u=0, z=ay_g * G, p=par[:-1])
    alpha = tuple(float(a) for a in np.asarray(out["alpha"]).ravel())
    Fz = tuple(float(f) for f in np.asarray(out["Fz"]).ravel())
    lim = problem.tyre.slip_limit
    tol = 1e-5
    if min(Fz) <= tol * problem.vehicle.mass * G:
        limited_by = "wheel_lift"
    elif abs(delta) >= problem.vehicle.max_steer * (1 - tol):
        limited_by = "steer_limit"
    else:
        limited_by = "rear_grip" if abs(alpha[1]) / lim >= abs(alpha[0]) / lim else "front_grip"
    ay = ay_g * G
    return SteadyState(success, ay, V * V / ay, beta, r, delta, alpha, Fz, limited_by)
