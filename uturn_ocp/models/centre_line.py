"""A road from a file: a centre line and its widths, read from a CSV, as functions of s.

The CSV is the layout of TUM's global race-trajectory optimisation and of many lap-time
tools: one point per row, ``x_m, y_m, w_tr_right_m, w_tr_left_m`` (the centre line's position
and its distances to the right and left road edges, metres), an optional header naming the
columns (with or without a leading ``#``), ``#`` comments. An open segment: the first row is
the entry line, the last the exit line.

From the points to a road the car can drive (docs/hairpin.md §8):

1. **Smoothing** (``smoothing`` > 0, the default for measured lines): the points are
   resampled at ``spacing`` along their chord length and smoothed by a Whittaker smoother
   (penalised least squares on the second differences) whose ``smoothing`` is the wavelength
   [m] it halves: the noise of a GPS-derived line, whose curvature is its second derivative,
   is removed, a turn longer than that is kept.
2. **Arcs through the points**: consecutive points are joined by circular arcs. Each arc
   takes the curvature of the circle through its end points and their neighbours (where the
   two circles differ, where a straight meets an arc, the one that agrees with the next
   circle out), and runs of arcs within SAME_CURVATURE of their mean are one piece of that
   curvature. The road's curvature is piecewise constant; its shape is what that curvature
   integrates to from the first point and its tangent. Straights and arcs sampled exactly
   are reproduced exactly (``smoothing: 0``, a designed line: the bundled hairpin's own
   centre line gives the hairpin).

The road is then checked against the car (``check``): each width must leave room for the
car's footprint, and 1 - n kappa > 0 on the whole road (an inner edge tighter than the road
is wide folds the curvilinear coordinates).
"""
from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..config.errors import NO_VALUE, ProblemError

COLUMNS = ("x_m", "y_m", "w_tr_right_m", "w_tr_left_m")
"""The CSV's columns, in the order they are read without a header."""
MIN_POINTS = 4
"""Fewest points of a road [-]."""
MAX_POINTS = 50_000
"""Most points of a road [-]."""
MAX_FILE_BYTES = 8 << 20
"""Largest road file read [bytes]."""
MIN_STEP = 1e-3
"""Consecutive points closer than this are refused [m]."""
SAME_CURVATURE = 1e-4
"""Consecutive arcs whose curvature is within this of their run's mean are one piece of the
road, of that mean curvature [1/m] (a radius of 10 km is a straight): the rounding of a
designed line's points does not split its arcs, and a smoothed line's curvature becomes a
staircase of this step."""
KEY = "manoeuvre.file"


