"""Free-speed four-wheel model with the load transfer timed by the suspension: the sprung mass
rolls and pitches.

The loads are ``four_wheel_free``'s, but timed: the lateral transfer as ``four_wheel_roll``'s
(the roll centres and the unsprung masses at once, the springs, bars and dampers through the
roll angle phi and its rate: ``suspension.roll_load_transfer``), the longitudinal transfer
through the pitch angle theta (ISO: > 0 nose down) and its rate (the unsprung masses, the
anti-dive and anti-squat links and the aerodynamic moment at once, the springs and dampers'
couple about their elastic centre through the pitch: ``suspension.pitch_load_transfer``); phi
follows a_y (``suspension.roll_acceleration``), theta follows a_x
(``suspension.pitch_acceleration``). In a steady state it is the quasi-static four-wheel model
with the roll's steady split and CG height (``suspension.steady_loads``, which the steady
circle takes; it leaves the camber out). Each wheel's camber follows its static camber and the
roll as in ``four_wheel_roll`` (``suspension.cambers``). The suspension comes from
``vehicle.suspension``.
"""
from __future__ import annotations

from .base import VehicleModel
from .free_speed import free_speed
from .layout import Entry, Layout
from .suspension import (PARAMS, PITCH_PARAMS, anti_fraction, cambers, pitch_acceleration,
                         roll_acceleration, steady_loads, timed_loads)
from .tyres import TyreModel

STATES = Layout.of(
    Entry("phi", "rad", "roll angle of the sprung mass (> 0: towards the right)", nominal=0.02),
    Entry("phi_rate", "rad/s", "roll rate of the sprung mass", nominal=0.2),
    Entry("theta", "rad", "pitch angle of the sprung mass (> 0: nose down)", nominal=0.01),
    Entry("theta_rate", "rad/s", "pitch rate of the sprung mass", nominal=0.1),
)
"""The suspension's states, after the chassis' (each 0, settled, at an entry line)."""


def rates(x, ax, ay, q) -> dict:
    """The time derivatives of the roll and pitch states [SI]."""
    anti = anti_fraction(x["F_drive"], x["F_brake"], q)
    return {"phi": x["phi_rate"], "phi_rate": roll_acceleration(x["phi"], x["phi_rate"], ay, q),
            "theta": x["theta_rate"],
            "theta_rate": pitch_acceleration(x["theta"], x["theta_rate"], ax, anti, q)}


def wheel_cambers(x, q):
    """Each wheel's camber from its static camber and the roll (``suspension.cambers``)."""
    return cambers(x["phi"], q)


def build(tyre: TyreModel) -> VehicleModel:
    return free_speed("four_wheel_roll_free", tyre, lateral=True, states=STATES, rates=rates,
                      params=PARAMS + PITCH_PARAMS, loads=timed_loads,
                      traits={"steady_loads": steady_loads}, cambers=wheel_cambers)
