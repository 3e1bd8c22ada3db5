"""Tyre laws behind registries, and :class:`TyreModel`, the structure of a tyre.

A tyre is one grip curve D(F_z) (``GRIP_CURVES``), one lateral force law F_y(alpha, F_z)
that reaches (magic formula) or approaches (Dugoff) that D (``FORCE_LAWS``), and one
combined-slip model for the free-speed manoeuvres (``COMBINED``). Each registry maps the
YAML ``type`` to the law's class, one module each; ``base`` states the contract every law
keeps. Every formula works on floats, numpy arrays (where noted) and CasADi symbols alike.

Adding a law: one module here with its class (``name``, ``schema``, its YAML class, beside it
in the module; ``params`` and the contract's methods) and its class in one of the
``register`` lines below (or one :func:`register` call of your own), which puts the law
into its registry and its YAML class into the problem schema's union at ``tyre.grip``,
``tyre.law`` or ``tyre.combined`` (``config.schema.register``).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ...config import schema
from ...config.errors import ArgumentError
from ...config.schema import Tyre
from ...config.unions import tag_of
from ..blocks import SIDES
from ..layout import Layout
from .base import CombinedModel, ForceLaw, GripCurve
from .combined_magic_formula import (MagicFormulaCombined, combined_weights,
                                     longitudinal_magic_formula, slip_ratio_of)
from .dugoff import DugoffLaw, dugoff
from .ellipse import FrictionEllipse
from .linear_load_sensitivity import LinearLoadSensitivityCurve, linear_load_sensitivity
from .magic_formula import MagicFormulaLaw, magic_formula
from .mf61_law import TirCombinedModel, TirGripCurve, TirLateralLaw, check_parts
from .relaxation import Relaxation
from .table import ConcaveTable, TableCurve

__all__ = ["GRIP_CURVES", "FORCE_LAWS", "COMBINED", "register", "unregister", "TyreModel",
           "GripCurve", "ForceLaw", "CombinedModel", "ConcaveTable", "linear_load_sensitivity",
           "magic_formula", "dugoff", "combined_weights", "longitudinal_magic_formula",
           "slip_ratio_of", "check_parts", "longitudinal_ratio"]


GRIP_CURVES: dict[str, type[GripCurve]] = {}
"""``tyre.grip.type`` -> the grip curve."""

FORCE_LAWS: dict[str, type[ForceLaw]] = {}
"""``tyre.law.type`` -> the lateral force law."""

COMBINED: dict[str, type[CombinedModel]] = {}
"""``tyre.combined.type`` -> the combined-slip model (free speed; the constant-speed models
have no longitudinal force)."""

_KINDS = ((GripCurve, "tyre.grip", GRIP_CURVES), (ForceLaw, "tyre.law", FORCE_LAWS),
          (CombinedModel, "tyre.combined", COMBINED))
"""Each kind of law: its base class, its YAML section and its registry."""


def _kind(law: type) -> tuple[str, dict]:
    for base, section, laws in _KINDS:
        if isinstance(law, type) and issubclass(law, base):
            return section, laws
    raise ArgumentError("law", law, "must be a GripCurve, ForceLaw or CombinedModel class")


def register(*laws: type) -> None:
    """Add tyre laws of one kind: each class under its ``name`` in its registry, and its YAML
    class, ``law.schema`` (whose ``type`` literal is that name), to the schema's union at its
    section."""
    section, registry = _kind(laws[0])
    for law in laws:
        if _kind(law)[1] is not registry or tag_of(law.schema) != law.name:
            raise ArgumentError("law", law, f"must be of the kind of {laws[0].__name__}, with a "
                                            f"YAML class `schema` whose `type` is "
                                            f"Literal[{law.name!r}], its `name`")
    schema.register(section, *(law.schema for law in laws))
    registry.update({law.name: law for law in laws})


def unregister(*laws: type) -> None:
    """Take tyre laws out of their registry and the schema again (a test's own)."""
    for law in laws:
        section, registry = _kind(law)
        registry.pop(law.name, None)
        schema.unregister(section, law.name)


register(LinearLoadSensitivityCurve, TableCurve, TirGripCurve)
register(MagicFormulaLaw, DugoffLaw, TirLateralLaw)
register(FrictionEllipse, MagicFormulaCombined, TirCombinedModel)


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
    relaxation: Relaxation | None = None
    """The lag of each tyre's slip angle (``tyre.relaxation_length``; None: no lag): the
    models then carry each tyre's transient slip angle as a state (``relaxation.STATES``)."""

    @classmethod
    def of(cls, tyre: Tyre) -> "TyreModel":
        """The structure of a validated ``tyre`` section."""
        return cls(GRIP_CURVES[tyre.grip.type].of(tyre.grip),
                   FORCE_LAWS[tyre.law.type].of(tyre.law, tyre),
                   COMBINED[tyre.combined.type].of(tyre.combined),
                   Relaxation.of(tyre))

    @property
    def params(self) -> Layout:
        """The grip curve's parameters, then the force law's, then the relaxation's (an entry
        two declare, the file's coefficients of ``tyre.tir``, once)."""
        relaxation = self.relaxation.params if self.relaxation is not None else ()
        return Layout(tuple(dict.fromkeys(self.grip_curve.params + self.law.params
                                          + relaxation)))

    @property
    def combined_params(self) -> Layout:
        """The parameters of the combined-slip model not in :attr:`params` (the free-speed
        models' own: none for the ellipse)."""
        return Layout(tuple(e for e in dict.fromkeys(self.combined.params)
                            if e not in self.params.entries))

    def grip(self, Fz, q: dict):
        """D(F_z) [N] given the parameter dict ``q`` (name -> symbol or float)."""
        return self.grip_curve.grip(Fz, q)

    def forces(self, alpha, Fz, q: dict, gamma=(0.0,) * 4) -> list:
        """F_y [N] of the four ``WHEELS`` at slip angles ``alpha``, loads ``Fz`` and cambers
        ``gamma`` (each (4,)), each wheel on its side (:meth:`force`). A wheel given the very
        same slip, load and camber objects as an earlier one (a bicycle's axle) shares its
        expression where the tyre is not handed."""
        alpha, Fz, gamma = ([v[i] for i in range(4)] for v in (alpha, Fz, gamma))
        out = []
        for i in range(4):
            twin = None if self.handed else next(
                (j for j in range(i)
                 if alpha[j] is alpha[i] and Fz[j] is Fz[i] and gamma[j] is gamma[i]), None)
            out.append(self.force(alpha[i], Fz[i], q, gamma[i], SIDES[i]) if twin is None
                       else out[twin])
        return out

    def force(self, alpha, Fz, q: dict, gamma=0.0, side=1.0):
        """Lateral force F_y(alpha, F_z, gamma) of one tyre [N] (signs: ``ForceLaw.force``) on
        a wheel of side ``side`` (+1 left, -1 right, a number): the law's tyre is a left one,
        and a right wheel's is its mirror image -F_y(-alpha, -gamma) (as MF-Tyre mirrors a
        property file used on the other side) where the law is ``handed``."""
        if side < 0 and self.handed:
            return -self.law.force(-alpha, Fz, self.grip(Fz, q), q, -gamma)
        return self.law.force(alpha, Fz, self.grip(Fz, q), q, gamma)

    @property
    def twice_differentiable(self) -> bool:
        """Whether F_y is C2 in the slip and the load (``ForceLaw.twice_differentiable``)."""
        return self.law.twice_differentiable

    def slip_limit(self, q: dict, Fz=None, side=1.0):
        """Largest allowed |alpha| [rad]: the stable side of the curve (at load ``Fz`` [N]
        where the law's limit depends on it: ``ForceLaw.load_dependent_slip``), of the mirror
        image on a right wheel (``side`` -1) where the law is ``handed``."""
        if self.handed:
            return self.law.slip_limit(q, Fz, side)
        return self.law.slip_limit(q, Fz)

    @property
    def handed(self) -> bool:
        """Whether a right wheel's tyre differs from the left one (``ForceLaw.handed``)."""
        return self.law.handed

    def combined_forces(self, alpha, kappa, Fx, Fy0, D_x, q: dict, Fz):
        """(F_y, residual) of the four ``WHEELS`` combined by ``combined``
        (``CombinedModel.forces``), each on its side: where the tyre is handed a right wheel's
        is the mirror image, F_y(alpha, kappa) = -F_y,left(-alpha, kappa) from its own
        (mirrored) pure-slip force, its F_x the left one's at -alpha."""
        if not self.handed:
            return self.combined.forces(alpha, kappa, Fx, Fy0, D_x, q, Fz)
        mirror = [SIDES[i] * alpha[i] for i in range(4)], [SIDES[i] * Fy0[i] for i in range(4)]
        Fy, residual = self.combined.forces(mirror[0], kappa, Fx, mirror[1], D_x, q, Fz)
        return ca.vertcat(*[SIDES[i] * Fy[i] for i in range(4)]), residual

    @property
    def load_dependent_slip(self) -> bool:
        """Whether the slip limit depends on the tyre's load (``ForceLaw``)."""
        return self.law.load_dependent_slip


def longitudinal_ratio(problem) -> float:
    """lambda = D_x / D [-] of a problem's tyre (``GripCurve.longitudinal_ratio``)."""
    return TyreModel.of(problem.tyre).grip_curve.longitudinal_ratio(problem)
