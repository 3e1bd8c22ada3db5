"""The minimum-time hairpin at free speed: entry straight, a 180 deg left arc, exit straight
(``road``), from the entry line at the entry speed to the exit line, the exit state free.

Boundary conditions at the entry line: s = t = 0, straight running along the road (xi = beta
= r = delta = 0), V = ``manoeuvre.entry_speed`` (``entry: free``: V <= it); n, the drive and
brake forces free. The car's footprint (half the larger track plus ``road.margin``) stays on
the road: |n| <= n_max at every collocation point and node (``road.footprint: wheels``: every
tyre centre, with the car's yaw relative to the road). Objective: the time at the exit
line. docs/hairpin.md states the problem.
"""
from __future__ import annotations

import math

from dataclasses import dataclass
from typing import ClassVar, Literal

from ..config.manoeuvres import _Entry
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.layout import Entry, Layout
from ..models.road import RoadGeometry
from .base import Ocp
from .free_speed import FINAL_TIME, FreeSpeed, initial_values

STRAIGHT = ("s", "t", "xi", "beta", "r", "delta")
"""States that are zero at the entry line (straight running along the road)."""


class HairpinSection(_Entry):
    """Minimum time through the hairpin ``road`` at free speed, entry line to exit line."""

    type: Literal["hairpin"]


@dataclass(frozen=True)
class Hairpin(FreeSpeed):
    """The hairpin's structure: whether the entry speed is fixed or an upper limit, and what
    stays on the road (``road.footprint``)."""

    entry: str = "fixed"
    footprint: str = "track"
    name: ClassVar[str] = "hairpin"
    schema: ClassVar[type] = HairpinSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "Hairpin":
        return cls(problem.manoeuvre.entry, problem.road.footprint)

    def road(self, problem: Problem) -> RoadGeometry:
        """The entry straight, the 180 deg arc turning left and the exit straight."""
        r = problem.road
        return RoadGeometry(r.entry_length, math.pi, r.centre_radius, r.exit_length,
                            self.n_max(problem), r.width)

    def ocp(self, model: VehicleModel) -> Ocp:
        return entry_run(self, model)


def entry_run(manoeuvre: FreeSpeed, model: VehicleModel, parameters: Layout = Layout()) -> Ocp:
    """The Ocp of a run from an entry line: straight running along the road there (STRAIGHT),
    V = ``entry_speed`` (``manoeuvre.entry`` free: V <= it), the exit state free, minimum
    time; ``parameters``: the manoeuvre's own beyond the road's and the entry speed."""
    params = manoeuvre.road_parameters() + Layout.of(
        Entry("entry_speed", "m/s", "speed at the entry line",
              source="manoeuvre.entry_speed")) + parameters
    lower = 0.0 if manoeuvre.entry == "fixed" else -float("inf")

    def entry(x, g, q):
        return [((x["V"] - q["entry_speed"]) / q["scale_V"], lower, 0.0)]

    return manoeuvre.free_ocp(model, parameters=params, globals=FINAL_TIME,
                              initial=initial_values(model, STRAIGHT),
                              terminal=manoeuvre.final_time, initial_constraints=entry)
