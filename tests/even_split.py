"""A test-only model (tests/test_architecture.py): the four-wheel model with the front share of
the lateral load transfer fixed at one half, whatever ``vehicle.load_transfer_front`` says.

It is the whole of what adding a model takes: this file and one ``registry.register`` call.
"""
from __future__ import annotations

import casadi as ca

from uturn_ocp.models.base import SLIP, WHEEL_LOAD, VehicleModel, constant_speed
from uturn_ocp.models.blocks import transferred_loads
from uturn_ocp.models.tyres import TyreModel

NAME = "four_wheel_even"


def wheel_forces(tyre: TyreModel, alpha, ay, q, x):
    Fz = transferred_loads(ay, {**q, "lambda_f": 0.5})
    return Fz, ca.vertcat(*tyre.forces(alpha, Fz, q))


def build(tyre: TyreModel) -> VehicleModel:
    return constant_speed(NAME, tyre, wheel_forces, (SLIP, WHEEL_LOAD))
