"""Vehicle models: ``build(name, tyre) -> VehicleModel``."""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from ..tyres import TyreModel
from . import bicycle, four_wheel
from .base import ALGEBRAICS, CONTROLS, STATES, WHEELS, VehicleModel

MODELS = {"bicycle": bicycle.build, "four_wheel": four_wheel.build}


@lru_cache(maxsize=None)
def build(name: str, tyre: TyreModel) -> VehicleModel:
    """The named model for this tyre structure (built once per process)."""
    return MODELS[name](tyre)


@lru_cache(maxsize=None)
def ay_solver(model: VehicleModel) -> ca.Function:
    """Newton's method on the algebraic a_y loop: ``(a_y guess, [x, u, p]) -> a_y`` [m/s^2]
    with ``alg(x, u, a_y, p) = 0``, for states where a_y is not known (built once per model)."""
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(CONTROLS))
    z = ca.SX.sym("z", len(ALGEBRAICS))
    p = ca.SX.sym("p", model.f.size1_in(3))
    residual = model.f(x=x, u=u, z=z, p=p)["alg"]
    return ca.rootfinder("ay_loop", "newton",
                         ca.Function("alg", [z, ca.vertcat(x, u, p)], [residual]))


__all__ = ["build", "ay_solver", "MODELS", "VehicleModel", "STATES", "CONTROLS", "ALGEBRAICS", "WHEELS"]
