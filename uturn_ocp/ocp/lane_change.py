"""The ISO 3888-2 double lane change (the obstacle-avoidance "moose test") at free speed: the
minimum time through its five sections, entry line to exit line.

The track (ISO 3888-2:2011, Table 1; b the car's width, here twice its footprint: the larger
track plus twice ``road.margin``), along x, the lanes' edges as lateral bounds:

| section | length [m] | lane width [m] | lateral position |
|---|---|---|---|
| 1, entry lane | 12 | 1.1 b + 0.25 | its centre line the road's, n = 0 |
| 2, change | 13.5 | free between the lanes | |
| 3, offset lane | 11 | b + 1 | its right edge 1 m left of lane 1's left edge |
| 4, change back | 12.5 | free between the lanes | |
| 5, exit lane | 12 | 1.3 b + 0.25, at least 3 | its right edge on lane 1's |

In sections 2 and 4 the car may use the whole width from lane 1's right edge to lane 3's left
edge (the cones stand only along the lanes). ``manoeuvre.extra_width`` widens every lane by that
much about its centre: with huge lanes they overlap and the run is a straight line (the
oracle). The car
keeps its footprint (half its width) inside the lane's edges, -n_right(s) <= n <= n_left(s) as
on a road from a file (``road_file``), with the road data of the lanes; the boundary conditions
and the objective are that manoeuvre's. The start runs through each lane near the previous
one's line (a straight line where the lanes allow one), blended across the change sections.

The second objective (``manoeuvre.objective: max_entry_speed``) is the test as ISO runs it: the
throttle released at the entry line, the highest entry speed at which the car still gets
through. The car coasts (drive and brake forces zero everywhere, drag and rolling resistance
slowing it), V at the entry line is a free variable at most ``entry_speed``, and the objective
is that speed, maximised; the time through is reported beside it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from ..config.manoeuvres import _Entry
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.layout import Entry, Layout
from ..models.road import Straight
from .base import Ocp, Start
from .free_speed import FreeGuess
from .road_file import RoadFile

LENGTHS = (12.0, 13.5, 11.0, 12.5, 12.0)
"""Section lengths [m] (ISO 3888-2)."""
OFFSET_GAP = 1.0
"""Between lane 1's left edge and lane 3's right edge [m]."""
MIN_EXIT_WIDTH = 3.0
"""Narrowest exit lane [m]."""
GATE = 1e-6
"""A lane's bounds hold from this far before its line [m] (``Lanes._section``)."""
ENTRY_SPEED = Layout.of(Entry("V_entry", "m/s", "speed at the entry line, maximised"))
"""The coasting run's free entry speed (a global variable)."""
COASTING = ("F_drive", "F_brake")
"""The longitudinal force states held at zero when the car coasts."""
TIME_WEIGHT = 1e-2
"""Weight of the scaled time at the exit line beside the scaled entry speed in the coasting
objective [-]: a tie-break that picks, of the runs through at the highest entry speed, the
quickest, so that the path after the last gate is not left to the control regularisation
alone. The two nearly agree, a faster entry being a quicker run: on the fixed N = 40 mesh
the tie-break lowers the bicycle's entry speed by 5e-6 of it (31.39990 against 31.40005
m/s)."""


