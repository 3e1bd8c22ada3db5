"""The one list of vehicle models: the command line's ``--model`` choices, the result tables,
CSV files and figures all follow from it.

Adding a model is one file with ``build(tyre) -> VehicleModel`` and one :func:`register` call
(the bundled models are registered below).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..config.errors import ArgumentError
from ..config.schema import value_at
from . import (bicycle, bicycle_free, four_wheel, four_wheel_free, four_wheel_roll,
               four_wheel_roll_free, point_mass)
from .base import VehicleModel
from .tyres import TyreModel


@dataclass(frozen=True)
class ModelInfo:
    """A registered model: its builder, and how reports name and draw it."""

    name: str
    build: Callable[[TyreModel], VehicleModel]
    label: str
    colour: str
    description: str
    speed: str = "constant"
    """constant: the paper's constant-speed chassis (the ``uturn``); free: speed a state, in
    road coordinates (the free-speed manoeuvres)."""
    requires: tuple[str, ...] = ()
    """The optional problem sections it reads (``vehicle.suspension``): a problem without
    them is refused for this model (:func:`check_requires`)."""


_MODELS: dict[str, ModelInfo] = {}
_BUILT: dict[tuple, VehicleModel] = {}

PAIR = ("bicycle", "four_wheel")
"""The paper's comparison: the models ``--model both`` solves; the radius ratio is the second's
R_eff over the first's."""
FREE_PAIR = ("bicycle_free", "four_wheel_free")
"""The same comparison at free speed: what ``--model both`` solves for a free-speed manoeuvre."""
BUNDLED = PAIR + FREE_PAIR + ("four_wheel_roll", "four_wheel_roll_free", "point_mass_free")


def register(name: str, build: Callable[[TyreModel], VehicleModel], label: str, colour: str,
             description: str = "", speed: str = "constant",
             requires: tuple[str, ...] = ()) -> ModelInfo:
    """Add (or replace) a model under ``name`` (``speed``: constant or free; ``requires``:
    the optional sections it reads)."""
    info = ModelInfo(name, build, label, colour, description, speed, tuple(requires))
    _MODELS[name] = info
    return info


def unregister(name: str) -> None:
    """Remove a model added by :func:`register` (the bundled pair stays)."""
    if name in BUNDLED:
        raise ArgumentError("name", name, f"the bundled models {BUNDLED} cannot be removed")
    _MODELS.pop(name, None)


def names() -> tuple[str, ...]:
    """Every registered model, in registration order."""
    return tuple(_MODELS)


def pair(speed: str) -> tuple[str, str]:
    """The bicycle/four-wheel pair of a manoeuvre's kind (``speed`` constant or free)."""
    return FREE_PAIR if speed == "free" else PAIR


def defaults(speed: str, problem) -> tuple[str, ...]:
    """The models ``--model both`` solves: the pair of the manoeuvre's kind, then every
    bundled model of that kind whose optional sections (``requires``) the problem gives
    (the roll model when there is a ``vehicle.suspension``)."""
    more = tuple(n for n in BUNDLED if n not in pair(speed) and _MODELS[n].speed == speed
                 and _MODELS[n].requires and not _missing(n, problem))
    return pair(speed) + more


def _missing(name: str, problem) -> list[str]:
    """The optional sections model ``name`` reads that ``problem`` does not have."""
    return [key for key in info(name).requires if value_at(problem, key) is None]


def check_speed(name: str, speed: str, manoeuvre: str) -> None:
    """An ArgumentError unless model ``name`` is of the kind the manoeuvre needs."""
    if info(name).speed != speed:
        fitting = [n for n in names() if _MODELS[n].speed == speed]
        raise ArgumentError("model", name, f"manoeuvre {manoeuvre!r} needs a model of "
                            f"{speed} speed: one of {tuple(fitting)}")


def check_requires(name: str, problem) -> None:
    """An ArgumentError unless ``problem`` has every section model ``name`` reads."""
    missing = _missing(name, problem)
    if missing:
        raise ArgumentError("model", name, f"needs the problem's {missing[0]} section, which "
                            f"{problem.name!r} does not have ({info(name).description})")


def info(name: str) -> ModelInfo:
    """The registry entry of ``name``; an ArgumentError naming the choices otherwise."""
    try:
        return _MODELS[name]
    except KeyError:
        raise ArgumentError("model", name, f"must be one of {names()}") from None


def build(name: str, tyre: TyreModel) -> VehicleModel:
    """The named model for this tyre structure (built once per process and builder)."""
    entry = info(name)
    key = (entry, tyre)
    if key not in _BUILT:
        _BUILT[key] = entry.build(tyre)
    return _BUILT[key]


register("bicycle", bicycle.build, "bicycle", "tab:blue",
         "single track: each axle's tyres at their static load")
register("four_wheel", four_wheel.build, "four-wheel", "tab:orange",
         "four tyres with steady lateral load transfer")
register("four_wheel_roll", four_wheel_roll.build, "four-wheel, roll", "tab:green",
         "four tyres with the lateral load transfer timed by the suspension's roll",
         requires=("vehicle.suspension",))
register("bicycle_free", bicycle_free.build, "bicycle", "tab:blue",
         "free speed, single track: longitudinal transfer and downforce, no lateral transfer",
         speed="free")
register("four_wheel_free", four_wheel_free.build, "four-wheel", "tab:orange",
         "free speed, four tyres: longitudinal and lateral transfer, downforce", speed="free")
register("four_wheel_roll_free", four_wheel_roll_free.build, "four-wheel, roll", "tab:green",
         "free speed, four tyres with the load transfer timed by the suspension's roll and pitch",
         speed="free", requires=("vehicle.suspension",))
register("point_mass_free", point_mass.build, "point mass", "tab:gray",
         "free speed: a point mass with the car's peak grip (a lower bound on the time)",
         speed="free")
