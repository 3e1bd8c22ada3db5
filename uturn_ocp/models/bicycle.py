"""Single-track (bicycle) model: each axle's two tyres at their static load, no load transfer."""
from __future__ import annotations

import casadi as ca

from .base import SLIP, VehicleModel, constant_speed
from .blocks import static_loads
from .tyres import TyreModel


def wheel_forces(tyre: TyreModel, alpha, ay, q, x):
    """Static loads on every tyre; an axle's two tyres give the same force [N] where they see
    the same slip (each its own: a handed tyre's, a transient slip's; ``TyreModel.forces``)."""
    Nf, Nr = static_loads(q)
    Fz = (Nf, Nf, Nr, Nr)
    return ca.vertcat(*Fz), ca.vertcat(*tyre.forces(alpha, Fz, q))


def build(tyre: TyreModel) -> VehicleModel:
    return constant_speed("bicycle", tyre, wheel_forces, (SLIP,))
