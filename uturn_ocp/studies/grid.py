"""What a sweep is: a base problem and axes (dotted keys and their values); several axes make a
full grid, walked so that consecutive points are neighbours and cut into continuation chains.
Every point is validated like a problem file before anything is solved."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..config.errors import ArgumentError
from ..config.loader import override
from ..config.schema import Problem
from .. import ocp


MAX_POINTS = 100_000
"""Largest sweep grid [points] (each point is a solve per model: 100 000 points are about a
day of solves on two workers)."""


def check_size(count: int, what: str = "axes") -> int:
    """``count`` if it is at most MAX_POINTS; else an ArgumentError naming ``what``."""
    if count > MAX_POINTS:
        raise ArgumentError(what, count, f"the sweep grid may have at most {MAX_POINTS} points")
    return count


@dataclass(frozen=True)
class Axis:
    """One swept quantity: a dotted key into the problem (e.g. ``vehicle.mass``) and values."""

    key: str
    values: tuple

    @classmethod
    def linspace(cls, key: str, start: float, stop: float, count: int) -> "Axis":
        """``count`` evenly spaced values from ``start`` to ``stop``, both ends included."""
        check_size(count, "count")
        return cls(key, tuple(float(v) for v in np.linspace(start, stop, count)))


@dataclass(frozen=True)
class Point:
    """One design of the sweep: its index in walking order, swept values and the problem."""

    index: int
    values: tuple
    problem: Problem


def serpentine(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Grid indices in boustrophedon order: every step changes one index by one."""
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    out = []
    for i in range(shape[0]):
        inner = serpentine(shape[1:])
        out += [(i, *rest) for rest in (inner if i % 2 == 0 else inner[::-1])]
    return out


def points(base: Problem, axes: Sequence[Axis], source: str = "<sweep>") -> list[Point]:
    """Every grid point as a validated problem, in walking order; the first invalid point
    raises a ProblemError naming the point."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise ArgumentError("axes", keys, "each key may be swept once")
    check_size(int(np.prod([len(a.values) for a in axes], dtype=float)))
    out = []
    for n, grid_index in enumerate(serpentine([len(a.values) for a in axes])):
        values = tuple(a.values[i] for a, i in zip(axes, grid_index))
        at = ", ".join(f"{k}={v!r}" for k, v in zip(keys, values))
        where = f"{source} (sweep point {at})"
        problem = ocp.check(override(base, dict(zip(keys, values)), where), where)
        out.append(Point(n, values, problem))
    return out


def chains(count: int, segments: int) -> list[range]:
    """``count`` walking-order indices cut into ``segments`` contiguous, near-equal chains."""
    segments = max(1, min(segments, count))
    edges = np.linspace(0, count, segments + 1).round().astype(int)
    return [range(a, b) for a, b in zip(edges[:-1], edges[1:])]
