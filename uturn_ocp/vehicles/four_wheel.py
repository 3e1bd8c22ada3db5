"""Four-wheel model with steady lateral load transfer (rigid roll, no suspension dynamics)."""
from __future__ import annotations

import casadi as ca

from ..tyres import TyreModel
from .base import VehicleModel, assemble, slip_angles, static_loads, symbols


def load_transfer(ay, q):
    """(dF_zf, dF_zr): load gained by each outer (lost by each inner) tyre [N].

    dF_zf = lambda_f m a_y h / t_f, dF_zr = (1 - lambda_f) m a_y h / t_r; a_y > 0 is a left
    turn, so the right wheels are outer.
    """
    moment = q["m"] * ay * q["h"]
    return q["lambda_f"] * moment / q["tf"], (1 - q["lambda_f"]) * moment / q["tr"]


def wheel_loads(ay, q):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N] at lateral acceleration a_y."""
    Nf, Nr = static_loads(q)
    dFf, dFr = load_transfer(ay, q)
    return ca.vertcat(Nf - dFf, Nf + dFf, Nr - dFr, Nr + dFr)


def build(tyre: TyreModel) -> VehicleModel:
    x, u, z, p, q = symbols(tyre)
    alpha_f, alpha_r = slip_angles(x, q)
    Fz = wheel_loads(z[0], q)
    Fy = ca.vertcat(tyre.force(alpha_f, Fz[0], q), tyre.force(alpha_f, Fz[1], q),
                    tyre.force(alpha_r, Fz[2], q), tyre.force(alpha_r, Fz[3], q))
    return assemble("four_wheel", tyre, x, u, z, p, q, alpha_f, alpha_r, Fz, Fy)
