"""The road of the free-speed manoeuvres as data: its curvature as a function of the distance
s along its centre line; the car is described in curvilinear coordinates along it (distance
s, lateral offset n to the left, heading xi relative to the road).

The road reaches the NLP as data, not as model parameters: a model declares the road
quantities it reads (``Entry.road``, here ``curvature``), and the transcription gives it
their values at every collocation point (:meth:`RoadGeometry.data`), so any road runs
through the same model and NLP. One shape serves the three bundled manoeuvres, each of which
builds its own road: the ``hairpin`` (an entry straight, a 180 deg arc turning left, an exit
straight), the ``skidpad`` (a full circle, no straights) and ``acceleration`` (one straight,
no arc). The curvature is piecewise constant; their meshes put nodes on the arc's ends
(:attr:`RoadGeometry.breaks`) so each collocation interval sees one constant value.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

QUANTITIES = ("curvature", "left", "right")
"""The road quantities a model or a manoeuvre may read per point (``Entry.road``): the
curvature [1/m], and the room for the CG left and right of the centre line with the car's
footprint on the road [m]."""


@dataclass(frozen=True)
class RoadGeometry:
    """Lengths [m] and the arc's curvature [1/m]; ``n_max``: largest |n| of the CG with the
    car's footprint (half the larger track plus the margin) on the road [m]; ``width`` the
    road's [m]."""

    entry: float
    arc_angle: float
    centre_radius: float
    exit: float
    n_max: float
    width: float = 0.0

    @property
    def kappa(self) -> float:
        return 1.0 / self.centre_radius if self.arc_angle > 0 else 0.0

    @property
    def arc_length(self) -> float:
        return self.arc_angle * self.centre_radius

    @property
    def arc_start(self) -> float:
        return self.entry

    @property
    def arc_end(self) -> float:
        return self.entry + self.arc_length

    @property
    def length(self) -> float:
        return self.entry + self.arc_length + self.exit

    @property
    def breaks(self) -> tuple[float, ...]:
        """Distances where the curvature jumps, inside the road [m] (the arc's ends)."""
        if self.arc_angle <= 0:
            return ()
        return tuple(b for b in (self.arc_start, self.arc_end) if 0 < b < self.length)

    @property
    def pieces(self) -> list[tuple[float, float]]:
        """(length [m], curvature [1/m]) of each piece of one curvature, in order."""
        out = [(self.entry, 0.0), (self.arc_length, self.kappa), (self.exit, 0.0)]
        return [(length, k) for length, k in out if length > 0]

    def curved_spans(self) -> list[tuple[float, float]]:
        """(start, end) [m] of each piece that is not straight."""
        return [(self.arc_start, self.arc_end)] if self.arc_angle > 0 else []

    def edges(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Distances from the centre line to the left and the right road edge at s [m]."""
        half = np.full(np.shape(s), self.width / 2)
        return half, half

    def curvature(self, s) -> np.ndarray:
        """kappa(s) [1/m], positive turning left. A point on a break takes the value before
        it: the pieces are (s_i, s_i+1], as a collocation point on a node (Radau's last)
        belongs to the interval that ends there."""
        s = np.asarray(s, float)
        if self.arc_angle <= 0:
            return 0 * s
        on_arc = (s > self.arc_start) & (s <= self.arc_end)
        if self.entry <= 0:
            on_arc |= s <= self.arc_start
        return np.where(on_arc, self.kappa, 0.0)

    def data(self, quantity: str, s) -> np.ndarray:
        """The road ``quantity`` (one of QUANTITIES) at the distances ``s`` [m]."""
        if quantity == "curvature":
            return self.curvature(s)
        if quantity in ("left", "right"):
            return np.full(np.shape(s), self.n_max)
        raise KeyError(f"road quantity {quantity!r} is not one of {QUANTITIES}")

    def xy(self, s, n) -> tuple[np.ndarray, np.ndarray]:
        """Global position (x along the entry straight, y to its left) [m] of the point at
        distance s along the centre line and n to its left."""
        s, n = np.asarray(s, float), np.asarray(n, float)
        R, s1, s2 = self.centre_radius, self.arc_start, self.arc_end
        phi = np.clip(s - s1, 0.0, self.arc_length) / R if self.arc_angle > 0 else 0 * s
        # centre line and its heading
        on_arc_x, on_arc_y = s1 + R * np.sin(phi), R * (1 - np.cos(phi))
        heading = phi
        after = np.maximum(s - s2, 0.0)
        before = np.minimum(s - s1, 0.0)
        x = on_arc_x + before + after * np.cos(heading)
        y = on_arc_y + after * np.sin(heading)
        return x - n * np.sin(heading), y + n * np.cos(heading)

    def heading(self, s) -> np.ndarray:
        """Road heading at s [rad]."""
        s = np.asarray(s, float)
        if self.arc_angle <= 0:
            return 0 * s
        return np.clip(s - self.arc_start, 0.0, self.arc_length) / self.centre_radius


class Straight:
    """The shape of a straight road along x from the origin, in pieces between its ``ends``
    (m; a subclass's field or property): the mesh puts nodes on them. What a straight track
    (the lane change's lanes, the slalom's gates) shares; its lateral bounds are its own."""

    @property
    def pieces(self) -> list[tuple[float, float]]:
        e = self.ends
        return [(float(b - a), 0.0) for a, b in zip(e[:-1], e[1:])]

    @property
    def breaks(self) -> tuple[float, ...]:
        return tuple(float(b) for b in self.ends[1:-1])

    @staticmethod
    def curved_spans() -> list:
        return []

    @property
    def kappa(self) -> np.ndarray:
        return np.zeros(len(self.ends) - 1)

    @staticmethod
    def curvature(s) -> np.ndarray:
        return 0 * np.asarray(s, float)

    @staticmethod
    def heading(s) -> np.ndarray:
        return 0 * np.asarray(s, float)

    @staticmethod
    def xy(s, n) -> tuple[np.ndarray, np.ndarray]:
        s, n = np.broadcast_arrays(np.asarray(s, float), np.asarray(n, float))
        return s.copy(), n.copy()