@dataclass(frozen=True)
class Lanes(Straight):
    """The lane-change track as a road: a straight centre line along x (lane 1's), one piece
    per section (nodes where the lanes change), and the lateral bounds of the CG, section by
    section: ``lower``/``upper`` (5,) [m] the lane edges
    (n), ``footprint`` [m] half the car's width."""

    ends: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    footprint: float

    @property
    def length(self) -> float:
        return float(self.ends[-1])

    def _section(self, s, gates: bool = False) -> np.ndarray:
        """The section of each distance: (end_i, end_i+1], the first includes 0. With
        ``gates``, a lane (sections 3 and 5) begins GATE before its line, so that a point on
        that line, the last of the interval before it, is held to the lane: the cones stand
        on the line."""
        ends = self.ends.copy()
        if gates:
            ends[[2, 4]] -= GATE
        return np.clip(np.searchsorted(ends, np.asarray(s, float), side="left") - 1, 0,
                       len(LENGTHS) - 1)

    def edges(self, s) -> tuple[np.ndarray, np.ndarray]:
        i = self._section(s, gates=True)
        return self.upper[i], -self.lower[i]

    def data(self, quantity: str, s) -> np.ndarray:
        s = np.asarray(s, float)
        if quantity == "curvature":
            return 0 * s
        left, right = self.edges(s)
        if quantity in ("left", "right"):
            return (left if quantity == "left" else right) - self.footprint
        raise KeyError(f"road quantity {quantity!r} is not one of curvature, left, right")

    @property
    def n_max(self) -> float:
        """The largest |n| the CG may reach anywhere [m] (the scale of n)."""
        return float(max(np.max(np.abs(self.upper)), np.max(np.abs(self.lower)))
                     - self.footprint)

    @property
    def width(self) -> float:
        return float(np.min(self.upper - self.lower))

    def targets(self) -> np.ndarray:
        """Where the start runs in each lane (sections 1, 3, 5): the point of the lane's room
        for the CG nearest the previous lane's (0 in the first), a tenth of the room inside
        its edges [m]: a straight line where the lanes allow one."""
        out, previous = [], 0.0
        for k in (0, 2, 4):
            lo, hi = self.lower[k] + self.footprint, self.upper[k] - self.footprint
            inset = 0.1 * (hi - lo)
            previous = float(np.clip(previous, lo + inset, hi - inset))
            out.append(previous)
        return np.array(out)

    def centre(self, s) -> np.ndarray:
        """The start's path: :meth:`targets` in the lanes, blended by a half cosine across
        the change sections [m]."""
        s = np.asarray(s, float)
        t1, t3, t5 = self.targets()
        out = np.array([t1, t1, t3, t3, t5])[self._section(s)].astype(float)
        for k, (a, b) in ((1, (t1, t3)), (3, (t3, t5))):
            x0, x1 = self.ends[k], self.ends[k + 1]
            on = (s > x0) & (s <= x1)
            w = 0.5 - 0.5 * np.cos(math.pi * (s[on] - x0) / (x1 - x0))
            out[on] = a + (b - a) * w
        return out


def lanes(problem: Problem, footprint: float) -> Lanes:
    """The ISO 3888-2 track for a car of width 2 ``footprint`` (module docstring)."""
    b, half = 2 * footprint, problem.manoeuvre.extra_width / 2
    w1, w3 = 1.1 * b + 0.25, b + 1.0
    w5 = max(1.3 * b + 0.25, MIN_EXIT_WIDTH)
    lane1 = (-w1 / 2, w1 / 2)
    lane3 = (lane1[1] + OFFSET_GAP, lane1[1] + OFFSET_GAP + w3)
    lane5 = (lane1[0], lane1[0] + w5)
    lanes_ = [(lo - half, hi + half) for lo, hi in (lane1, lane3, lane5)]  # about their centres
    change = (lanes_[0][0], lanes_[1][1])
    sections = [lanes_[0], change, lanes_[1], change, lanes_[2]]
    lower, upper = (np.array(v) for v in zip(*sections))
    return Lanes(np.r_[0.0, np.cumsum(LENGTHS)], lower, upper, footprint)


class LaneChangeSection(_Entry):
    """The ISO 3888-2 double lane change (obstacle avoidance) at free speed: minimum time
    through its five sections (61 m), lane widths from the car's width."""

    type: Literal["lane_change"]
    extra_width: Annotated[float, Field(ge=0, le=100)] = Field(
        default=0.0, description="added to every lane's ISO width [m] (0: the standard track)")
    objective: Literal["min_time", "max_entry_speed"] = Field(
        default="min_time", description="min_time: the least time from the entry line to the "
        "exit line; max_entry_speed: the highest entry speed the car gets through at coasting "
        "(no drive or brake force from the entry line on, ISO 3888-2's throttle released), "
        "entry_speed then the upper end of the search and entry not read [-]")