@dataclass(frozen=True)
class CentreLine:
    """A road: vertices at distances ``s`` (M + 1,) along the centre line, a constant
    curvature ``kappa`` (M,) on each segment between them [1/m], positive turning left, the
    start pose (``x0``, ``y0`` [m], ``heading0`` [rad]) and the distances from the centre line
    to the right and left edges at every vertex (``right``, ``left`` (M + 1,) [m]).
    ``footprint``: half the car's larger track plus the margin [m], what ``left``/``right``
    lose to the car's body."""

    s: np.ndarray
    kappa: np.ndarray
    x0: float
    y0: float
    heading0: float
    right: np.ndarray
    left: np.ndarray
    footprint: float = 0.0

    # --- shape ---------------------------------------------------------------------------
    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def pieces(self) -> list[tuple[float, float]]:
        """(length [m], curvature [1/m]) of each run of segments of one curvature."""
        out: list[list[float]] = []
        for ds, k in zip(np.diff(self.s), self.kappa):
            if out and k == out[-1][1]:
                out[-1][0] += ds
            else:
                out.append([float(ds), float(k)])
        return [(a, b) for a, b in out]

    @property
    def breaks(self) -> tuple[float, ...]:
        """Distances where the curvature jumps, inside the road [m]."""
        ends = np.cumsum([length for length, _ in self.pieces])[:-1]
        return tuple(float(b) for b in ends)

    def curved_spans(self) -> list[tuple[float, float]]:
        """(start, end) [m] of each piece that is not straight."""
        out, start = [], 0.0
        for length, k in self.pieces:
            if k != 0:
                out.append((start, start + length))
            start += length
        return out

    def _segment(self, s) -> np.ndarray:
        """The segment of each distance: pieces are (s_i, s_i+1], the first includes 0."""
        return np.clip(np.searchsorted(self.s, s, side="left") - 1, 0, self.kappa.size - 1)

    def curvature(self, s) -> np.ndarray:
        return self.kappa[self._segment(np.asarray(s, float))]

    def heading(self, s) -> np.ndarray:
        """The centre line's heading at s [rad]."""
        s = np.asarray(s, float)
        theta = self._vertices()[2]
        i = self._segment(s)
        return theta[i] + self.kappa[i] * (s - self.s[i])

    def xy(self, s, n) -> tuple[np.ndarray, np.ndarray]:
        """Global position [m] of the point at distance s along the centre line and n to its
        left (each arc integrated exactly)."""
        s, n = np.broadcast_arrays(np.asarray(s, float), np.asarray(n, float))
        X, Y, theta = self._vertices()
        i = self._segment(s)
        u = s - self.s[i]
        k, th = self.kappa[i], theta[i]
        x, y = X[i] + _chord(k, u, th, np.cos), Y[i] + _chord(k, u, th, np.sin)
        h = th + k * u
        return x - n * np.sin(h), y + n * np.cos(h)

    def _vertices(self):
        theta = self.heading0 + np.r_[0.0, np.cumsum(self.kappa * np.diff(self.s))]
        ds = np.diff(self.s)
        X = self.x0 + np.r_[0.0, np.cumsum(_chord(self.kappa, ds, theta[:-1], np.cos))]
        Y = self.y0 + np.r_[0.0, np.cumsum(_chord(self.kappa, ds, theta[:-1], np.sin))]
        return X, Y, theta

    def edges(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Distances from the centre line to the left and the right road edge at s [m]."""
        s = np.asarray(s, float)
        return np.interp(s, self.s, self.left), np.interp(s, self.s, self.right)

    # --- the road data the NLP reads (models.road.QUANTITIES) -------------------------------
    def data(self, quantity: str, s) -> np.ndarray:
        s = np.asarray(s, float)
        if quantity == "curvature":
            return self.curvature(s)
        if quantity in ("left", "right"):
            edge = self.left if quantity == "left" else self.right
            return np.interp(s, self.s, edge) - self.footprint
        raise KeyError(f"road quantity {quantity!r} is not one of curvature, left, right")

    @property
    def n_max(self) -> float:
        """The smallest room either side of the centre line for the footprint [m]."""
        return float(min(self.left.min(), self.right.min()) - self.footprint)

    @property
    def width(self) -> float:
        """The narrowest road width [m]."""
        return float(np.min(self.left + self.right))


def _chord(k, u, theta, trig):
    """The x (``trig`` cos) or y (sin) advance along an arc of curvature k and length u from
    heading theta: (sin(theta + k u) - sin theta) / k, the straight's u cos(theta) at k = 0."""
    k, u, theta = np.broadcast_arrays(np.asarray(k, float), np.asarray(u, float),
                                      np.asarray(theta, float))
    small = np.abs(k * u) < 1e-8
    safe = np.where(small, 1.0, k)
    if trig is np.cos:
        arc = (np.sin(theta + safe * u) - np.sin(theta)) / safe
        line = u * np.cos(theta + k * u / 2)
    else:
        arc = (np.cos(theta) - np.cos(theta + safe * u)) / safe
        line = u * np.sin(theta + k * u / 2)
    return np.where(small, line, arc)


# --- reading -----------------------------------------------------------------------------

def _bad(path, text: str) -> ProblemError:
    """The one-line error about the road file at ``path``."""
    return ProblemError(KEY, NO_VALUE, f"{path}: {text}")


def read_points(path: str) -> np.ndarray:
    """(n, 4) rows of COLUMNS from the CSV at ``path``; a ProblemError naming the file, the
    row and the value for anything else."""
    try:
        info = os.stat(path)
    except OSError as exc:
        raise _bad(path, f"must be a readable road file (CSV): {exc.strerror}")
    if not stat.S_ISREG(info.st_mode):
        raise _bad(path, "must be a regular file (a CSV of the centre line)")
    if info.st_size > MAX_FILE_BYTES:
        raise _bad(path, f"must be at most {MAX_FILE_BYTES >> 20} MiB")
    with open(path, encoding="utf-8", errors="replace") as handle:
        lines = handle.read().splitlines()
    order, rows = list(COLUMNS), []
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        fields = [f.strip() for f in text.lstrip("#").split(",")]
        if any(f in COLUMNS for f in fields):  # the header
            missing = [c for c in COLUMNS if c not in fields]
            if missing:
                raise _bad(path, f"line {number}: the header must name "
                                   f"the columns {', '.join(COLUMNS)} (missing {missing})")
            order = fields
            continue
        if text.startswith("#"):
            continue
        if len(fields) != len(order):
            raise _bad(path, f"line {number}: must have {len(order)} "
                               f"comma-separated values ({', '.join(order)}), got {len(fields)}")
        values = []
        for name, field in zip(order, fields):
            try:
                value = float(field)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise _bad(path, f"line {number}: {name} must be a "
                                   f"finite number, got {field!r}")
            values.append(value)
        rows.append([values[order.index(c)] for c in COLUMNS])
        if len(rows) > MAX_POINTS:
            raise _bad(path, f"must have at most {MAX_POINTS} points")
    if len(rows) < MIN_POINTS:
        raise _bad(path, f"must have at least {MIN_POINTS} points of the "
                           f"centre line, got {len(rows)}")
    points = np.array(rows)
    step = np.hypot(np.diff(points[:, 0]), np.diff(points[:, 1]))
    if np.any(step < MIN_STEP):
        i = int(np.argmax(step < MIN_STEP))
        raise _bad(path, f"points {i + 1} and {i + 2} are "
                           f"{step[i]:.3g} m apart: consecutive points must be at least "
                           f"{MIN_STEP:g} m apart")
    if np.any(points[:, 2:] <= 0):
        i, j = np.argwhere(points[:, 2:] <= 0)[0]
        raise _bad(path, f"point {i + 1}: {COLUMNS[2 + j]} must be > 0 m, "
                           f"got {points[i, 2 + j]:g}")
    crossing = _self_intersection(points[:, :2])
    if crossing is not None:
        raise _bad(path, f"the centre line crosses itself (segment "
                           f"{crossing[0] + 1} and segment {crossing[1] + 1}): a road segment "
                           "must not")
    return points


def _self_intersection(xy: np.ndarray) -> tuple[int, int] | None:
    """(i, j), i < j - 1, of the first pair of segments of the polyline that cross, or None."""
    a, b = xy[:-1], xy[1:]
    d = b - a
    for i in range(len(a) - 2):
        j = np.arange(i + 2, len(a))
        p, r, q, t = a[i], d[i], a[j], d[j]
        den = r[0] * t[:, 1] - r[1] * t[:, 0]
        qp = q - p
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (qp[:, 0] * t[:, 1] - qp[:, 1] * t[:, 0]) / den
            v = (qp[:, 0] * r[1] - qp[:, 1] * r[0]) / den
        hit = (den != 0) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
        if np.any(hit):
            return i, int(j[np.argmax(hit)])
    return None


def smoothed(points: np.ndarray, smoothing: float, spacing: float) -> np.ndarray:
    """The points resampled every ``spacing`` [m] of chord length and smoothed by the
    Whittaker smoother that halves a wave of wavelength ``smoothing`` [m] (its second
    differences penalised with lambda = (smoothing / (2 pi spacing))^4); the widths
    resampled with them. ``smoothing`` 0: the points as given."""
    if smoothing <= 0:
        return points
    chord = np.r_[0.0, np.cumsum(np.hypot(*np.diff(points[:, :2], axis=0).T))]
    n = max(int(round(chord[-1] / spacing)) + 1, MIN_POINTS)
    u = np.linspace(0.0, chord[-1], n)
    resampled = np.column_stack([np.interp(u, chord, points[:, c]) for c in range(4)])
    h = u[1] - u[0]
    lam = (smoothing / (2 * math.pi * h)) ** 4
    # (I + lam D'D) p = data, D the second differences: pentadiagonal, solved sparse
    rows = np.arange(n - 2)
    D = ca.DM.triplet(np.r_[rows, rows, rows].tolist(), np.r_[rows, rows + 1, rows + 2].tolist(),
                      ca.DM(np.r_[np.ones(n - 2), -2 * np.ones(n - 2), np.ones(n - 2)]), n - 2, n)
    A = ca.DM.eye(n) + lam * ca.mtimes(D.T, D)
    resampled[:, :2] = np.asarray(ca.solve(A, ca.DM(resampled[:, :2]), "csparse"))
    return resampled


def arcs(points: np.ndarray, footprint: float = 0.0) -> CentreLine:
    """The road of arcs through the points' (x, y) (module docstring): a CentreLine."""
    xy = points[:, :2]
    d = np.diff(xy, axis=0)
    c = np.hypot(d[:, 0], d[:, 1])
    chi = np.arctan2(d[:, 1], d[:, 0])
    n = len(xy)
    at_vertex = np.full(n, np.nan)  # the circle through each interior point and its neighbours
    for j in range(1, n - 1):
        at_vertex[j] = _circle_curvature(xy[j - 1], xy[j], xy[j + 1])
    kappa = np.array([_segment_curvature(at_vertex, i) for i in range(n - 1)])
    half = np.clip(kappa * c / 2, -1.0, 1.0)
    length = np.where(np.abs(half) < 1e-12, c, 2 * np.arcsin(half) / np.where(
        kappa == 0, 1.0, kappa))
    kappa = _merged(kappa, length)
    theta0 = chi[0] - math.asin(float(np.clip(kappa[0] * c[0] / 2, -1, 1)))
    s = np.r_[0.0, np.cumsum(length)]
    return CentreLine(s, kappa, float(xy[0, 0]), float(xy[0, 1]), float(theta0),
                      points[:, 2].copy(), points[:, 3].copy(), footprint)


def _segment_curvature(at_vertex: np.ndarray, i: int) -> float:
    """The curvature of segment i (between points i and i + 1) from the circles at its two
    ends: their mean where they agree; else the one that agrees with the circle beyond it
    (the other end is where a straight meets an arc, its circle a mix of both)."""
    def at(j: int) -> float:
        return at_vertex[j] if 0 <= j < at_vertex.size else math.nan

    a, b = at(i), at(i + 1)
    if math.isnan(a) or math.isnan(b):
        return b if math.isnan(a) else a
    if abs(a - b) <= SAME_CURVATURE:
        return (a + b) / 2
    left, right = abs(at(i - 1) - a), abs(at(i + 2) - b)
    left, right = (math.inf if math.isnan(v) else v for v in (left, right))
    return a if left <= right else b


def _merged(kappa: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Each arc's curvature replaced by the mean of its piece: runs of arcs within
    SAME_CURVATURE of the run's (length-weighted) mean."""
    out, start = kappa.copy(), 0
    total, weight = kappa[0] * length[0], length[0]
    for i in range(1, kappa.size + 1):
        if i < kappa.size and abs(kappa[i] - total / weight) <= SAME_CURVATURE:
            total, weight = total + kappa[i] * length[i], weight + length[i]
            continue
        out[start:i] = total / weight
        if i < kappa.size:
            start, total, weight = i, kappa[i] * length[i], length[i]
    return out


def _circle_curvature(a, b, c) -> float:
    """Signed curvature of the circle through three points (0 if they are on a line)."""
    ab, bc, ca = (np.hypot(*(q - p)) for p, q in ((a, b), (b, c), (c, a)))
    cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return 0.0 if ab * bc * ca == 0 else 2 * cross / (ab * bc * ca)


@lru_cache(maxsize=16)
def _road(path: str, mtime: float, size: int, smoothing: float, spacing: float) -> CentreLine:
    return arcs(smoothed(read_points(path), smoothing, spacing))


def load(path: str, smoothing: float, spacing: float, footprint: float) -> CentreLine:
    """The road of the CSV at ``path`` (read once per file version and settings), with the
    car's ``footprint`` [m]."""
    try:
        info = os.stat(path)
        version = (info.st_mtime, info.st_size)
    except OSError:
        version = (0.0, 0)
    line = _road(str(path), *version, float(smoothing), float(spacing))
    return CentreLine(line.s, line.kappa, line.x0, line.y0, line.heading0, line.right,
                      line.left, footprint)


def check(road: CentreLine, path: str, footprint_text: str) -> None:
    """A ProblemError unless the road leaves room for the car's footprint at every point and
    1 - n kappa > 0 between its edges (the curvilinear coordinates hold)."""
    for name, edge in (("w_tr_left_m", road.left), ("w_tr_right_m", road.right)):
        room = edge - road.footprint
        if np.min(room) <= 0:
            i = int(np.argmin(room))
            raise _bad(path, f"at s = {road.s[i]:.2f} m {name} "
                               f"{edge[i]:.3g} m leaves no room for the car: it must be > "
                               f"{footprint_text}")
    k = road.kappa
    inner = np.where(k > 0, np.minimum(road.left[:-1], road.left[1:]),
                     np.minimum(road.right[:-1], road.right[1:]))
    fold = np.abs(k) * inner
    if np.max(fold) >= 1:
        i = int(np.argmax(fold))
        raise _bad(path, f"at s = {road.s[i]:.2f} m the centre line's "
                           f"radius {1 / abs(k[i]):.3g} m is smaller than the distance "
                           f"{inner[i]:.3g} m to the inner edge: the inner edge folds (smooth "
                           "the line more, manoeuvre.smoothing, or narrow the road)")
