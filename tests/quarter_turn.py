"""A test-only manoeuvre (tests/test_architecture.py): the constant-speed turn through at most
a quarter of a circle, exit straight, minimum time; its YAML has no ``exit`` or ``objective``.

It is the whole of what adding a manoeuvre takes: this file, with its YAML class beside its
structure class, and one ``ocp.register`` call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

from pydantic import Field

from uturn_ocp.config.frozen import _Frozen
from uturn_ocp.ocp import UTurn

NAME = "quarter_turn"


class QuarterTurnSection(_Frozen):
    """A constant-speed turn of at most 90 deg, exit straight, minimum time."""

    type: Literal["quarter_turn"]
    speed: Annotated[float, Field(ge=2, le=100)] = Field(description="V, constant speed [m/s]")
    heading_change: Annotated[float, Field(gt=0, le=math.pi / 2)] = Field(
        default=math.pi / 2, description="final course angle psi + beta [rad]")


@dataclass(frozen=True)
class QuarterTurn(UTurn):
    """The U-turn's NLP with the exit straight and the time objective, whatever the turn."""

    name: ClassVar[str] = NAME
    schema: ClassVar[type] = QuarterTurnSection

    @classmethod
    def of(cls, problem) -> "QuarterTurn":
        return cls()
