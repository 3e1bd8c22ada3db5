"""An FS-style slalom at free speed: cones on a straight line at a given pitch, passed on
alternate sides, minimum time from the entry line to the exit line.

The road is straight, ``road.width`` wide, its centre line through the cones. At cone i (at
``first`` + i ``pitch``, i = 0 .. ``cones`` - 1) the CG must be ``offset`` beside it, on
alternate sides: n <= -offset for even i, n >= offset for odd i (``offset`` null: the car's
footprint, half its width, plus the cone's base radius CONE_RADIUS, so that the car just
clears the cone). Elsewhere the footprint stays on the road. These are road data like a
lane change's: the room left and right of the centre line, at each cone from GATE before its
line (the last point of the interval ending there, the mesh having a node on every cone).
With ``offset: 0`` a straight line along the cones passes every gate: the oracle is the
straight run. The start weaves through the gates on a cosine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from ..config.errors import ProblemError
from ..config.manoeuvres import EntrySpeed, _Entry
from ..config.schema import Problem
from ..models.road import Straight
from .free_speed import FreeSpeed
from .lane_change import GATE, LaneChange

CONE_RADIUS = 0.15
"""Half the base of an FS cone [m] (a 300 mm base)."""


@dataclass(frozen=True)
class Gates(Straight):
    """A straight road of ``length`` [m], one piece between consecutive cones (nodes on the
    cones), with the room for the CG, ``n_left``/``n_right`` [m],
    everywhere, and at the cones (``at`` [m]) the gates' bounds ``gate_left``/``gate_right``
    (the largest n, and -n, the CG may have there)."""

    length: float
    at: np.ndarray
    gate_left: np.ndarray
    gate_right: np.ndarray
    n_room: float
    footprint: float
    width: float

    @property
    def ends(self) -> np.ndarray:
        return np.r_[0.0, self.at, self.length]

    @property
    def n_max(self) -> float:
        return self.n_room

    def edges(self, s) -> tuple[np.ndarray, np.ndarray]:
        half = np.full(np.shape(s), self.width / 2)
        return half, half

    def _gate(self, s) -> np.ndarray:
        """The cone whose gate holds at s (-1: none): from GATE before its line to the line."""
        s = np.asarray(s, float)
        i = np.clip(np.searchsorted(self.at, s, side="left"), 0, self.at.size - 1)
        return np.where((s > self.at[i] - GATE) & (s <= self.at[i]), i, -1)

    def data(self, quantity: str, s) -> np.ndarray:
        s = np.asarray(s, float)
        if quantity == "curvature":
            return 0 * s
        if quantity not in ("left", "right"):
            raise KeyError(f"road quantity {quantity!r} is not one of curvature, left, right")
        gate = self._gate(s)
        bound = self.gate_left if quantity == "left" else self.gate_right
        return np.where(gate >= 0, bound[np.maximum(gate, 0)], self.n_room)

    def centre(self, s) -> np.ndarray:
        """The start's path: a cosine through the gates' middles, 0 before the first cone
        and after the last [m]."""
        s = np.asarray(s, float)
        middle = (self.gate_left - self.gate_right) / 2  # the middle of each gate's room
        target = np.where(np.isfinite(middle), middle, 0.0)
        knots = np.r_[0.0, self.at, self.length]
        values = np.r_[0.0, target, 0.0]
        i = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, knots.size - 2)
        w = 0.5 - 0.5 * np.cos(math.pi * (s - knots[i]) / (knots[i + 1] - knots[i]))
        return values[i] + (values[i + 1] - values[i]) * w


def gates(problem: Problem, footprint: float) -> Gates:
    """The slalom of ``problem`` for a car of footprint ``footprint`` (module docstring)."""
    m, road = problem.manoeuvre, problem.road
    offset = footprint + CONE_RADIUS if m.offset is None else m.offset
    at = m.first + m.pitch * np.arange(m.cones)
    room = road.width / 2 - footprint
    side = np.where(np.arange(m.cones) % 2 == 0, -1.0, 1.0)  # even: pass right of the line
    # at a cone: n <= -offset (even) or n >= offset (odd), and still on the road
    gate_left = np.where(side < 0, -offset, room)
    gate_right = np.where(side < 0, room, -offset)
    return Gates(float(at[-1] + m.exit_length), at, gate_left, gate_right, room, footprint,
                 road.width)


class SlalomSection(_Entry):
    """An FS-style slalom at free speed: cones on a straight line, passed on alternate sides,
    minimum time from the entry line to the exit line (the road is ``road.width`` wide)."""

    type: Literal["slalom"]
    entry_speed: EntrySpeed = Field(default=12.0, description="V at the entry line [m/s]")
    cones: Annotated[int, Field(ge=1, le=100)] = Field(default=6, description="number of cones [-]")
    pitch: Annotated[float, Field(ge=2, le=100)] = Field(default=10.0,
                                                        description="distance between cones [m]")
    first: Annotated[float, Field(ge=1, le=200)] = Field(
        default=10.0, description="entry line to the first cone [m]")
    exit_length: Annotated[float, Field(ge=1, le=200)] = Field(
        default=10.0, description="last cone to the exit line [m]")
    offset: Annotated[float, Field(ge=0, le=10)] | None = Field(
        default=None, description="how far beside each cone the CG must pass [m] (the first "
        "cone on the car's left, then alternately); null: the car's footprint plus the cone's "
        "base radius, 0.15 m (the car just clears it)")


@dataclass(frozen=True)
class Slalom(LaneChange):
    """The slalom's structure: whether the entry speed is fixed or an upper limit (the rest is
    the lane change's, on the slalom's gates)."""

    name: ClassVar[str] = "slalom"
    schema: ClassVar[type] = SlalomSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "Slalom":
        return cls(problem.manoeuvre.entry)  # minimum time: the lane change's first objective

    def road(self, problem: Problem) -> Gates:
        return gates(problem, self.footprint_of(problem))

    def check_width(self, problem: Problem) -> None:
        """The road must be wider than the car and leave room for it beside every cone (a
        ProblemError)."""
        FreeSpeed.check_width(problem)
        road = self.road(problem)
        offset = -road.gate_left[0]
        if offset > road.n_room:
            raise ProblemError("manoeuvre.offset", problem.manoeuvre.offset,
                               f"must leave the car room beside the cones: the CG's offset "
                               f"{offset:.3g} m must be <= {road.n_room:.3g} m (road.width / 2 "
                               "less the car's footprint; null: the footprint plus the "
                               "cone's base radius)")
