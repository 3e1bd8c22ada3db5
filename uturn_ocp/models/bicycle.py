"""Single-track (bicycle) model: each axle's two tyres at their static load, no load transfer."""
from __future__ import annotations

import casadi as ca

from .base import SLIP, VehicleModel, constant_speed
from .blocks import static_loads
from .tyres import TyreModel


def wheel_forces(tyre: TyreModel, alpha_f, alpha_r, ay, q, x):
    """Static loads on every tyre; each axle's two tyres give the same force [N]."""
    Nf, Nr = static_loads(q)
    Fyf_tyre, Fyr_tyre = tyre.force(alpha_f, Nf, q), tyre.force(alpha_r, Nr, q)
    return ca.vertcat(Nf, Nf, Nr, Nr), ca.vertcat(Fyf_tyre, Fyf_tyre, Fyr_tyre, Fyr_tyre)


def build(tyre: TyreModel) -> VehicleModel:
    return constant_speed("bicycle", tyre, wheel_forces, (SLIP,))
