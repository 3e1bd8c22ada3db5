"""The lateral force law F_y = D sin(C atan(B alpha)): Pacejka's magic formula, peak at
alpha_peak for every load."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import casadi as ca
from pydantic import Field

from ...config.frozen import _Frozen
from ...config.schema import SteerAngle
from ..layout import Entry
from .base import ForceLaw


def magic_formula(alpha, D, C, alpha_peak):
    """F_y = D sin(C atan(B alpha)), B = tan(pi/(2C)) / alpha_peak [N].

    The peak D is reached at alpha = alpha_peak for every load (C in (1, 2)).
    """
    B = ca.tan(math.pi / (2 * C)) / alpha_peak
    return D * ca.sin(C * ca.atan(B * alpha))


class MagicFormula(_Frozen):
    """F_y = D(F_z) sin(C atan(B alpha)) with B = tan(pi/(2C))/alpha_peak."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(default=1.45, description="C, shape factor [-]")
    alpha_peak: SteerAngle = Field(description="alpha_peak, slip angle of peak force [rad]")


@dataclass(frozen=True)
class MagicFormulaLaw(ForceLaw):
    """:func:`magic_formula` with the shape factor and the peak slip angle as parameters; the
    slip limit is the peak (the stable side of the curve). C-infinity."""

    name: ClassVar[str] = "magic_formula"
    schema: ClassVar[type] = MagicFormula
    twice_differentiable: ClassVar[bool] = True
    reaches_grip: ClassVar[bool] = True

    @property
    def params(self) -> tuple[Entry, ...]:
        return (
            Entry("mf_shape", "-", "magic-formula shape factor C", source="tyre.law.shape"),
            Entry("alpha_peak", "rad", "slip angle of the peak force",
                  source="tyre.law.alpha_peak"))

    def force(self, alpha, Fz, D, q: dict):
        return magic_formula(alpha, D, q["mf_shape"], q["alpha_peak"])

    def slip_limit(self, q: dict):
        return q["alpha_peak"]
