"""Four-wheel model with steady lateral load transfer (rigid roll, no suspension dynamics)."""
from __future__ import annotations

import casadi as ca

from .base import SLIP, WHEEL_LOAD, VehicleModel, constant_speed
from .blocks import transferred_loads
from .tyres import TyreModel


def wheel_forces(tyre: TyreModel, alpha, ay, q, x):
    """Loads with the lateral transfer at a_y; each tyre's force at its own load and side
    [N]."""
    Fz = transferred_loads(ay, q)
    return Fz, ca.vertcat(*tyre.forces(alpha, Fz, q))


def build(tyre: TyreModel) -> VehicleModel:
    return constant_speed("four_wheel", tyre, wheel_forces, (SLIP, WHEEL_LOAD))
