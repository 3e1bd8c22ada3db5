"""Minimum time along any road read from a file, at free speed: the centre line and widths of a
CSV (``manoeuvre.file``, ``models/centre_line.py``), entry line to exit line.

Boundary conditions at the entry line as the hairpin's: s = t = 0, running along the road
(xi = beta = r = delta = 0), V = ``manoeuvre.entry_speed`` (``entry: free``: V <= it). The
car's footprint (half the larger track plus ``road.margin``) stays between the road's edges,
which may differ along the road and between the sides: -n_right(s) <= n <= n_left(s), road
data at every point like the curvature. Objective: the time at the exit line. The start is a
quasi-steady run along the centre line: the speed a lateral acceleration of GUESS_LATERAL mu g
allows on the curvature, braked and accelerated at GUESS_GRIP mu g in between, the steer
kinematic (docs/hairpin.md §8).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from ..config.errors import ProblemError
from ..config.manoeuvres import _Entry
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.blocks import G, downforce, drag
from ..models.centre_line import CentreLine, check, load
from ..models.layout import Entry, Layout
from .base import Ocp, Start
from .free_speed import (GUESS_GRIP, FreeGuess, FreeSpeed, _mu, _steady_state, slip_ratios,
                         start_controls)
from .hairpin import entry_run

GUESS_LATERAL = 0.8
"""Share of mu g the start's speed profile turns at [-]."""
GUESS_STEP = 0.05
"""Grid of the start's speed profile [m]."""


class RoadFileSection(_Entry):
    """Minimum time along a road read from a CSV file (centre line and widths), at free
    speed, entry line to exit line."""

    type: Literal["road_file"]
    file: str = Field(
        description="the road's CSV: x_m, y_m, w_tr_right_m, w_tr_left_m per point, the "
        "centre line's position and its distances to the right and left edges [m]; a "
        "relative path is relative to the problem file's folder")
    smoothing: Annotated[float, Field(ge=0, le=100)] = Field(
        default=4.0, description="wavelength the centre line's smoother halves [m]: removes "
        "the noise of a measured line (its curvature is the line's second derivative); 0: "
        "the points as given, joined by arcs (a designed line of straights and arcs)")
    spacing: Annotated[float, Field(gt=0.01, le=10)] = Field(
        default=0.25, description="point spacing the line is resampled at before smoothing "
        "[m]")


