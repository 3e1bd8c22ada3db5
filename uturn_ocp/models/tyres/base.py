"""The contracts of the three kinds of tyre law: a grip curve, a lateral force law and a
combined-slip model.

Each law is a frozen dataclass (hashable: a :class:`~uturn_ocp.models.tyres.TyreModel` of
them is a cache key) with a class-level ``name``, the YAML ``type`` that selects it. It
declares its parameters as :class:`~uturn_ocp.models.layout.Entry` with their YAML sources,
so the same symbolic model serves every parameter set, and the behaviour the vehicle models
call. A method's ``q`` is the parameter dict (name -> CasADi symbol or float) of the whole
model; a law reads its own entries from it.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

from ...config.schema import value_at
from ..layout import Entry

LOAD_KEYS = ("vehicle.mass", "vehicle.weight_front")
"""The keys that set the largest wheel load (a grip curve's check names them)."""


def key_values(problem, keys, skip: str) -> str:
    """``"key = value, ..."`` of ``keys`` but ``skip``: the rest of a check's context."""
    return ", ".join(f"{k} = {value_at(problem, k):.6g}" for k in keys if k != skip)


class GripCurve(ABC):
    """D(F_z): the largest lateral force of one tyre at vertical load F_z [N].

    Its YAML class (``schema``) carries ``longitudinal_ratio`` too, lambda = D_x / D, which
    the free-speed models read (``tyre.grip.longitudinal_ratio``; tests/test_architecture.py
    checks that every registered curve's class has it)."""

    name: ClassVar[str]
    """The YAML ``tyre.grip.type``."""
    schema: ClassVar[type]
    """Its YAML class (a ``config.frozen._Frozen`` with ``type: Literal[name]``): a problem
    file's ``tyre.grip`` of that type."""

    @classmethod
    def of(cls, section) -> "GripCurve":
        """The curve's structure for a validated ``tyre.grip`` section (its table size, say)."""
        return cls()

    @property
    @abstractmethod
    def params(self) -> tuple[Entry, ...]:
        """Its parameters, each with its YAML source."""

    @abstractmethod
    def grip(self, Fz, q: dict):
        """D(F_z) [N]; symbolic or numeric."""

    @abstractmethod
    def check(self, problem, fz_max: float, changed: list[str]) -> None:
        """Raise a ``ProblemError`` unless D is positive and increasing on (0, ``fz_max``] [N]
        (and concave): name the key to change (one of ``changed``, the overridden keys, if
        any is involved), what it must be, and the other keys involved with their values."""

    def longitudinal_ratio(self, problem) -> float:
        """lambda = D_x / D [-], the free-speed models' ``mu_ratio``: the section's
        ``longitudinal_ratio`` (a curve with data of its own may derive it)."""
        return problem.tyre.grip.longitudinal_ratio

    def load_range(self, section) -> tuple[float, float] | None:
        """The loads [N] the curve's data cover, beyond which it extrapolates (None: a
        formula, valid at any load)."""
        return None


class ForceLaw(ABC):
    """F_y(alpha, F_z): the pure-slip lateral force of one tyre, peak D(F_z) [N]."""

    name: ClassVar[str]
    """The YAML ``tyre.law.type``."""
    schema: ClassVar[type]
    """Its YAML class: a problem file's ``tyre.law`` of that type."""
    reaches_grip: ClassVar[bool] = False
    """Whether F_y reaches D(F_z) at its slip limit (the magic formula), so that D alone sets
    an axle's limit (the closed-form steady state needs it), or only approaches it (Dugoff)."""
    twice_differentiable: ClassVar[bool]
    """Whether F_y is C2 in the slip and the load (second-order results such as parametric
    sensitivities assume it)."""
    load_dependent_slip: ClassVar[bool] = False
    """Whether the slip limit depends on the tyre's load (the MF 6.1 law's peak slip angle
    grows with load): the models then bound each tyre's |alpha| by the limit at its own load,
    one row per tyre (one per axle where an axle's two tyres carry the same load), else each
    axle's by one limit."""
    handed: bool = False
    """Whether the law's tyre differs from its mirror image (a ``.tir`` with ply-steer or
    conicity terms): a right wheel's tyre is then the mirror image of the law's, which is a
    left tyre (``TyreModel.force``), and its ``slip_limit`` takes the wheel's side. A law
    that is odd in (alpha, gamma), as every formula law is, is its own mirror image."""

    @classmethod
    def of(cls, section, tyre=None) -> "ForceLaw":
        """The law's structure for a validated ``tyre.law`` section (``tyre``: the whole
        ``tyre`` section, for a law whose structure depends on more of it)."""
        return cls()

    @property
    @abstractmethod
    def params(self) -> tuple[Entry, ...]:
        """Its parameters, each with its YAML source."""

    @abstractmethod
    def force(self, alpha, Fz, D, q: dict, gamma=0.0):
        """F_y [N] at slip angle ``alpha`` [rad], load ``Fz`` [N], grip ``D`` = D(F_z) [N] and
        camber ``gamma`` [rad]. Signs (the models' axes, x forward, y left): a positive slip
        angle gives a positive F_y, and so does a positive camber, the wheel's top leaning to
        the left (+y), so the camber thrust points where the wheel leans. A wheel's static
        camber c (negative: top inwards) is gamma = c on a left wheel and -c on a right one.
        ``gamma = 0`` (a float) must give exactly the law's pure-slip expression."""

    @abstractmethod
    def slip_limit(self, q: dict, Fz=None):
        """The largest allowed |alpha| [rad]: the stable side of the curve, at load ``Fz``
        [N] where the law's limit depends on it (``load_dependent_slip``; else ``Fz`` is
        ignored and may be None). A ``handed`` law's takes a third argument, the wheel's
        side (+1 left, -1 right: the limit of the mirror image)."""


class CombinedModel(ABC):
    """How longitudinal and lateral grip combine at free speed (the constant-speed models
    have no longitudinal force and ignore it)."""

    name: ClassVar[str]
    """The YAML ``tyre.combined.type``."""
    schema: ClassVar[type]
    """Its YAML class: a problem file's ``tyre.combined`` of that type."""
    slip_ratios: ClassVar[bool]
    """Whether each tyre's slip ratio kappa is an algebraic variable fixing its F_x (bounded
    and scaled by the model's ``kappa_peak`` parameter); otherwise F_x is free and the
    friction ellipse bounds it as a path limit."""
    lateral_laws: ClassVar[tuple[str, ...] | None] = None
    """The lateral force laws (``ForceLaw.name``) it can combine with; None: any."""
    stable_side: ClassVar[bool] = False
    """Whether a path limit keeps each tyre on the stable side of its combined F_x(kappa) at
    its own load and slip angle (dF_x/dkappa >= a margin times :meth:`slip_stiffness`:
    ``free_speed.stable_side_rows``) within the box +-kappa_peak, rather than the box alone
    bounding the slip ratios."""

    @classmethod
    def of(cls, section) -> "CombinedModel":
        """The model's structure for a validated ``tyre.combined`` section."""
        return cls()

    @classmethod
    def takes(cls, law: str) -> bool:
        """Whether it combines with the lateral force law named ``law``."""
        return cls.lateral_laws is None or law in cls.lateral_laws

    @property
    @abstractmethod
    def params(self) -> tuple[Entry, ...]:
        """Its parameters, each with its YAML source."""

    @abstractmethod
    def forces(self, alpha, kappa, Fx, Fy0, D_x, q: dict, Fz=None) -> tuple[Any, Any]:
        """(F_y (n,), residual (n,) or (0,)) [N] of n tyres at slip angles ``alpha`` [rad],
        slip ratios ``kappa`` [-] (empty without ``slip_ratios``), asked longitudinal forces
        ``Fx`` [N], pure-slip lateral forces ``Fy0`` [N], longitudinal grips ``D_x`` [N] and
        loads ``Fz`` [N] (a model whose weights depend on the load reads them);
        ``residual == 0`` fixes the slip ratios. Every tyre is the law's own, a left one
        (``TyreModel.combined_forces`` mirrors a handed law's for the right wheels)."""

    def slip_stiffness(self, Fz, q: dict):
        """The pure-slip stiffness dF_x0/dkappa at zero slip [N] of a tyre at load ``Fz`` [N]
        (``stable_side`` models: the scale of the stable-side rows)."""
        raise NotImplementedError(f"the {self.name} combined model has no stable-side rows")

    def start_slip_ratio(self, Fx, D_x, q: dict):
        """The slip ratio [-] (numpy) that gives ``Fx`` at grip ``D_x`` [N], for a start point
        (models with ``slip_ratios``; ``q`` the numeric parameter values)."""
        raise NotImplementedError(f"the {self.name} combined model has no slip ratios")
