"""The grip curve through measured points (F_z,i, D_i): a smooth, concave soft-ramp table."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from ...config.errors import ProblemError
from ...config.frozen import _Frozen
from ...config.schema import value_at
from ..layout import Entry
from .base import LOAD_KEYS, GripCurve, key_values


def _soft_ramp(x, eps):
    """(x + sqrt(x^2 + eps^2)) / 2: a smooth, convex max(x, 0) with curvature width eps."""
    return 0.5 * (x + (x * x + eps * eps) ** 0.5)


@dataclass(frozen=True)
class ConcaveTable:
    """A smooth grip curve through measured points (F_z,i, D_i).

    D(F) = c0 + c1 F + sum_i w_i rho(F - K_i) over the interior knots K_i, with rho the soft
    ramp above. The coefficients are solved so the curve passes exactly through every point;
    it is C-infinity, and concave everywhere iff every w_i <= 0 (rho is convex). Beyond the
    table it continues linearly with the end slopes.
    """

    knots: tuple[float, ...]
    eps: tuple[float, ...]
    coeffs: tuple[float, ...]  # c0, c1, w_1 .. w_{n-2}

    @classmethod
    def fit(cls, fz, d) -> "ConcaveTable":
        fz, d = np.asarray(fz, float), np.asarray(d, float)
        knots = fz[1:-1]
        gaps = np.diff(fz)
        eps = 0.25 * np.minimum(gaps[:-1], gaps[1:])
        basis = np.column_stack([np.ones_like(fz), fz] +
                                [_soft_ramp(fz - k, e) for k, e in zip(knots, eps)])
        coeffs = np.linalg.solve(basis, d)
        return cls(tuple(knots), tuple(eps), tuple(coeffs))

    def is_concave(self) -> bool:
        w = np.asarray(self.coeffs[2:])
        scale = abs(self.coeffs[1]) + np.abs(w).sum()
        return bool(np.all(w <= 1e-12 * scale))

    @property
    def params(self) -> list[float]:
        return [*self.knots, *self.eps, *self.coeffs]

    @staticmethod
    def evaluate(Fz, params, n_points: int):
        """D(F_z) from a flat parameter vector (knots, eps, coeffs); symbolic or numeric."""
        m = n_points - 2
        knots, eps, c = params[:m], params[m:2 * m], params[2 * m:]
        out = c[0] + c[1] * Fz
        for i in range(m):
            out = out + c[2 + i] * _soft_ramp(Fz - knots[i], eps[i])
        return out

    def numeric(self, Fz):
        return self.evaluate(np.asarray(Fz, float), self.params, len(self.knots) + 2)

    def slope(self, Fz):
        """dD/dF_z [-], numpy only (used by validation)."""
        Fz = np.asarray(Fz, float)
        out = np.full_like(Fz, self.coeffs[1])
        for k, e, w in zip(self.knots, self.eps, self.coeffs[2:]):
            x = Fz - k
            out += w * 0.5 * (1 + x / np.sqrt(x * x + e * e))
        return out


def _fitted(problem) -> list[float]:
    g = problem.tyre.grip
    return _fit(tuple(g.fz), tuple(g.fy_max))


@lru_cache(maxsize=64)
def _fit(fz: tuple, fy_max: tuple) -> list[float]:
    return ConcaveTable.fit(fz, fy_max).params


class GripTable(_Frozen):
    """Measured points (F_z, D) interpolated smoothly, monotonically and concavely."""

    type: Literal["table"]
    fz: list[float] = Field(min_length=3, description="vertical loads F_z [N], increasing")
    fy_max: list[float] = Field(min_length=3, description="peak lateral force D at each load [N]")
    longitudinal_ratio: Annotated[float, Field(gt=0.2, le=3)] = Field(
        default=1.0, description="mu_x / mu_y, longitudinal over lateral grip: the friction "
        "ellipse's D_x = ratio x D(F_z) (free-speed manoeuvres) [-]")


@dataclass(frozen=True)
class TableCurve(GripCurve):
    """:class:`ConcaveTable` of ``n_points`` points, its knots, widths and coefficients the
    parameters."""

    name: ClassVar[str] = "table"
    schema: ClassVar[type] = GripTable
    n_points: int = 3
    """The table size (the schema's smallest is 3 points: one interior knot)."""

    @classmethod
    def of(cls, section) -> "TableCurve":
        return cls(len(section.fz))

    @property
    def params(self) -> tuple[Entry, ...]:
        """The knots, widths and coefficients, derived from the YAML points by
        :meth:`ConcaveTable.fit` (the values are linear in ``tyre.grip.fy_max``)."""
        m = self.n_points - 2

        def entry(name: str, i: int, unit: str, what: str) -> Entry:
            return Entry(name, unit, f"grip table {what}", source="tyre.grip",
                         derive=lambda problem, k=i: _fitted(problem)[k])

        return (tuple(entry(f"table_knot_{i}", i, "N", "interior knot") for i in range(m))
                + tuple(entry(f"table_eps_{i}", m + i, "N", "soft-ramp width")
                        for i in range(m))
                + tuple(entry(f"table_coeff_{i}", 2 * m + i, "-", "coefficient")
                        for i in range(m + 2)))

    def grip(self, Fz, q: dict):
        return ConcaveTable.evaluate(Fz, [q[e.name] for e in self.params], self.n_points)

    def load_range(self, section) -> tuple[float, float]:
        return float(section.fz[0]), float(section.fz[-1])

    def check(self, problem, fz_max: float, changed: list[str]) -> None:
        """The points increase in load and in D, and their curve is concave, positive and
        increasing up to ``fz_max``."""
        grip = problem.tyre.grip
        reach = (f"up to {fz_max:.0f} N, the largest wheel load this car can reach "
                 f"({key_values(problem, LOAD_KEYS, '')})")
        fz, d_points = np.asarray(grip.fz), np.asarray(grip.fy_max)
        if fz.size != d_points.size:
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               f"must have as many points as tyre.grip.fz ({fz.size})")
        if np.any(np.diff(fz) <= 0) or fz[0] < 0:
            raise ProblemError("tyre.grip.fz", grip.fz,
                               "must be >= 0 and strictly increasing [N]")
        if np.any(np.diff(d_points) <= 0):
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               "must increase strictly with load (a monotone grip curve)")
        table = ConcaveTable.fit(fz, d_points)
        if not table.is_concave():
            raise ProblemError("tyre.grip.fy_max", grip.fy_max, "must be concave in load "
                               "(each slope no steeper than the one before)")
        loads = np.linspace(fz_max * 1e-3, fz_max, 400)
        if np.min(table.numeric(loads)) <= 0 or np.min(table.slope(loads)) <= 0:
            key = next((k for k in changed if k in LOAD_KEYS), "tyre.grip.fy_max")
            value = value_at(problem, key) if key in LOAD_KEYS else grip.fy_max
            raise ProblemError(key, value, f"must give a positive, increasing D(F_z) {reach} "
                               "from the grip table tyre.grip")
