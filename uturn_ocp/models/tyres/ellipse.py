"""Combined grip as the friction ellipse: the lateral force is the pure-slip law's and
(F_x / D_x)^2 + (F_y / D)^2 <= 1 bounds both (a path limit of the free-speed models)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import casadi as ca

from ...config.frozen import _Frozen
from ..layout import Entry
from .base import CombinedModel


class Ellipse(_Frozen):
    """Combined grip as the friction ellipse (F_x/D_x)^2 + (F_y/D)^2 <= 1 with D_x =
    longitudinal_ratio D(F_z); the lateral force is the pure-slip law's."""

    type: Literal["ellipse"]


@dataclass(frozen=True)
class FrictionEllipse(CombinedModel):
    """No slip ratios and no parameters of its own: D_x = lambda D(F_z), lambda the grip
    section's ``longitudinal_ratio`` (a vehicle parameter of the free-speed models)."""

    name: ClassVar[str] = "ellipse"
    schema: ClassVar[type] = Ellipse
    slip_ratios: ClassVar[bool] = False

    @property
    def params(self) -> tuple[Entry, ...]:
        return ()

    def forces(self, alpha, kappa, Fx, Fy0, D_x, q: dict, Fz=None):
        return ca.vertcat(*Fy0), ca.SX(0, 1)
