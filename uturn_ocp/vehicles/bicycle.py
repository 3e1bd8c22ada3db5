"""Single-track (bicycle) model: each axle's two tyres at their static load, no load transfer."""
from __future__ import annotations

import casadi as ca

from ..tyres import TyreModel
from .base import VehicleModel, assemble, slip_angles, static_loads, symbols


def build(tyre: TyreModel) -> VehicleModel:
    x, u, z, p, q = symbols(tyre)
    alpha_f, alpha_r = slip_angles(x, q)
    Nf, Nr = static_loads(q)
    Fz = ca.vertcat(Nf, Nf, Nr, Nr)
    Fyf_tyre, Fyr_tyre = tyre.force(alpha_f, Nf, q), tyre.force(alpha_r, Nr, q)
    Fy = ca.vertcat(Fyf_tyre, Fyf_tyre, Fyr_tyre, Fyr_tyre)
    return assemble("bicycle", tyre, x, u, z, p, q, alpha_f, alpha_r, Fz, Fy)
