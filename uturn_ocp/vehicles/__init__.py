"""Vehicle models: ``build(name, tyre) -> VehicleModel``."""
from __future__ import annotations

from functools import lru_cache

from ..tyres import TyreModel
from . import bicycle, four_wheel
from .base import ALGEBRAICS, CONTROLS, STATES, WHEELS, VehicleModel

MODELS = {"bicycle": bicycle.build, "four_wheel": four_wheel.build}


@lru_cache(maxsize=None)
def build(name: str, tyre: TyreModel) -> VehicleModel:
    """The named model for this tyre structure (built once per process)."""
    return MODELS[name](tyre)


__all__ = ["build", "MODELS", "VehicleModel", "STATES", "CONTROLS", "ALGEBRAICS", "WHEELS"]
