"""What both vehicle models share: the state layout, the parameter vector and the chassis.

States x = (x, y, psi, beta, r, delta) [m, m, rad, rad, rad/s, rad], control u = (delta_rate,)
[rad/s], algebraic z = (ay,) [m/s^2]. The model Function is
``f(x, u, z, p) -> (xdot, alg, alpha, Fz, Fy, D, ay)`` with ``alg == 0`` defining ay.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..tyres import TyreModel

G = 9.81
STATES = ("x", "y", "psi", "beta", "r", "delta")
CONTROLS = ("delta_rate",)
ALGEBRAICS = ("ay",)
WHEELS = ("fl", "fr", "rl", "rr")
VEHICLE_PARAMS = ("m", "Iz", "L", "wf", "h", "tf", "tr", "lambda_f", "V")
OUTPUTS = ("xdot", "alg", "alpha", "Fz", "Fy", "D", "ay")


@dataclass(frozen=True)
class VehicleModel:
    """A built model: its name, the named CasADi Function and its parameter layout."""

    name: str
    f: ca.Function
    tyre: TyreModel

    @property
    def param_names(self) -> tuple[str, ...]:
        return VEHICLE_PARAMS + self.tyre.param_names

    def param_values(self, problem) -> np.ndarray:
        """The numeric parameter vector p of ``problem``, in ``param_names`` order."""
        v = problem.vehicle
        vehicle = [v.mass, v.yaw_inertia, v.wheelbase, v.weight_front, v.cg_height,
                   v.track_front, v.track_rear, v.lambda_f, problem.manoeuvre.speed]
        return np.array(vehicle + self.tyre.values(problem.tyre), dtype=float)


def symbols(tyre: TyreModel):
    """Fresh SX symbols (x, u, z, p) and the parameter dict q: name -> element of p."""
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(CONTROLS))
    z = ca.SX.sym("z", len(ALGEBRAICS))
    names = VEHICLE_PARAMS + tyre.param_names
    p = ca.SX.sym("p", len(names))
    q = {n: p[i] for i, n in enumerate(names)}
    return x, u, z, p, q


def cg_distances(q):
    """(a, b): CG to front and rear axle [m] from L and w_f."""
    return (1 - q["wf"]) * q["L"], q["wf"] * q["L"]


def static_loads(q):
    """(F_zf0, F_zr0): static load of one front and one rear tyre [N]."""
    m_g = q["m"] * G
    return q["wf"] * m_g / 2, (1 - q["wf"]) * m_g / 2


def slip_angles(x, q):
    """Axle slip angles (alpha_f, alpha_r) [rad] of the single-track kinematics."""
    beta, r, delta = x[3], x[4], x[5]
    V = q["V"]
    a, b = cg_distances(q)
    alpha_f = delta - ca.atan2(V * ca.sin(beta) + a * r, V * ca.cos(beta))
    alpha_r = -ca.atan2(V * ca.sin(beta) - b * r, V * ca.cos(beta))
    return alpha_f, alpha_r


def lateral_acceleration(x, Fyf, Fyr, q):
    """a_y = (F_yf cos delta + F_yr) / m [m/s^2]."""
    return (Fyf * ca.cos(x[5]) + Fyr) / q["m"]


def chassis(x, u, Fyf, Fyr, q):
    """State derivative of the constant-speed planar rigid body [SI]."""
    psi, beta, r, delta = x[2], x[3], x[4], x[5]
    V = q["V"]
    a, b = cg_distances(q)
    course = psi + beta
    return ca.vertcat(
        V * ca.cos(course),
        V * ca.sin(course),
        r,
        lateral_acceleration(x, Fyf, Fyr, q) / V - r,
        (a * Fyf * ca.cos(delta) - b * Fyr) / q["Iz"],
        u[0],
    )


def assemble(name, tyre, x, u, z, p, q, alpha_f, alpha_r, Fz, Fy) -> VehicleModel:
    """Chassis on top of the four tyre forces; the algebraic residual closes the a_y loop."""
    Fyf, Fyr = Fy[0] + Fy[1], Fy[2] + Fy[3]
    xdot = chassis(x, u, Fyf, Fyr, q)
    alg = z[0] - lateral_acceleration(x, Fyf, Fyr, q)
    D = ca.vertcat(*[tyre.grip(Fz[i], q) for i in range(4)])
    f = ca.Function(name, [x, u, z, p],
                    [xdot, alg, ca.vertcat(alpha_f, alpha_r), Fz, Fy, D, z[0]],
                    ["x", "u", "z", "p"], list(OUTPUTS))
    assert not f.has_free()
    return VehicleModel(name, f, tyre)
