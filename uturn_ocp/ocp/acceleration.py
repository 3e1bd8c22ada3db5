"""Minimum time over a straight (``manoeuvre.length``, FS: 75 m) from a rolling start.

The spatial form (dt/ds = 1 / V) needs V > 0 at the start line: V(0) =
``manoeuvre.entry_speed`` (default 2 m/s). Straight running (n = xi = beta = r = delta = 0)
at the start; the drive force at the start is free (the car may launch at its limit).
Objective: the time at the finish line. This is the oracle of tests/test_free_speed.py: the
time is the integral of the traction- or power-limited speed ODE.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from ..config.frozen import _Frozen
from ..config.manoeuvres import EntrySpeed
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.layout import Entry, Layout
from ..models.road import RoadGeometry
from .base import Ocp
from .free_speed import FINAL_TIME, FreeSpeed, initial_values

START = ("s", "t", "n", "xi", "beta", "r", "delta")


class AccelerationSection(_Frozen):
    """Minimum time over a straight from a rolling start."""

    type: Literal["acceleration"]
    entry_speed: EntrySpeed = Field(
        default=2.0, description="V at the start line [m/s]; the spatial form (dt/ds = 1/V) "
        "needs a rolling start")
    length: Annotated[float, Field(gt=1, le=2000)] = Field(
        default=75.0, description="length of the straight [m] (FS acceleration: 75 m)")


@dataclass(frozen=True)
class Acceleration(FreeSpeed):
    name: ClassVar[str] = "acceleration"
    schema: ClassVar[type] = AccelerationSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "Acceleration":
        return cls()

    @staticmethod
    def check_width(problem: Problem) -> None:
        """A straight run needs no width beyond the car's (its lateral offset stays free)."""

    def road(self, problem: Problem) -> RoadGeometry:
        """One straight of ``manoeuvre.length``."""
        r = problem.road
        return RoadGeometry(problem.manoeuvre.length, 0.0, r.centre_radius, 0.0,
                            self.n_max(problem), r.width)

    def ocp(self, model: VehicleModel) -> Ocp:
        params = self.road_parameters() + Layout.of(
            Entry("entry_speed", "m/s", "speed at the start line", source="manoeuvre.entry_speed"))

        def entry(x, g, q):
            return [((x["V"] - q["entry_speed"]) / q["scale_V"], 0.0, 0.0)]

        return self.free_ocp(model, parameters=params, globals=FINAL_TIME,
                             initial=initial_values(model, START), terminal=self.final_time,
                             initial_constraints=entry)

    def fractions(self, problem: Problem, intervals: int) -> np.ndarray:
        """Graded towards the start, where the speed is low and changes fastest:
        s_k / L = (k / N)^1.5."""
        f = np.diff(np.linspace(0.0, 1.0, intervals + 1) ** 1.5)
        return f / f.sum()
