"""The steady free-speed circle: the largest speed V_ss(R) at which a car holds a circle of
radius R with drag and rolling resistance balanced by the drive force, every tyre within its
combined grip (the friction ellipse, or the combined-slip magic formula with the slip ratios
as further unknowns): the skidpad's oracle, and the scales of the free-speed manoeuvres.

The equilibrium is written here from the forces, not through the model's state derivatives:
along the path F_X cos beta + F_Y sin beta = 0 (body forces, resistance included), normal to
it -F_X sin beta + F_Y cos beta = m V^2 / R, yaw moment 0, r = V / R, a_x = F_X / m and
a_y = F_Y / m closing the load loop. It shares only the loads (``blocks``) and the tyre
forces (``free_speed.tyre_forces``) with the free-speed models. A model whose loads have
states of their own declares its steady loads in closed form (``traits["steady_loads"]``,
``(ax, ay, V, beta, q) -> Fz``: the suspension's, ``suspension.steady_loads``), so the circle
stays written from the forces.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from .base import TYRES, VehicleModel, slip_rows
from .blocks import G, free_speed_loads, slip_angles, wheel_shares
from .free_speed import STABLE_MARGIN, SLIP_RATIOS, body_forces, stable_side_rows, tyre_forces
from .layout import Entry, Layout

UNKNOWNS = Layout.of(Entry("V", "m/s"), Entry("beta", "rad"), Entry("delta", "rad"),
                     Entry("F_drive", "N"), Entry("ax", "m/s^2"), Entry("ay", "m/s^2"))
"""The steady circle's unknowns."""
_SCALE = {"V": 10.0, "beta": 0.05, "delta": 0.2, "F_drive": 1000.0, "ax": G, "ay": G}


@dataclass(frozen=True)
class SteadyCircle:
    """The steady circle of radius ``radius`` [m] at its largest speed ``V`` [m/s]."""

    success: bool
    radius: float
    V: float
    beta: float
    delta: float
    F_drive: float
    ax: float
    ay: float
    Fz: tuple
    limited_by: str

    @property
    def lap_time(self) -> float:
        """2 pi R / V [s]."""
        return 2 * math.pi * self.radius / self.V if self.success else math.nan


def _forces(model: VehicleModel, v: dict, q: dict, R):
    """Tyre forces, loads, slip angles, slip-ratio residuals and body force sums of the circle
    ``v``."""
    V, beta, delta = v["V"], v["beta"], v["delta"]
    steady_loads = model.traits.get("steady_loads")
    Fz = (steady_loads(v["ax"], v["ay"], V, beta, q) if steady_loads is not None
          else free_speed_loads(v["ax"], v["ay"], V, beta, q, model.traits.get("lateral", False)))
    alpha_f, alpha_r = slip_angles({"beta": beta, "r": V / R, "delta": delta}, {**q, "V": V})
    tyre = model.tyre
    Fx = wheel_shares(q["drive_front"]) * v["F_drive"]
    slip_ratios = [v[e.name] for e in SLIP_RATIOS if e.name in v]
    Fy, residual = tyre_forces(tyre, [alpha_f, alpha_f, alpha_r, alpha_r], Fz, Fx,
                               slip_ratios, q)
    D = ca.vertcat(*[tyre.grip(Fz[i], q) for i in range(4)])
    FX, FY, Mz = body_forces(delta, beta, V, Fx, Fy, q)
    return dict(Fz=Fz, Fx=Fx, Fy=Fy, D=D, FX=FX, FY=FY, Mz=Mz, residual=residual,
                alpha=(alpha_f, alpha_f, alpha_r, alpha_r))


def _unknowns(model: VehicleModel) -> Layout:
    """UNKNOWNS, and the slip ratios with a combined-slip model that has them (the
    combined-slip magic formula)."""
    return UNKNOWNS + SLIP_RATIOS if model.tyre.combined.slip_ratios else UNKNOWNS


def _scales(unknowns: Layout, q: dict) -> dict:
    """The scale of each unknown (a slip ratio's is kappa_peak; ``q`` symbolic or numeric)."""
    return {**_SCALE, **{e.name: q["kappa_peak"] for e in SLIP_RATIOS
                         if e.name in unknowns.names}}


