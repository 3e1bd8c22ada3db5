"""The paper's arithmetic and its fixed-input simulations, computed with our own blocks.

*Simulation and Discussion of Vehicle U-turn Trajectory based on Four-wheel Model with Weight
Transfer* gives a per-wheel weight transfer at 1.2 g (470 N / 717 N, "940 N and 1434 N" per
axle) and simulates both models under a fixed steering input (its Figs 7-10). Here: the h/t
ratio each figure implies and the transfer our ``models.blocks.lateral_load_transfer`` gives
for it; the axle grip lost to a transfer on a grip curve; and both models re-integrated
(``integrate.simulate``) under the same ramp-and-hold steer. ``scripts/reproduce_paper.py`` adds
the optimal turns, writes paper.json and the figures; docs/paper.md reads the numbers.
"""
from __future__ import annotations

import numpy as np

from ..models import PAIR, G, TyreModel, build
from ..models.blocks import lateral_load_transfer, static_loads
from ..models.tyres import linear_load_sensitivity
from . import integrate

PAPER = {"mass": 400.0, "weight_front": 0.42, "speed": 10.0, "ay_g": 1.2,
         "transfer_per_wheel": (470.0, 717.0), "transfer_per_axle": (940.0, 1434.0),
         "grip_loss_per_axle": (80.0, 80.0), "radius_1p2g": 8.495,
         "radius_fixed_input": {"bicycle": 16.999, "four_wheel": 17.309}}
"""The paper's own numbers [kg, -, m/s, g, N, N, N, m, m]."""

STEER_RAMP = 0.2
"""Time over which the fixed steering input is ramped in [s]."""
FIXED_INPUTS = (0.09, 0.21)
"""Held road-wheel angles [rad]: ~0.6 g, the paper's level; and the bicycle at 1.43 g."""
SIM_TIME = 2.8
"""Length of the fixed-input simulations [s]."""


# --- 1. weight transfer and grip loss ------------------------------------------------------

def implied_h_over_t(transfer_per_wheel: float, axle_mass: float, ay: float) -> float:
    """h/t [-] that makes m_axle a_y h / t equal the given per-wheel transfer [N]."""
    return transfer_per_wheel / (axle_mass * ay)


def transfer(mass: float, weight_front: float, ay: float, h_over_t: tuple) -> tuple:
    """Per-wheel transfer (front, rear) [N] from our ``lateral_load_transfer`` with the split
    lambda_f = w_f (each axle carries its own mass) and h/t per axle (h = ratio, t = 1 m)."""
    front = lateral_load_transfer(ay, {"m": mass, "h": h_over_t[0], "tf": 1.0, "tr": 1.0,
                               "lambda_f": weight_front})[0]
    rear = lateral_load_transfer(ay, {"m": mass, "h": h_over_t[1], "tf": 1.0, "tr": 1.0,
                              "lambda_f": weight_front})[1]
    return float(front), float(rear)


def grip_loss(grip, static: float, dF: float) -> float:
    """Axle grip lost to a transfer dF [N]: 2 D(N) - D(N + dF) - D(N - dF) [N]."""
    return float(2 * grip(static) - grip(static + dF) - grip(static - dF))


def arithmetic(problem) -> dict:
    v, g = problem.vehicle, problem.tyre.grip
    m, wf, ay = PAPER["mass"], PAPER["weight_front"], PAPER["ay_g"] * G
    axle_mass = (wf * m, (1 - wf) * m)
    ratios = tuple(implied_h_over_t(dF, ma, ay)
                   for dF, ma in zip(PAPER["transfer_per_wheel"], axle_mass))
    ours_ratio = (v.cg_height / v.track_front, v.cg_height / v.track_rear)
    static = tuple(float(s) for s in static_loads({"m": m, "wf": wf}))

    def D(Fz):
        return linear_load_sensitivity(Fz, g.mu_nom, g.k_mu, g.fz_nom)

    out = {"static_load_per_wheel": static, "radius_at_1p2g": PAPER["speed"] ** 2 / ay,
           "implied_h_over_t": ratios, "our_h_over_t": ours_ratio}
    for key, hr in (("paper", ratios), ("ours", ours_ratio)):
        dF = transfer(m, wf, ay, hr)
        losses = tuple(grip_loss(D, N, d) for N, d in zip(static, dF))
        out[key] = {"transfer_per_wheel": dF, "transfer_per_axle": tuple(2 * d for d in dF),
                    "grip_loss_per_axle": losses,
                    "grip_loss_fraction": tuple(loss / (2 * D(N))
                                                for loss, N in zip(losses, static))}
    out["paper_fixed_input_ay_g"] = {k: PAPER["speed"] ** 2 / R / G
                                     for k, R in PAPER["radius_fixed_input"].items()}
    return out


# --- 2. the same fixed steering input on both models ------------------------------------------

def steer_input(delta: float, duration: float, step: float = 0.05):
    """Mesh [s] and steer rates [rad/s]: a ramp to ``delta`` over STEER_RAMP, then held."""
    mesh = np.r_[0.0, np.arange(STEER_RAMP, duration + 1e-9, step)]
    rates = np.zeros(mesh.size - 1)
    rates[0] = delta / STEER_RAMP
    return mesh, rates


def fixed_input(problem, delta: float, duration: float = SIM_TIME) -> dict:
    """Both models (``models.PAIR``) under the same fixed input: {model: integrate.Simulation}."""
    tyre = TyreModel.of(problem.tyre)
    mesh, rates = steer_input(delta, duration)
    out = {}
    for name in PAIR:
        model = build(name, tyre)
        out[name] = integrate.simulate(model, model.param_values(problem), mesh,
                                       {"delta_rate": rates}, substeps=5)
    return out


def slip_angles(sim: integrate.Simulation) -> np.ndarray:
    """(n, 2): the front and rear axle slip angles of a simulation [rad]."""
    return np.column_stack([sim["alpha_f"], sim["alpha_r"]])


def slip_limit(problem) -> float:
    """The tyre's slip bound [rad] (the magic formula's peak, or Dugoff's slip_limit)."""
    tyre = TyreModel.of(problem.tyre)
    return float(tyre.slip_limit(tyre.params.unpack(tyre.params.values(problem))))


def summarise(sim: integrate.Simulation, slip_limit: float, speed: float) -> dict:
    """End-of-run chi [rad], radius V^2/a_y at the end [m], peak |alpha| [rad] and the time
    the slip limit is first exceeded [s] (None: never)."""
    alpha = slip_angles(sim)
    over = np.flatnonzero(np.abs(alpha).max(axis=1) > slip_limit)
    return {"t_end": float(sim.t[-1]), "chi_end": float(sim.course_angle[-1]),
            "ay_end_g": float(sim["ay"][-1] / G), "radius_end": float(speed ** 2 / sim["ay"][-1]),
            "max_abs_alpha": float(np.abs(alpha).max()),
            "slip_limit_exceeded_at": float(sim.t[over[0]]) if over.size else None,
            "integrated": sim.success, "message": sim.message}
