"""One lap of a circle at steady state: the FS skidpad (15.25 m inner diameter, 3 m wide).

The road is the circle of centre radius ``road.inner_radius + road.width / 2``; the lap is
periodic: n, xi, V, beta, r, delta, the drive and brake forces and a model's own states (the
suspension's) take the same values at the start and the end of the lap (global variables
p_<state>). Objective: the lap time. The
optimum is the steady circle on the inner edge of the footprint, radius R = R_c - n_max, so
its time is 2 pi R / V_ss(R) of ``models.free_steady`` (the oracle, tests/test_free_speed.py).
"""
from __future__ import annotations

import math

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from ..config.frozen import _Frozen
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.blocks import G
from ..models.layout import Entry, Layout
from ..models.road import RoadGeometry
from .base import Ocp, Start
from .free_speed import FINAL_TIME, FreeGuess, FreeSpeed, _mu, own_states

PERIODIC = ("n", "xi", "V", "beta", "r", "delta", "F_drive", "F_brake")
"""States equal at the start and the end of the lap (and the model's own: ``own_states``)."""


class SkidpadSection(_Frozen):
    """One lap of a circle (``road.inner_radius``, ``road.width``) at steady state: periodic."""

    type: Literal["skidpad"]


@dataclass(frozen=True)
class Skidpad(FreeSpeed):
    name: ClassVar[str] = "skidpad"
    schema: ClassVar[type] = SkidpadSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "Skidpad":
        return cls()

    def road(self, problem: Problem) -> RoadGeometry:
        """One full circle of centre radius ``road.centre_radius``, no straights."""
        r = problem.road
        return RoadGeometry(0.0, 2 * math.pi, r.centre_radius, 0.0, self.n_max(problem),
                            r.width)

    def ocp(self, model: VehicleModel) -> Ocp:
        periodic = [k for k in PERIODIC if k in model.x] + list(own_states(model))
        globals_ = FINAL_TIME + Layout.of(*(Entry(f"p_{k}", model.x.entry(k).unit,
                                                  f"{k} at the start and end of the lap",
                                                  nominal=model.x.entry(k).nominal)
                                            for k in periodic))

        def scale(q, k):
            e = model.x.entry(k)
            return q[e.limit or f"scale_{k}"]

        def same(x, g, q):
            return [((x[k] - g[f"p_{k}"] * q[f"scale_p_{k}"]) / scale(q, k), 0.0, 0.0)
                    for k in periodic]

        def terminal(x, g, q):
            return self.final_time(x, g, q) + same(x, g, q)

        return self.free_ocp(model, parameters=self.road_parameters(), globals=globals_,
                             initial={k: 0.0 for k in ("s", "t")}, terminal=terminal,
                             initial_constraints=same)

    @staticmethod
    def circle_radius(road: RoadGeometry) -> float:
        """The steady circle on the inner edge of the footprint: R_c - n_max [m]."""
        return road.centre_radius - road.n_max

    def entry_speed(self, problem: Problem) -> float:
        return 5.0  # unused: the skidpad's guess is the steady circle

    def guess(self, problem: Problem, road: RoadGeometry, circle,
              radius: float | None = None) -> FreeGuess:
        """The steady circle on the inner edge at its speed (or 0.8 mu g without one)."""
        R = self.circle_radius(road)
        V = circle.V if circle is not None else float(np.sqrt(0.8 * _mu(problem) * G * R))
        T = road.length * R / road.centre_radius / V
        return FreeGuess(road, lambda s: V + 0 * np.asarray(s, float),
                         lambda s: road.n_max + 0 * np.asarray(s, float), T, V, circle)

    def scales(self, problem: Problem, guess: FreeGuess) -> dict:
        out = super().scales(problem, guess)
        v = problem.vehicle
        for k in PERIODIC:
            out[f"scale_p_{k}"] = {"delta": v.max_steer, "F_drive": 1000.0,
                                   "F_brake": 1000.0}.get(k, out.get(f"scale_{k}", 1.0))
        return out

    def start(self, problem: Problem, guess: FreeGuess):
        start = super().start(problem, guess)
        x = start.states(np.zeros(1))
        values = {f"p_{k}": float(x[k][0]) for k in PERIODIC}
        return Start(start.T, start.states, start.algebraics, start.controls,
                           {**start.globals, **values})