@lru_cache(maxsize=None)
def _solver(model: VehicleModel):
    """(IPOPT solver, lbg, ubg, {block name: slice of g}) of the fastest circle."""
    unknowns = _unknowns(model)
    w = ca.SX.sym("w", unknowns.size)
    p, q = model.p.symbols("p")
    scale = _scales(unknowns, q)
    v = {name: w[i] * scale[name] for i, name in enumerate(unknowns.names)}
    R = ca.SX.sym("R")
    f = _forces(model, v, q, R)
    m, V, beta = q["m"], v["V"], v["beta"]
    mg = m * G
    lam = q["mu_ratio"]
    equilibrium = ca.vertcat((v["ax"] - f["FX"] / m) / G, (v["ay"] - f["FY"] / m) / G,
                             (f["FX"] * ca.cos(beta) + f["FY"] * ca.sin(beta)) / mg,
                             (f["FY"] * ca.cos(beta) - f["FX"] * ca.sin(beta)
                              - m * V * V / R) / mg,
                             f["Mz"] / (mg * q["L"]))
    blocks = [("equilibrium", equilibrium, 0.0, 0.0)]
    if unknowns is UNKNOWNS:  # the friction ellipse
        blocks.append(("grip", (f["Fx"] ** 2 + lam ** 2 * (f["Fy"] ** 2 - f["D"] ** 2))
                       / (lam * mg / 4) ** 2, -np.inf, 0.0))
    else:  # F_x = G_xa F_x0(kappa) at every tyre; |kappa| <= kappa_peak by the bounds on w
        blocks.append(("slip_ratio", f["residual"] / (lam * mg / 4), 0.0, 0.0))
        if model.tyre.combined.stable_side:  # and each on the stable side of its curve
            index = [unknowns.index(e.name) for e in SLIP_RATIOS]
            rows = stable_side_rows(model.tyre, f["residual"], [w[i] for i in index], f["Fz"],
                                    q, [scale[e.name] for e in SLIP_RATIOS])[0]
            blocks.append(("stable_side", rows, STABLE_MARGIN, np.inf))
    slip, slip_h, _ = slip_rows(model.tyre, f["alpha"], f["Fz"], q)
    front = sum(part in ("front axle",) + TYRES[:2] for part in slip.parts)
    blocks += [("slip_front", slip_h[:front], -1.0, 1.0),
               ("slip_rear", slip_h[front:], -1.0, 1.0),
               ("load", f["Fz"] / mg, 0.0, np.inf),
               ("power", v["F_drive"] * V / q["P_max"], -np.inf, 1.0),
               ("drive", v["F_drive"] / q["F_drive_max"], 0.0, 1.0),
               ("steer", v["delta"] / q["delta_max"], -1.0, 1.0)]
    rows, start = {}, 0
    for name, expr, _, _ in blocks:
        rows[name] = slice(start, start + expr.numel())
        start += expr.numel()
    g = ca.vertcat(*[expr for _, expr, _, _ in blocks])
    lbg = np.concatenate([np.full(expr.numel(), lo) for _, expr, lo, _ in blocks])
    ubg = np.concatenate([np.full(expr.numel(), hi) for _, expr, _, hi in blocks])
    nlp = {"x": w, "p": ca.vertcat(p, R), "f": -w[0], "g": g}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12}
    return ca.nlpsol(f"steady_circle_{model.name}", "ipopt", nlp, opts), lbg, ubg, rows


def steady_circle(problem, model: VehicleModel, radius: float) -> SteadyCircle:
    """The fastest steady circle of CG radius ``radius`` [m] (left turn) of a free-speed
    ``model``; ``success`` False (nan values) if IPOPT finds none."""
    solver, lbg, ubg, rows = _solver(model)
    unknowns = _unknowns(model)
    p = model.param_values(problem)
    q = model.p.unpack(p)
    Nf = q["wf"] * q["m"] * G / 2
    mu = float(model.tyre.grip(Nf, q)) / Nf
    # |kappa| <= kappa_peak as bounds on the scaled slip ratios (the rest in g)
    lbw = np.array([-1.0 if n in SLIP_RATIOS.names else -np.inf for n in unknowns.names])
    for level in (0.8, 0.4):
        V0 = math.sqrt(level * mu * G * radius)
        x0 = {"V": V0, "beta": 0.0, "delta": min(q["L"] / radius, 0.5 * q["delta_max"]),
              "F_drive": 0.02 * q["m"] * G, "ax": 0.0, "ay": V0 * V0 / radius}
        w0 = np.array([x0[n] / _SCALE[n] if n in x0 else 0.0 for n in unknowns.names])
        sol = solver(x0=w0, p=np.r_[p, radius], lbg=lbg, ubg=ubg, lbx=lbw, ubx=-lbw)
        if solver.stats()["success"]:
            break
    else:
        nan = math.nan
        return SteadyCircle(False, radius, nan, nan, nan, nan, nan, nan, (nan,) * 4, "unknown")
    w = np.asarray(sol["x"]).ravel()
    scale = _scales(unknowns, q)
    v = {name: float(w[i] * scale[name]) for i, name in enumerate(unknowns.names)}
    g = np.asarray(sol["g"]).ravel()
    Fz = tuple(float(val) for val in np.asarray(_forces(model, v, q, radius)["Fz"]).ravel())
    return SteadyCircle(True, radius, v["V"], v["beta"], v["delta"], v["F_drive"], v["ax"],
                        v["ay"], Fz, _limit({k: g[s] for k, s in rows.items()}))


def _limit(g: dict) -> str:
    """What holds the circle's speed: steer, a lifted wheel, power, or the grip of an axle
    (the larger friction-ellipse value of its tyres; with the combined-slip magic formula,
    the larger slip-angle use |alpha| / alpha_lim)."""
    tol = 1e-5
    if abs(g["steer"][0]) >= 1 - tol:
        return "steer_limit"
    if np.min(g["load"]) <= tol:
        return "wheel_lift"
    if g["power"][0] >= 1 - tol:
        return "power"
    if "grip" in g:
        front, rear = max(g["grip"][:2]), max(g["grip"][2:])
    else:
        front, rear = max(abs(g["slip_front"])), max(abs(g["slip_rear"]))
    return "front_grip" if front >= rear else "rear_grip"