@dataclass(frozen=True)
class LaneChange(RoadFile):
    """The ISO double lane change's structure: whether the entry speed is fixed or an upper
    limit, and the objective (``goal``: min_time, or max_entry_speed coasting); the rest of
    the problem is the road file's, on the lanes' track."""

    goal: str = "min_time"
    name: ClassVar[str] = "lane_change"
    schema: ClassVar[type] = LaneChangeSection
    """Its YAML class: a problem file's ``manoeuvre``."""

    @classmethod
    def of(cls, problem: Problem) -> "LaneChange":
        return cls(problem.manoeuvre.entry, problem.manoeuvre.objective)

    @property
    def coasting(self) -> bool:
        return self.goal == "max_entry_speed"

    def road(self, problem: Problem) -> Lanes:
        return lanes(problem, self.footprint_of(problem))

    def ocp(self, model: VehicleModel) -> Ocp:
        """The road file's minimum-time run on the lanes; coasting (``max_entry_speed``):
        the drive and brake forces held at zero, V at the entry line the global V_entry
        (at most ``entry_speed``), the objective -V_entry, with TIME_WEIGHT times the exit
        time as a tie-break (module docstring)."""
        plain = super().ocp(model)
        if not self.coasting:
            return plain

        def entry(x, g, q):
            V = x["V"] / q["scale_V"]
            return [(V - q["entry_speed"] / q["scale_V"], -np.inf, 0.0),
                    (V - g["V_entry"] * q["scale_V_entry"] / q["scale_V"], 0.0, 0.0)]

        # the forces zero at the entry line and their rates zero on every interval (not the
        # force states bounded to zero at every point: the same NLP, fewer fixed variables)
        forces = [k for k in COASTING if k in model.x]
        signs = {**plain.signs, **{f"{k}_rate": (0.0, 0.0) for k in forces}}
        return replace(plain, globals=plain.globals + ENTRY_SPEED, signs=signs,
                       initial={**plain.initial, **{k: 0.0 for k in forces}},
                       initial_constraints=entry,
                       objective=lambda T_scaled, g: TIME_WEIGHT * g["tf"] - g["V_entry"])

    def scales(self, problem: Problem, guess: FreeGuess) -> dict:
        return {**super().scales(problem, guess), "scale_V_entry": guess.V(0.0)}

    def check_width(self, problem: Problem) -> None:
        """Every lane is wider than the car by construction (ISO's widths exceed b)."""

    def start(self, problem: Problem, guess: FreeGuess) -> Start:
        """The road file's quasi-steady run along ``Lanes.centre``: n that path, the heading
        its slope, the yaw rate and the kinematic steer of its curvature."""
        plain, road, v = super().start(problem, guess), guess.road, problem.vehicle
        grid = np.linspace(0.0, road.length, 4001)
        n = road.centre(grid)
        dn = np.gradient(n, grid)
        curvature = np.gradient(dn, grid) / (1 + dn ** 2) ** 1.5

        def states(s):
            out = dict(plain.states(s))
            k = np.interp(s, grid, curvature)
            out.update(n=np.interp(s, grid, n), xi=np.arctan(np.interp(s, grid, dn)),
                       r=out["V"] * k, delta=np.arctan(v.wheelbase * k))
            return out

        def controls(s_mesh):
            out = dict(plain.controls(s_mesh))
            x = states(s_mesh)
            dt = np.diff(x["t"])
            out["delta_rate"] = np.diff(x["delta"]) / dt
            if "F_lat" in out:
                V = 0.5 * (x["V"][1:] + x["V"][:-1])
                k = np.interp(0.5 * (s_mesh[1:] + s_mesh[:-1]), grid, curvature)
                out["F_lat"] = v.mass * V * V * k
            return out

        if not self.coasting:
            return Start(plain.T, states, plain.algebraics, controls, plain.globals)

        def coasting_states(s):  # the forces at zero; the speed profile is the guess's
            return {**states(s), **{k: 0 * np.asarray(s, float) for k in COASTING}}

        def coasting_controls(s_mesh):
            out = controls(s_mesh)
            return {**out, **{f"{k}_rate": 0 * out[f"{k}_rate"] for k in COASTING
                              if f"{k}_rate" in out}}

        return Start(plain.T, coasting_states, plain.algebraics, coasting_controls,
                     {**plain.globals, "V_entry": float(guess.V(0.0))})

