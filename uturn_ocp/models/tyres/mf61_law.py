"""The tyre of a ``.tir`` file (``tyre.tir``): its Magic Formula 6.1 as the grip curve, the
lateral force law and the combined-slip model, each registered as ``type: mf61``.

The forces are :mod:`mf61`'s, on the file's coefficients as NLP parameters (``tir_PDY1``,
...: each an :class:`Entry` whose ``derive`` reads the file, the scaling factors times the
problem's ``tyre.scaling``, the pressure ``tyre.pressure``), so a sweep over a scaling factor
or the pressure re-solves on the same build.

Axes and signs. A TNO file is in ISO-W (PKY1 < 0: a positive slip angle gives F_y < 0, a
positive inclination, the top of the wheel leaning to -y, gives F_y < 0). The models' axes
are the same (x forward, y left) but their slip angle and camber have the other sign (a
positive slip angle and a positive camber, top leaning left, give F_y > 0:
``ForceLaw.force``). So the models' tyre is F_y(alpha, gamma) = s F_file(-s alpha, -s gamma)
with s = +1 for a file of a left tyre (TYRESIDE 'LEFT', the default) and s = -1 for a right
one, whose mirror image the left tyre is. A right wheel's tyre is the left tyre's mirror
image, -F_y(-alpha, -gamma), as MF-Tyre mirrors a property file used on the other side: the
file's formula with s times the wheel's side (+1 left, -1 right). It differs from the left
tyre only through the file's asymmetric terms (:data:`ASYMMETRIC`: ply-steer and conicity);
a file with all of them 0, such as the bundled one, is its own mirror image, and every wheel
then takes the same expressions (the law is not ``handed``). F_x and kappa have the same sign
on both sides.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal, Optional

import casadi as ca
import numpy as np
from pydantic import Field

from ...config.errors import ProblemError
from ...config.frozen import _Frozen
from ...config.schema import TIR_TYPE, TirScaling, value_at
from ...config.tir import cached_tir
from ..layout import Entry
from . import mf61
from .base import LOAD_KEYS, CombinedModel, ForceLaw, GripCurve, key_values
from .combined_magic_formula import slip_ratio_of

LATERAL = (
    "FNOMIN", "NOMPRES", "LFZO", "LMUY", "LCY", "LEY", "LKY", "LKYC", "LHY", "LVY",
    "PCY1", "PDY1", "PDY2", "PDY3", "PEY1", "PEY2", "PEY3", "PEY4", "PEY5", "PHY1", "PHY2",
    "PKY1", "PKY2", "PKY3", "PKY4", "PKY5", "PKY6", "PKY7", "PPY1", "PPY2", "PPY3", "PPY4",
    "PPY5", "PVY1", "PVY2", "PVY3", "PVY4")
"""The coefficients the pure lateral force, its grip and its peak slip angle read."""
LONGITUDINAL = (
    "LMUX", "LCX", "LEX", "LKX", "LHX", "LVX", "LXAL", "LYKA", "LVYKA",
    "PCX1", "PDX1", "PDX2", "PDX3", "PEX1", "PEX2", "PEX3", "PEX4", "PHX1", "PHX2", "PKX1",
    "PKX2", "PKX3", "PPX1", "PPX2", "PPX3", "PPX4", "PVX1", "PVX2",
    "RBX1", "RBX2", "RBX3", "RBY1", "RBY2", "RBY3", "RBY4", "RCX1", "RCY1", "REX1", "REX2",
    "REY1", "REY2", "RHX1", "RHY1", "RHY2", "RVY1", "RVY2", "RVY3", "RVY4", "RVY5", "RVY6")
"""The further coefficients of the longitudinal force and of combined slip."""
SCALED = tuple(TirScaling.model_fields)
"""The scaling factors a problem may multiply (``tyre.scaling``)."""
ASYMMETRIC = ("PHY1", "PHY2", "PVY1", "PVY2", "PEY3", "RHX1", "RBY3", "RHY1", "RHY2", "RVY1",
              "RVY2")
"""The coefficients by which a tyre differs from its mirror image (the shifts of F_y at zero
slip and camber and of the combined-slip weights in alpha, E_y's asymmetry); every other
term of the forces is even or odd in (alpha, gamma) as the mirror needs."""


def coefficients(problem) -> dict[str, float]:
    """The file's coefficients with each scaling factor times the problem's
    ``tyre.scaling`` [-]; the pressure is :func:`pressure`."""
    tyre = problem.tyre
    out = dict(cached_tir(tyre.tir).coefficients())
    for name in SCALED:
        out[name] = out[name] * getattr(tyre.scaling, name)
    return out


def pressure(problem) -> float:
    """The inflation pressure [Pa]: ``tyre.pressure``, else the file's INFLPRES."""
    given = problem.tyre.pressure
    return cached_tir(problem.tyre.tir).coefficients()["INFLPRES"] if given is None else given


def side(problem) -> float:
    """+1 for a file of a left tyre (TYRESIDE 'LEFT' or none), -1 for a right one."""
    told = cached_tir(problem.tyre.tir).sections.get("MODEL", {}).get("TYRESIDE", "LEFT")
    return -1.0 if str(told).strip().upper() == "RIGHT" else 1.0


def _entries(names) -> tuple[Entry, ...]:
    def entry(name):
        source = f"tyre.scaling.{name}" if name in SCALED else "tyre.tir"
        return Entry(f"tir_{name}", "-", f"MF 6.1 coefficient {name} (tyre.tir)", source=source,
                     derive=lambda problem, name=name: coefficients(problem)[name])
    return tuple(entry(name) for name in names)


FILE_ENTRIES = _entries(LATERAL) + (
    Entry("tir_pressure", "Pa", "inflation pressure", source="tyre.pressure", derive=pressure),
    Entry("tir_side", "-", "+1: the file is a left tyre, -1: a right one", source="tyre.tir",
          derive=side))
"""The lateral coefficients, the pressure and the side: the grip curve, the law and the
combined model each declare them (``TyreModel`` keeps one of each)."""


def handed(tir) -> bool:
    """Whether the file's tyre differs from its mirror image: an :data:`ASYMMETRIC`
    coefficient is not 0."""
    p = cached_tir(tir).coefficients()
    return any(p.get(name, 0.0) != 0.0 for name in ASYMMETRIC)


def file_values(q: dict) -> dict:
    """The coefficients of ``q`` (``tir_<name>`` -> ``<name>``)."""
    return {k[4:]: v for k, v in q.items() if k.startswith("tir_")}


def lateral_force(alpha, Fz, q: dict, gamma=0.0):
    """F_y0 [N] of the left tyre in the models' signs: s F_file(-s alpha, -s gamma) (module
    docstring)."""
    s = q["tir_side"]
    return s * mf61.lateral_pure(-s * alpha, Fz, -s * gamma, file_values(q), q["tir_pressure"])


def peak_slip_angle(Fz, q: dict, side=1.0):
    """The slip angle alpha > 0 [rad] of the peak F_y0 at zero camber on the models'
    positive side, where C atan(...) = pi/2, per load, of the left tyre (``side`` +1) or of
    its mirror image, the right one (-1): the file's alpha_y = -s tan(alpha) + S_Hy branch,
    E_y with sgn(alpha_y) = -s (4.E24), alpha = atan(x / |B| + s S_Hy), s the file's side
    times ``side``."""
    p, P, s = file_values(q), q["tir_pressure"], q["tir_side"] * side
    t = mf61.lateral_terms(0.0, Fz, 0.0, p, P)
    m = t["m"]
    dfz, _, _ = mf61.normalised(Fz, p, P)
    E = (p["PEY1"] + p["PEY2"] * dfz) * (1 + s * p["PEY3"]) * p["LEY"]
    x = mf61._peak_argument(m, t["C"], E)
    return m.atan(x / m.sqrt(t["B"] * t["B"]) + s * t["SH"])


class TirGrip(_Frozen):
    """The grip curve of the ``.tir`` file: D_y(F_z) = mu_y F_z at zero camber (MF 6.1
    4.E22, 4.E23, with the pressure and LMUY)."""

    type: Literal["mf61"]
    longitudinal_ratio: Optional[Annotated[float, Field(gt=0.2, le=3)]] = Field(
        default=None, description="mu_x / mu_y of the free-speed models' friction-ellipse "
        "scales and reported grip use [-]; null means the file's at its nominal load (the "
        "forces are the file's either way)")


@dataclass(frozen=True)
class TirGripCurve(GripCurve):
    """:func:`mf61.grip` on the file's coefficients; it declares them (``FILE_ENTRIES``)."""

    name: ClassVar[str] = TIR_TYPE
    schema: ClassVar[type] = TirGrip

    @property
    def params(self) -> tuple[Entry, ...]:
        return FILE_ENTRIES

    def grip(self, Fz, q: dict):
        return mf61.grip(Fz, file_values(q), q["tir_pressure"])

    def longitudinal_ratio(self, problem) -> float:
        given = problem.tyre.grip.longitudinal_ratio
        if given is not None:
            return given
        p, P = coefficients(problem), pressure(problem)
        Fz0 = p["FNOMIN"] * p["LFZO"]
        return float(mf61.longitudinal_terms(0.0, Fz0, 0.0, p, P)["mu"]
                     / mf61.lateral_terms(0.0, Fz0, 0.0, p, P)["mu"])

    def check(self, problem, fz_max: float, changed: list[str]) -> None:
        """D_y positive and increasing on (0, fz_max] (sampled: D_y is a quadratic in F_z),
        1 < C_y, C_x < 2 (the peak slips need it), the pressure within the file's range."""
        p, P = coefficients(problem), pressure(problem)
        key = next((c for c in changed if c in ("tyre.scaling.LMUY", "tyre.scaling.LFZO",
                                                "tyre.pressure") + LOAD_KEYS), "tyre.tir")
        F = np.linspace(1.0, fz_max, 200)
        D = np.asarray(mf61.grip(F, p, P), float)
        if np.any(D <= 0) or np.any(np.diff(D) <= 0):
            bad = F[np.argmax((D <= 0) | np.r_[np.diff(D) <= 0, False])]
            raise ProblemError(key, value_at(problem, key), f"the file's grip D_y(F_z) must be "
                               f"positive and increasing up to the largest wheel load, "
                               f"{fz_max:.0f} N; it is not at {bad:.0f} N (with "
                               f"{key_values(problem, LOAD_KEYS, key)})")
        for name, scale in (("PCY1", "LCY"), ("PCX1", "LCX")):
            C = p[name] * p[scale] / getattr(problem.tyre.scaling, scale)
            C_scaled = p[name] * p[scale]
            if not 1 < C_scaled < 2:
                raise ProblemError(f"tyre.scaling.{scale}", getattr(problem.tyre.scaling, scale),
                                   f"must keep the shape factor {name} x {scale} in (1, 2), so "
                                   f"that the force has a peak (the file's is {C:.4g})")
        given = cached_tir(problem.tyre.tir).sections.get("INFLATION_PRESSURE_RANGE", {})
        pmin, pmax = given.get("PRESMIN", 0.0), given.get("PRESMAX", math.inf)
        if problem.tyre.pressure is not None and not pmin <= P <= pmax:
            raise ProblemError("tyre.pressure", P, f"must be within the file's "
                               f"INFLATION_PRESSURE_RANGE, {pmin:.6g} to {pmax:.6g} Pa")


class TirLaw(_Frozen):
    """The lateral force of the ``.tir`` file: MF 6.1 pure side slip with camber (4.E19)."""

    type: Literal["mf61"]


@dataclass(frozen=True)
class TirLateralLaw(ForceLaw):
    """:func:`lateral_force`; the slip limit is the peak slip angle at each tyre's load
    (:func:`peak_slip_angle`). Smooth (``mf61``'s smoothing), so C2. ``handed`` where the
    file is not its own mirror image (:func:`handed`)."""

    name: ClassVar[str] = TIR_TYPE
    schema: ClassVar[type] = TirLaw
    twice_differentiable: ClassVar[bool] = True
    reaches_grip: ClassVar[bool] = True
    load_dependent_slip: ClassVar[bool] = True
    handed: bool = False

    @classmethod
    def of(cls, section, tyre=None) -> "TirLateralLaw":
        return cls(handed=tyre is not None and tyre.tir is not None and handed(tyre.tir))

    @property
    def params(self) -> tuple[Entry, ...]:
        return FILE_ENTRIES

    def force(self, alpha, Fz, D, q: dict, gamma=0.0):
        return lateral_force(alpha, Fz, q, gamma)

    def slip_limit(self, q: dict, Fz=None, side=1.0):
        if Fz is None:
            Fz = q["tir_FNOMIN"] * q["tir_LFZO"]
        return peak_slip_angle(Fz, q, side)


class TirCombined(_Frozen):
    """Combined slip of the ``.tir`` file: F_x = G_xa F_x0, F_y = G_yk F_y0 + S_Vyk (MF 6.1
    4.E50, 4.E58), the slip ratio of every tyre an algebraic variable."""

    type: Literal["mf61"]


BOX_LOAD = 1e-3
"""The slip ratios' box is the pure-slip peak slip ratio at this fraction of FNOMIN [-], the
largest of any load (the peak moves to smaller slip with load), so that each tyre's own
bound, the stable side of its combined curve, lies within it."""


def kappa_peak(problem) -> float:
    """The slip ratios' box and scale [-]: the peak slip ratio at a vanishing load, the
    largest of any load (each tyre's bound is the stable side of its combined curve at its
    own load and slip angle, a path limit)."""
    p = coefficients(problem)
    return float(mf61.peak_slip_ratio(BOX_LOAD * p["FNOMIN"] * p["LFZO"], p, pressure(problem)))


@dataclass(frozen=True)
class TirCombinedModel(CombinedModel):
    """MF 6.1's combined slip on the file's longitudinal and combined coefficients (with the
    lateral ones of the grip curve). Each tyre on the stable side of its combined F_x(kappa)
    (``stable_side``), within the box +-kappa_peak."""

    name: ClassVar[str] = TIR_TYPE
    schema: ClassVar[type] = TirCombined
    slip_ratios: ClassVar[bool] = True
    lateral_laws: ClassVar[tuple[str, ...]] = (TIR_TYPE,)
    stable_side: ClassVar[bool] = True

    @property
    def params(self) -> tuple[Entry, ...]:
        return FILE_ENTRIES + _entries(LONGITUDINAL) + (
            Entry("kappa_peak", "-", "the slip ratios' box and scale: the peak slip ratio at "
                  "a vanishing load (tyre.tir)", source="tyre.tir", derive=kappa_peak),)

    def slip_stiffness(self, Fz, q: dict):
        return mf61.slip_stiffness(Fz, file_values(q), q["tir_pressure"])

    def forces(self, alpha, kappa, Fx, Fy0, D_x, q: dict, Fz=None):
        """F_y = G_yk(-s alpha) F_y0 + s S_Vyk(-s alpha) and the residual F_x - G_xa(-s alpha)
        F_x0(kappa) of each tyre, s the file's side (``tir_side``; models' signs: module
        docstring)."""
        p, P, s = file_values(q), q["tir_pressure"], q["tir_side"]
        Fy, residual = [], []
        for i in range(len(Fy0)):
            a = -s * alpha[i]
            G_yk = mf61.weight_y(a, kappa[i], Fz[i], 0.0, p)
            G_xa = mf61.weight_x(a, kappa[i], Fz[i], 0.0, p)
            S_V = mf61.lateral_shift_kappa(a, kappa[i], Fz[i], 0.0, p, P)
            Fy.append(G_yk * Fy0[i] + s * S_V)
            residual.append(Fx[i] - G_xa * mf61.longitudinal_pure(kappa[i], Fz[i], 0.0, p, P))
        return ca.vertcat(*Fy), ca.vertcat(*residual)

    def start_slip_ratio(self, Fx, D_x, q: dict):
        """The slip ratio of ``Fx`` on a magic formula of the file's C_x through its peak at
        kappa_peak (E_x and the load's effect on the peak slip left out: a start)."""
        return slip_ratio_of(Fx, D_x, q["tir_PCX1"] * q["tir_LCX"], q["kappa_peak"])


def check_parts(problem) -> None:
    """With ``tyre.tir`` the grip curve and the law are the file's, and the combined-slip
    model is the file's by default (or one that takes any law: the friction ellipse); without
    it none of them may be, and ``tyre.scaling`` and ``tyre.pressure`` are unread."""
    tyre = problem.tyre
    parts = {part: getattr(tyre, part).type for part in ("grip", "law", "combined")}
    if tyre.tir is not None:
        for part in ("grip", "law"):
            if parts[part] != TIR_TYPE:
                raise ProblemError(f"tyre.{part}", parts[part], f"is the file's with tyre.tir "
                                   f"(its MF 6.1 is the grip curve and the law): leave "
                                   f"tyre.{part} out (or null), or leave out tyre.tir")
        return
    for part, kind in parts.items():
        if kind == TIR_TYPE:
            raise ProblemError(f"tyre.{part}.type", kind, "needs tyre.tir, the file it reads")
    if tyre.pressure is not None or tyre.scaling != TirScaling():
        key = "tyre.pressure" if tyre.pressure is not None else "tyre.scaling"
        raise ProblemError(key, value_at(problem, key), "is read only with tyre.tir")
