"""A test-only model with a state of its own (tests/test_architecture.py): the four-wheel model
whose lateral load transfer follows a_y through a first-order lag, a crude stand-in for the
timing the suspension gives it. Its state a_t, the lateral acceleration the loads see, obeys
da_t/dt = (a_y - a_t) / tau.

It is the whole of what adding a model with its own state takes: this file (the state declared
with its nominal scale and start value, its rate, its parameter) and one ``registry.register``
call. No manoeuvre, steady state or start names a_t.
"""
from __future__ import annotations

import casadi as ca

from uturn_ocp.models.base import SLIP, WHEEL_LOAD, VehicleModel, constant_speed
from uturn_ocp.models.blocks import G, transferred_loads
from uturn_ocp.models.layout import Entry, Layout
from uturn_ocp.models.tyres import TyreModel

NAME = "four_wheel_lagged"
STATES = Layout.of(Entry("a_t", "m/s^2", "lateral acceleration the load transfer follows",
                         nominal=G))


def params(tau: float) -> Layout:
    return Layout.of(Entry("tau_t", "s", "time constant of the load transfer",
                           derive=lambda problem: tau))


def wheel_forces(tyre: TyreModel, alpha, ay, q, x):
    Fz = transferred_loads(x["a_t"], q)
    return Fz, ca.vertcat(*tyre.forces(alpha, Fz, q))


def rates(x, ay, q) -> dict:
    return {"a_t": (ay - x["a_t"]) / q["tau_t"]}


def builder(name: str, tau: float):
    """``build(tyre)`` of the model ``name`` with time constant ``tau`` [s] (one name per
    time constant: a build is cached by its model's name)."""
    def build(tyre: TyreModel) -> VehicleModel:
        return constant_speed(name, tyre, wheel_forces, (SLIP, WHEEL_LOAD), STATES, rates,
                              params(tau))
    return build