@dataclass(frozen=True)
class RoadFile(FreeSpeed):
    """The structure of a run along a road from a file: whether the entry speed is fixed or
    an upper limit."""

    entry: str = "fixed"
    name: ClassVar[str] = "road_file"
    schema: ClassVar[type] = RoadFileSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "RoadFile":
        return cls(problem.manoeuvre.entry)

    def road(self, problem: Problem) -> CentreLine:
        m = problem.manoeuvre
        return load(m.file, m.smoothing, m.spacing, self.footprint_of(problem))

    @staticmethod
    def footprint_of(problem: Problem) -> float:
        """Half the car's larger track plus the margin [m]."""
        v = problem.vehicle
        return max(v.track_front, v.track_rear) / 2 + problem.road.margin

    def check_width(self, problem: Problem) -> None:
        """The file is a road this car fits on (``centre_line.check``; the road's widths are
        the file's, not ``road.width``): a ProblemError."""
        if problem.road.footprint != "track":
            raise ProblemError("road.footprint", problem.road.footprint,
                               "must be 'track' on a road from a file (the tyres' footprint "
                               "is the hairpin's)")
        v = problem.vehicle
        check(self.road(problem), problem.manoeuvre.file,
              f"{self.footprint_of(problem):.3g} m (half the larger track "
              f"{max(v.track_front, v.track_rear):.3g} m plus road.margin "
              f"{problem.road.margin:.3g} m)")

    def ocp(self, model: VehicleModel) -> Ocp:
        return entry_run(self, model, Layout.of(
            Entry("n_left", "m", "largest n with the footprint on the road (left edge)",
                  road="left"),
            Entry("n_right", "m", "largest -n with the footprint on the road (right edge)",
                  road="right")))

    @staticmethod
    def on_road(x, g, q):
        """-n_right <= n <= n_left, as one row: (2 n - (n_l - n_r)) / (n_l + n_r) in [-1, 1]
        (n / n_max where the road is symmetric, the hairpin's row)."""
        return [((2 * x["n"] - (q["n_left"] - q["n_right"])) / (q["n_left"] + q["n_right"]),
                 -1.0, 1.0)]

    # --- the start: a quasi-steady run along the centre line --------------------------------
    def reference(self, problem: Problem, model: VehicleModel):
        road = self.road(problem)
        return _steady_state(None), self.guess(problem, road, None)

    def guess(self, problem: Problem, road: CentreLine, circle, radius=None) -> FreeGuess:
        v = problem.vehicle
        mu = _mu(problem)
        grid = np.linspace(0.0, road.length, max(int(road.length / GUESS_STEP), 2) + 1)
        kappa = np.abs(road.curvature(grid))
        delta = np.arctan(v.wheelbase * kappa)
        limit = np.minimum(np.sqrt(GUESS_LATERAL * mu * G / np.maximum(kappa, 1e-9)), 60.0)
        # the steer ramps: a curvature is reached no sooner than the steer rate allows
        ramp = limit * delta / v.max_steer_rate
        for i in np.argsort(limit):
            near = np.abs(grid - grid[i]) <= ramp[i]
            limit[near] = np.minimum(limit[near], limit[i])
        a = GUESS_GRIP * mu * G
        power = v.powertrain.max_power / v.mass if v.powertrain is not None else np.inf
        speed = np.empty_like(grid)
        speed[0] = min(problem.manoeuvre.entry_speed, limit[0])
        ds = np.diff(grid)
        for i, h in enumerate(ds):
            speed[i + 1] = min(math.sqrt(speed[i] ** 2 + 2 * min(a, power / speed[i]) * h),
                               limit[i + 1])
        for i in range(grid.size - 2, -1, -1):
            speed[i] = min(speed[i], math.sqrt(speed[i + 1] ** 2 + 2 * a * ds[i]))
        T = float(np.sum(ds * 0.5 * (1 / speed[1:] + 1 / speed[:-1])))

        def V(s):
            return np.interp(np.asarray(s, float), grid, speed)

        return FreeGuess(road, V, lambda s: 0 * np.asarray(s, float), T, float(speed.max()))

    def scales(self, problem: Problem, guess: FreeGuess) -> dict:
        road, V = guess.road, guess.V_max
        return {"scale_s": road.length, "scale_n": max(road.n_max, 0.1), "scale_xi": 0.3,
                "scale_V": V, "scale_beta": 0.05,
                "scale_r": max(V * float(np.max(np.abs(road.kappa))), 0.5),
                "scale_t": guess.T, "scale_ax": G, "scale_ay": G, "scale_tf": guess.T}

    def start(self, problem: Problem, guess: FreeGuess) -> Start:
        """The quasi-steady run ``guess`` along the centre line: heading along the road, the
        yaw rate V kappa, the kinematic steer L kappa, the forces of its speed profile."""
        road, v = guess.road, problem.vehicle
        m, L = v.mass, v.wheelbase
        q = {"rho": v.aero.air_density, "CdA": v.aero.drag_area, "ClA": v.aero.lift_area}
        grid = np.linspace(0, road.length, max(int(road.length / GUESS_STEP), 2) + 1)
        vg = guess.V(grid)
        t_grid = np.r_[0, np.cumsum(np.diff(grid) * 0.5 * (1 / vg[1:] + 1 / vg[:-1]))]
        dV2 = np.gradient(vg ** 2, grid)

        def along(s):
            s = np.asarray(s, float)
            V = guess.V(s)
            a_t = np.interp(s, grid, dV2 / 2)
            k = road.curvature(s)
            F = m * a_t + drag(V, q) + v.rolling_resistance * (m * G + downforce(V, q))
            return V, a_t, F, k

        def states(s):
            V, a_t, F, k = along(s)
            return {"s": np.asarray(s, float), "n": 0 * V, "xi": 0 * V, "V": V,
                    "beta": 0 * V, "r": V * k, "delta": np.arctan(L * k),
                    "F_drive": np.maximum(F, 0), "F_brake": np.maximum(-F, 0),
                    "t": np.interp(s, grid, t_grid)}

        def algebraics(s):
            V, a_t, F, k = along(s)
            return {"ax": a_t, "ay": V * V * k, **slip_ratios(problem, F)}

        return Start(road.length, states, algebraics,
                     start_controls(along, states, grid, t_grid, m), {"tf": guess.T})

