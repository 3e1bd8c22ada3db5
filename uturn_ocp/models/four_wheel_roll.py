"""Four-wheel model with load transfer through the suspension: the sprung mass rolls.

The lateral load transfer is the quasi-static model's, but timed: the part through the roll
centres and the unsprung masses acts at once, the elastic part through the roll angle phi and
rate (springs, anti-roll bars, dampers: ``suspension.roll_load_transfer``), and phi follows a_y
through the roll equation (``suspension.roll_acceleration``). Each wheel's camber follows
its static camber and the roll (``suspension.cambers``) and gives the tyre's camber thrust
(``tyre.law.camber_stiffness``; the file's camber terms with a ``.tir``). In a steady turn it is the
quasi-static four-wheel model with the front share and CG height of ``suspension.roll_steady``.
docs/model.md §15 states the equations. The suspension comes from ``vehicle.suspension``.
"""
from __future__ import annotations

import casadi as ca

from .base import SLIP, WHEEL_LOAD, VehicleModel, constant_speed
from .blocks import WHEELS, static_loads, wheel_loads
from .layout import Entry, Layout
from .suspension import (PARAMS, cambers, roll_acceleration, roll_load_transfer,
                         roll_transfer_parts)
from .tyres import TyreModel

STATES = Layout.of(
    Entry("phi", "rad", "roll angle of the sprung mass (> 0: towards the right)", nominal=0.02),
    Entry("phi_rate", "rad/s", "roll rate of the sprung mass", nominal=0.2),
)
"""The roll states, after the planar chassis' (each 0 at the start of a run)."""


def loads(ay, x, q):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N]: the static loads with the timed lateral transfer."""
    return wheel_loads(*static_loads(q), *roll_load_transfer(x["phi"], x["phi_rate"], ay, q))


def wheel_forces(tyre: TyreModel, alpha, ay, q, x):
    """Loads through the suspension; each tyre's force at its own load, camber and side [N]."""
    Fz = loads(ay, x, q)
    return Fz, ca.vertcat(*tyre.forces(alpha, Fz, q, cambers(x["phi"], q)))


def rates(x, ay, q) -> dict:
    return {"phi": x["phi_rate"], "phi_rate": roll_acceleration(x["phi"], x["phi_rate"], ay, q)}


OUTPUTS = Layout.of(
    Entry("dFz_front", "N", "lateral load transfer per front tyre, outer gains"),
    Entry("dFz_rear", "N", "lateral load transfer per rear tyre, outer gains"),
    Entry("dFz_elastic_front", "N", "its elastic part, through the roll (K_f phi + C_f phi')/t_f"),
    Entry("dFz_elastic_rear", "N", "its elastic part at the rear (K_r phi + C_r phi')/t_r"),
    *(Entry(f"gamma_{w}", "rad", f"camber to the road, {w} wheel (> 0: top to the left)")
      for w in WHEELS),
)
"""What the suspension does with the load, per axle (the rest of each transfer, its geometric
part through the roll centre and the unsprung mass, acts at once), and the cambers."""


def transfer(x, ay, q) -> dict:
    """The OUTPUTS: each axle's transfer per tyre and its elastic part [N], each wheel's
    camber [rad]."""
    (geo_f, el_f), (geo_r, el_r) = roll_transfer_parts(x["phi"], x["phi_rate"], ay, q)
    gamma = dict(zip((f"gamma_{w}" for w in WHEELS), cambers(x["phi"], q)))
    return {**gamma, "dFz_front": geo_f + el_f, "dFz_rear": geo_r + el_r,
            "dFz_elastic_front": el_f, "dFz_elastic_rear": el_r}


def build(tyre: TyreModel) -> VehicleModel:
    return constant_speed("four_wheel_roll", tyre, wheel_forces, (SLIP, WHEEL_LOAD), STATES,
                          rates, PARAMS, OUTPUTS, transfer)
