"""The manoeuvres a problem file may name (``manoeuvre.type``), one schema class each: the
constant-speed ``uturn`` and the free-speed ``hairpin``, ``skidpad``, ``acceleration``,
``road_file``, ``lane_change`` and ``slalom``. Each type is also one class of
``ocp.MANOEUVRES`` (tests/test_architecture.py checks that the two lists are the same).
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag

from .frozen import _Frozen


class Manoeuvre(_Frozen):
    """The constant-speed U-turn of the paper."""

    type: Literal["uturn"] = "uturn"
    speed: Annotated[float, Field(ge=2, le=100)] = Field(
        description="V, constant speed [m/s]; from 2 m/s (below it the quasi-steady tyre "
        "model, which neglects the ~0.3 m relaxation length, and the kinematic slip angles no "
        "longer describe the car: the turn is kinematic, R = L / tan(delta_max)) to 100 m/s")
    heading_change: Annotated[float, Field(gt=0, le=2 * math.pi)] = Field(
        default=math.pi, description="final course angle psi + beta [rad]"
    )
    exit: Literal["straight", "free"] = Field(
        default="straight", description="straight: beta = r = delta = 0 at the end; free: unconstrained"
    )
    objective: Literal["time", "width"] = Field(
        default="time", description="time: minimum time; width: narrowest road 0 <= y <= W"
    )


EntrySpeed = Annotated[float, Field(gt=0.5, le=80)]


class _Entry(_Frozen):
    """What a run from an entry line says of its entry (the base of the manoeuvres that have
    one)."""

    entry_speed: EntrySpeed = Field(default=15.0, description="V at the entry line [m/s]")
    entry: Literal["fixed", "free"] = Field(
        default="fixed", description="fixed: V = entry_speed at the entry line; free: V <= "
        "entry_speed there [-]")


class Hairpin(_Entry):
    """Minimum time through the hairpin ``road`` at free speed, entry line to exit line."""

    type: Literal["hairpin"]


class Skidpad(_Frozen):
    """One lap of a circle (``road.inner_radius``, ``road.width``) at steady state: periodic."""

    type: Literal["skidpad"]


class Acceleration(_Frozen):
    """Minimum time over a straight from a rolling start."""

    type: Literal["acceleration"]
    entry_speed: EntrySpeed = Field(
        default=2.0, description="V at the start line [m/s]; the spatial form (dt/ds = 1/V) "
        "needs a rolling start")
    length: Annotated[float, Field(gt=1, le=2000)] = Field(
        default=75.0, description="length of the straight [m] (FS acceleration: 75 m)")


class RoadFile(_Entry):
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


class LaneChange(_Entry):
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


class Slalom(_Entry):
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


def _manoeuvre_tag(value: Any) -> str:
    """The manoeuvre's ``type`` (uturn when absent: files older than the free-speed types)."""
    if isinstance(value, dict):
        return value.get("type", "uturn")
    return getattr(value, "type", "uturn")


AnyManoeuvre = Annotated[Union[Annotated[Manoeuvre, Tag("uturn")],
                               Annotated[Hairpin, Tag("hairpin")],
                               Annotated[Skidpad, Tag("skidpad")],
                               Annotated[Acceleration, Tag("acceleration")],
                               Annotated[RoadFile, Tag("road_file")],
                               Annotated[LaneChange, Tag("lane_change")],
                               Annotated[Slalom, Tag("slalom")]],
                         Discriminator(_manoeuvre_tag)]
