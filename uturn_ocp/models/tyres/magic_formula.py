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


def magic_formula(alpha, D, C, alpha_peak, camber_thrust=0.0):
    """F_y = D sin(C atan(B (alpha + S_H))), B = tan(pi/(2C)) / alpha_peak [N].

    The peak D is reached at alpha = alpha_peak - S_H for every load (C in (1, 2)). Camber
    enters as Pacejka's horizontal shift S_H = F_gamma / (B C D), the slip that gives the
    camber thrust ``camber_thrust`` F_gamma [N] at zero slip to first order (MF 6.1's
    4.E27 with S_Vg = 0): the curve moves, its peak D stays. 0 (a float) leaves the
    pure-slip expression exactly as it was.
    """
    B = ca.tan(math.pi / (2 * C)) / alpha_peak
    if not (isinstance(camber_thrust, (int, float)) and camber_thrust == 0):
        alpha = alpha + camber_thrust / (B * C * D)
    return D * ca.sin(C * ca.atan(B * alpha))


def camber_thrust(c_gamma, Fz, gamma):
    """F_gamma = c_gamma F_z gamma [N]: the camber thrust at zero slip of a camber stiffness
    ``c_gamma`` per unit load [1/rad]; exactly 0.0 (a float) when ``gamma`` is."""
    if isinstance(gamma, (int, float)) and gamma == 0:
        return 0.0
    return c_gamma * Fz * gamma


CAMBER_STIFFNESS = Field(
    default=0.0, description="c_gamma, camber stiffness per unit load C_gamma / F_z [1/rad]: "
    "the camber thrust F_y = c_gamma F_z gamma at zero slip (gamma > 0, the top of the wheel "
    "leaning to the left, pushes left); 0 (default): no camber effect")


class MagicFormula(_Frozen):
    """F_y = D(F_z) sin(C atan(B alpha)) with B = tan(pi/(2C))/alpha_peak."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(default=1.45, description="C, shape factor [-]")
    alpha_peak: SteerAngle = Field(description="alpha_peak, slip angle of peak force [rad]")
    camber_stiffness: Annotated[float, Field(ge=-5, le=5)] = CAMBER_STIFFNESS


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
                  source="tyre.law.alpha_peak"),
            Entry("c_gamma", "1/rad", "camber stiffness per unit load",
                  source="tyre.law.camber_stiffness"))

    def force(self, alpha, Fz, D, q: dict, gamma=0.0):
        return magic_formula(alpha, D, q["mf_shape"], q["alpha_peak"],
                             camber_thrust(q["c_gamma"], Fz, gamma))

    def slip_limit(self, q: dict, Fz=None):
        return q["alpha_peak"]
