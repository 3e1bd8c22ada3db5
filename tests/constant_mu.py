"""A test-only grip curve (tests/test_architecture.py): D = mu F_z, a friction coefficient
that does not depend on the load.

It is the whole of what adding a tyre law takes: this file, with its YAML class beside the
law, and one ``tyres.register`` call.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

from pydantic import Field

from uturn_ocp.config.frozen import _Frozen
from uturn_ocp.models.layout import Entry
from uturn_ocp.models.tyres import GripCurve

NAME = "constant_mu"


class ConstantMu(_Frozen):
    """D = mu F_z."""

    type: Literal["constant_mu"]
    mu: Annotated[float, Field(ge=0.01, le=5)] = Field(description="mu, friction coefficient [-]")
    longitudinal_ratio: Annotated[float, Field(gt=0.2, le=3)] = Field(
        default=1.0, description="mu_x / mu_y (free-speed manoeuvres) [-]")


@dataclass(frozen=True)
class ConstantMuCurve(GripCurve):
    name: ClassVar[str] = NAME
    schema: ClassVar[type] = ConstantMu

    @property
    def params(self) -> tuple[Entry, ...]:
        return (Entry("mu_const", "-", "friction coefficient", source="tyre.grip.mu"),)

    def grip(self, Fz, q: dict):
        return q["mu_const"] * Fz

    def check(self, problem, fz_max: float, changed: list[str]) -> None:
        """mu > 0 (the schema's bound): D is positive and increasing at every load."""
