"""Tyre laws behind registries, and :class:`TyreModel`, the structure of a tyre.

A tyre is one grip curve D(F_z) (``GRIP_CURVES``), one lateral force law F_y(alpha, F_z)
that reaches (magic formula) or approaches (Dugoff) that D (``FORCE_LAWS``), and one
combined-slip model for the free-speed manoeuvres (``COMBINED``). Each registry maps the
YAML ``type`` to the law's class, one module each; ``base`` states the contract every law
keeps. Every formula works on floats, numpy arrays (where noted) and CasADi symbols alike.

Adding a law: one module here with its class (``name``, ``params`` and the contract's
methods), its class in the registry below, and its schema class in the ``tyre`` unions of
``config/schema.py``.
"""
from __future__ import annotations

from dataclasses import dataclass

from ...config.schema import Tyre
from ..layout import Layout
from .base import CombinedModel, ForceLaw, GripCurve
from .combined_magic_formula import (MagicFormulaCombined, combined_weights,
                                     longitudinal_magic_formula, slip_ratio_of)
from .dugoff import DugoffLaw, dugoff
from .ellipse import FrictionEllipse
from .linear_load_sensitivity import LinearLoadSensitivityCurve, linear_load_sensitivity
from .magic_formula import MagicFormulaLaw, magic_formula
from .table import ConcaveTable, TableCurve

__all__ = ["GRIP_CURVES", "FORCE_LAWS", "COMBINED", "TyreModel", "GripCurve", "ForceLaw",
           "CombinedModel", "ConcaveTable", "linear_load_sensitivity", "magic_formula",
           "dugoff", "combined_weights", "longitudinal_magic_formula", "slip_ratio_of"]


def _by_name(*laws: type) -> dict[str, type]:
    return {law.name: law for law in laws}


GRIP_CURVES: dict[str, type[GripCurve]] = _by_name(
    LinearLoadSensitivityCurve,
    TableCurve,
)
"""``tyre.grip.type`` -> the grip curve."""

FORCE_LAWS: dict[str, type[ForceLaw]] = _by_name(
    MagicFormulaLaw,
    DugoffLaw,
)
"""``tyre.law.type`` -> the lateral force law."""

COMBINED: dict[str, type[CombinedModel]] = _by_name(
    FrictionEllipse,
    MagicFormulaCombined,
)
"""``tyre.combined.type`` -> the combined-slip model (free speed; the constant-speed models
have no longitudinal force)."""


@dataclass(frozen=True)
class TyreModel:
    """Structure of a tyre (which curve, with its table size; which law; which combined-slip
    model); the values come as parameters.

    ``params`` is the parameter layout with the YAML source of each value, so the same
    symbolic model serves every parameter set (sweeps re-solve without rebuilding).
    """

    grip_curve: GripCurve
    law: ForceLaw
    combined: CombinedModel
    """How longitudinal and lateral grip combine at free speed."""

    @classmethod
    def of(cls, tyre: Tyre) -> "TyreModel":
        """The structure of a validated ``tyre`` section."""
        return cls(GRIP_CURVES[tyre.grip.type].of(tyre.grip),
                   FORCE_LAWS[tyre.law.type].of(tyre.law),
                   COMBINED[tyre.combined.type].of(tyre.combined))

    @property
    def params(self) -> Layout:
        """The grip curve's parameters, then the force law's."""
        return Layout(self.grip_curve.params + self.law.params)

    @property
    def combined_params(self) -> Layout:
        """The parameters of the combined-slip model (the free-speed models' own: none for
        the ellipse)."""
        return Layout(self.combined.params)

    def grip(self, Fz, q: dict):
        """D(F_z) [N] given the parameter dict ``q`` (name -> symbol or float)."""
        return self.grip_curve.grip(Fz, q)

    def force(self, alpha, Fz, q: dict):
        """Lateral force F_y(alpha, F_z) of one tyre [N]."""
        return self.law.force(alpha, Fz, self.grip(Fz, q), q)

    @property
    def twice_differentiable(self) -> bool:
        """Whether F_y is C2 in the slip and the load (``ForceLaw.twice_differentiable``)."""
        return self.law.twice_differentiable

    def slip_limit(self, q: dict):
        """Largest allowed |alpha| [rad]: the stable side of the curve."""
        return self.law.slip_limit(q)
