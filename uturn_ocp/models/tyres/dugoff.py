"""The paper's lateral force law: Dugoff's lambda model, linear up to saturation, then
approaching D(F_z)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import casadi as ca
from pydantic import Field

from ...config.frozen import _Frozen
from ...config.schema import SteerAngle
from ..layout import Entry
from .base import ForceLaw
from .magic_formula import CAMBER_STIFFNESS, camber_thrust

_DUGOFF_EPS = 1e-8


def dugoff(alpha, Fz, D, c_alpha):
    """The paper's lambda model with mu F_z = D(F_z) and C_alpha = c_alpha F_z [N].

    lambda = mu F_z / (2 C_alpha |tan alpha|); f = (2 - lambda) lambda for lambda < 1, else 1;
    F_y = C_alpha tan(alpha) f. Written with q = 2 C_alpha |tan alpha| so nothing divides by a
    vanishing slip: F_y = C_alpha tan alpha while q <= D, else sign(alpha) (D - D^2 / (2 q)).
    Value and slope are continuous at q = D; |tan alpha| is smoothed by _DUGOFF_EPS so the
    expression is differentiable at alpha = 0.
    """
    tan_a = ca.tan(alpha)
    abs_tan = ca.sqrt(tan_a * tan_a + _DUGOFF_EPS ** 2)
    C_alpha = c_alpha * Fz
    q = 2 * C_alpha * abs_tan
    q_safe = ca.fmax(q, ca.fmax(D, 1e-9))
    saturated = (tan_a / abs_tan) * (D - D * D / (2 * q_safe))
    return ca.if_else(q <= D, C_alpha * tan_a, saturated)


class Dugoff(_Frozen):
    """The paper's lambda model with mu = D(F_z)/F_z and C_alpha = c_alpha F_z."""

    type: Literal["dugoff"]
    cornering_stiffness: Annotated[float, Field(ge=0.1, le=200)] = Field(
        description="c_alpha, cornering stiffness per unit load C_alpha/F_z [1/rad]"
    )
    slip_limit: SteerAngle = Field(description="largest allowed |alpha| [rad]")
    camber_stiffness: Annotated[float, Field(ge=-5, le=5)] = CAMBER_STIFFNESS


@dataclass(frozen=True)
class DugoffLaw(ForceLaw):
    """:func:`dugoff` with the cornering stiffness per unit load as a parameter; its slip
    limit is a parameter of its own (the law has no peak). Its curvature jumps at
    saturation, q = D, so it is not twice differentiable: second-order results such as
    parametric sensitivities are approximate where tyres cross it."""

    name: ClassVar[str] = "dugoff"
    schema: ClassVar[type] = Dugoff
    twice_differentiable: ClassVar[bool] = False

    @property
    def params(self) -> tuple[Entry, ...]:
        return (
            Entry("c_alpha", "1/rad", "cornering stiffness per unit load",
                  source="tyre.law.cornering_stiffness"),
            Entry("slip_limit", "rad", "largest allowed |alpha|", source="tyre.law.slip_limit"),
            Entry("c_gamma", "1/rad", "camber stiffness per unit load",
                  source="tyre.law.camber_stiffness"))

    def force(self, alpha, Fz, D, q: dict, gamma=0.0):
        """Camber as an equivalent slip: alpha + (c_gamma / c_alpha) gamma, which gives the
        camber thrust c_gamma F_z gamma at zero slip to first order (the curve moves, its
        saturation D stays)."""
        thrust = camber_thrust(q["c_gamma"], Fz, gamma)
        if not (isinstance(thrust, float) and thrust == 0):
            alpha = alpha + thrust / (q["c_alpha"] * Fz)
        return dugoff(alpha, Fz, D, q["c_alpha"])

    def slip_limit(self, q: dict, Fz=None):
        return q["slip_limit"]
