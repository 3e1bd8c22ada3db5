"""Steady-state cornering limits: a closed form (small angles) and the model's own numerics.

Both answer: the largest constant lateral acceleration a_y [m/s^2] the car can hold at speed V,
and the radius V^2 / a_y [m] that follows. The numerical limit also starts and scales the
optimal-control problem (``ocp.uturn``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Mapping

import casadi as ca
import numpy as np

from ..config.schema import Problem
from .base import VEHICLE_PARAMS, VehicleModel, limit_reached
from .blocks import G, WHEELS, lateral_load_transfer, static_loads
from .layout import Entry, Layout
from .tyres import TyreModel
from .tyres.linear_load_sensitivity import LinearLoadSensitivityCurve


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


def closed_form(problem: Problem, transfer: bool) -> ClosedForm:
    """a_y,max = g min(a_f*, a_r*) for the linear-load-sensitivity curve (cos delta -> 1),
    with the lateral load transfer (``transfer``: the four-wheel model) or without it (the
    bicycle)."""
    grip, tyre = problem.tyre.grip, TyreModel.of(problem.tyre)
    if not isinstance(tyre.grip_curve, LinearLoadSensitivityCurve) or not tyre.law.reaches_grip:
        # Dugoff only approaches D(F_z); its slip bound, not D, sets its limit
        raise ValueError("the closed form needs tyre.grip.type: linear_load_sensitivity and "
                         "tyre.law.type: magic_formula (a law that reaches D(F_z))")
    q = VEHICLE_PARAMS.unpack(VEHICLE_PARAMS.values(problem))
    mu0, k = grip.mu_nom - grip.k_mu, -grip.k_mu / grip.fz_nom
    Nf, Nr = static_loads(q)
    cf, cr = lateral_load_transfer(G, q) if transfer else (0.0, 0.0)  # [N per g]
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
    values: Mapping = field(default_factory=dict)
    """Every unknown of the steady turn by name (``unknowns``: the model's states but its
    poses, and its algebraics) [SI]; empty where none was found."""


def unknowns(model: VehicleModel) -> Layout:
    """A steady turn's unknowns, from the model's declarations: every state that is not a
    pose (``Entry.pose``: position and heading grow at a constant rate) and every algebraic."""
    return Layout(tuple(e for e in model.x if not e.pose) + tuple(model.z))


def _scale(entry: Entry, q: dict):
    """An unknown's scale: its limit parameter, else its nominal value (else 1) [SI]."""
    return q[entry.limit] if entry.limit else (entry.nominal or 1.0)


@lru_cache(maxsize=None)
def _solver(model: VehicleModel):
    """max a_y s.t. the rate of every unknown state is 0, the algebraic loop closed, the
    model's path limits held (``h_bounds``) and every limited variable within its limit
    (scaled bounds). Decision: the ``unknowns``, each over its scale; parameters p. Returns
    (solver, lbg, ubg, lbw, ubw)."""
    unknown = unknowns(model)
    w = ca.SX.sym("w", unknown.size)
    p, q = model.p.symbols("p")
    v = {e.name: w[unknown.index(e.name)] * _scale(e, q) for e in unknown}
    x = model.x.stack({e.name: v.get(e.name, e.start) for e in model.x})
    out = model.f(x=x, u=ca.DM.zeros(model.u.size), z=model.z.stack(v), p=p)
    xdot = model.x.split(out["xdot"])
    turn_rate = G / q["V"]  # the course rate of a 1 g turn [rad/s]
    rates = [xdot[e.name] / (_scale(e, q) * turn_rate) for e in unknown
             if e.name in model.x and not ca.SX(xdot[e.name]).is_zero()]
    alg = model.z.split(out["alg"])
    residuals = [alg[e.name] / _scale(e, q) for e in model.z]
    g = ca.vertcat(*rates, *residuals, out["h"])
    nlp = {"x": w, "p": p, "f": -v["ay"] / G, "g": g}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10}
    solver = ca.nlpsol(f"steady_{model.name}", "ipopt", nlp, opts)
    zeros = np.zeros(len(rates) + len(residuals))
    h_lo, h_hi = model.h_bounds
    limited = np.array([1.0 if e.limit else np.inf for e in unknown])
    return solver, np.r_[zeros, h_lo], np.r_[zeros, h_hi], -limited, limited


def numerical(problem: Problem, model: VehicleModel) -> SteadyState:
    """The steady-state limit from the model's own equations (no small-angle assumption).

    Started from the kinematic turn at 1 g; if IPOPT fails from there (a lopsided car can make
    it declare the problem infeasible), once more from half of it. A steady state that still
    fails is reported with ``success`` False and nan values, never as a limit.
    """
    solver, lbg, ubg, lbw, ubw = _solver(model)
    unknown = unknowns(model)
    V, L = problem.manoeuvre.speed, problem.vehicle.wheelbase
    p = model.param_values(problem)
    q = model.p.unpack(p)
    scale = np.array([_scale(e, q) for e in unknown])
    for level in (1.0, 0.5):
        r0 = level * G / V
        chassis = {"beta": 0.0, "r": r0, "ay": level * G,
                   "delta": min(L * r0 / V, 0.5 * problem.vehicle.max_steer)}
        x0 = np.array([chassis.get(e.name, e.start) for e in unknown]) / scale
        sol = solver(x0=x0, p=p, lbg=lbg, ubg=ubg, lbx=lbw, ubx=ubw)
        if solver.stats()["success"]:
            break
    else:
        nan = math.nan
        return SteadyState(False, nan, nan, nan, nan, nan, (nan, nan), (nan,) * 4, "unknown")
    found = unknown.unpack(np.asarray(sol["x"]).ravel() * scale)
    x = model.x.pack({e.name: found.get(e.name, e.start) for e in model.x})
    y = model.y.unpack(model.f(x=x, u=np.zeros(model.u.size), z=model.z.pack(found), p=p)["y"])
    alpha = (y["alpha_f"], y["alpha_r"])
    Fz = tuple(y[f"Fz_{w}"] for w in WHEELS)
    beta, r, delta, ay = (found[name] for name in ("beta", "r", "delta", "ay"))
    limit = limit_reached(min(Fz), abs(delta), problem.vehicle.mass, problem.vehicle.max_steer)
    if limit is None:
        limit = "rear_grip" if abs(alpha[1]) >= abs(alpha[0]) else "front_grip"
    return SteadyState(True, ay, V * V / ay, beta, r, delta, alpha, Fz, limit, found)
