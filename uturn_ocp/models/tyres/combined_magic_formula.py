"""Combined slip by the magic formula's cosine weighting functions (Pacejka, Tyre and Vehicle
Dynamics, ch. 4): F_x = G_xa F_x0(kappa), F_y = G_yk F_y0(alpha), the slip ratio kappa of
every tyre an algebraic variable."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ...config.frozen import _Frozen
from ..layout import Entry
from .base import CombinedModel


def longitudinal_magic_formula(kappa, D_x, C_x, kappa_peak):
    """Pure longitudinal slip: F_x0 = D_x sin(C_x atan(B_x kappa)), B_x = tan(pi/(2 C_x)) /
    kappa_peak [N]: the peak D_x at kappa = kappa_peak for every load."""
    B_x = ca.tan(math.pi / (2 * C_x)) / kappa_peak
    return D_x * ca.sin(C_x * ca.atan(B_x * kappa))


def slip_ratio_of(F_x, D_x, C_x, kappa_peak, share: float = 0.95):
    """The slip ratio of ``F_x`` on the pure longitudinal curve, |F_x| capped at ``share`` of
    D_x (numpy; a start point) [-]."""
    B_x = math.tan(math.pi / (2 * C_x)) / kappa_peak
    ratio = np.clip(np.asarray(F_x, float) / np.asarray(D_x, float), -share, share)
    return np.tan(np.arcsin(ratio) / C_x) / B_x


def combined_weights(alpha, kappa, q: dict):
    """The magic formula's cosine weighting functions (E = 0, no shifts):
    G_xa = cos(r_Cx1 atan(B_xa alpha)), B_xa = r_Bx1 cos(atan(r_Bx2 kappa)), and
    G_yk = cos(r_Cy1 atan(B_yk kappa)), B_yk = r_By1 cos(atan(r_By2 alpha)); both 1 at pure
    slip. Returns (G_xa, G_yk) [-]."""
    B_xa = q["rbx1"] * ca.cos(ca.atan(q["rbx2"] * kappa))
    B_yk = q["rby1"] * ca.cos(ca.atan(q["rby2"] * alpha))
    return (ca.cos(q["rcx1"] * ca.atan(B_xa * alpha)),
            ca.cos(q["rcy1"] * ca.atan(B_yk * kappa)))


class CombinedMagicFormula(_Frozen):
    """Combined slip by the magic formula's cosine weighting functions (Pacejka, Tyre and
    Vehicle Dynamics, ch. 4): F_x = G_xa F_x0(kappa), F_y = G_yk F_y0(alpha), with the slip
    ratio kappa of every tyre an algebraic variable. Free-speed manoeuvres; at constant speed
    there is no longitudinal force (kappa = 0, G_yk = 1) and it changes nothing."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(
        default=1.65, description="C_x, longitudinal shape factor of F_x0 = D_x sin(C_x atan("
        "B_x kappa)) [-]")
    kappa_peak: Annotated[float, Field(ge=0.02, le=0.5)] = Field(
        default=0.10, description="kappa_peak, slip ratio of the peak longitudinal force "
        "D_x = longitudinal_ratio D(F_z) (B_x = tan(pi/(2 C_x)) / kappa_peak); |kappa| <= "
        "kappa_peak, the stable side of the curve [-]")
    rbx1: Annotated[float, Field(ge=0, le=100)] = Field(
        default=13.0, description="r_Bx1, G_xa = cos(r_Cx1 atan(B_xa alpha)), B_xa = r_Bx1 "
        "cos(atan(r_Bx2 kappa)): how fast side slip takes longitudinal force [-]")
    rbx2: Annotated[float, Field(ge=0, le=100)] = Field(
        default=9.7, description="r_Bx2, its decrease with the slip ratio [-]")
    rcx1: Annotated[float, Field(gt=0, lt=2)] = Field(
        default=1.0, description="r_Cx1, shape of G_xa [-]")
    rby1: Annotated[float, Field(ge=0, le=100)] = Field(
        default=10.6, description="r_By1, G_yk = cos(r_Cy1 atan(B_yk kappa)), B_yk = r_By1 "
        "cos(atan(r_By2 alpha)): how fast the slip ratio takes side force [-]")
    rby2: Annotated[float, Field(ge=0, le=100)] = Field(
        default=7.8, description="r_By2, its decrease with the slip angle [-]")
    rcy1: Annotated[float, Field(gt=0, lt=2)] = Field(
        default=1.06, description="r_Cy1, shape of G_yk [-]")


@dataclass(frozen=True)
class MagicFormulaCombined(CombinedModel):
    """:func:`combined_weights` on :func:`longitudinal_magic_formula` and the magic-formula
    lateral law (the weights are fitted to its shape)."""

    name: ClassVar[str] = "magic_formula"
    schema: ClassVar[type] = CombinedMagicFormula
    slip_ratios: ClassVar[bool] = True
    lateral_laws: ClassVar[tuple[str, ...]] = ("magic_formula",)

    @property
    def params(self) -> tuple[Entry, ...]:
        return (
            Entry("mfx_shape", "-", "longitudinal shape factor C_x",
                  source="tyre.combined.shape"),
            Entry("kappa_peak", "-", "slip ratio of the peak longitudinal force",
                  source="tyre.combined.kappa_peak"),
            Entry("rbx1", "-", "G_xa: r_Bx1", source="tyre.combined.rbx1"),
            Entry("rbx2", "-", "G_xa: r_Bx2", source="tyre.combined.rbx2"),
            Entry("rcx1", "-", "G_xa: r_Cx1", source="tyre.combined.rcx1"),
            Entry("rby1", "-", "G_yk: r_By1", source="tyre.combined.rby1"),
            Entry("rby2", "-", "G_yk: r_By2", source="tyre.combined.rby2"),
            Entry("rcy1", "-", "G_yk: r_Cy1", source="tyre.combined.rcy1"))

    def forces(self, alpha, kappa, Fx, Fy0, D_x, q: dict, Fz=None):
        """F_y = G_yk F_y0 and the residual F_x - G_xa F_x0(kappa) of each tyre."""
        Fy, residual = [], []
        for i in range(len(Fy0)):
            G_xa, G_yk = combined_weights(alpha[i], kappa[i], q)
            Fx0 = longitudinal_magic_formula(kappa[i], D_x[i], q["mfx_shape"], q["kappa_peak"])
            Fy.append(G_yk * Fy0[i])
            residual.append(Fx[i] - G_xa * Fx0)
        return ca.vertcat(*Fy), ca.vertcat(*residual)

    def start_slip_ratio(self, Fx, D_x, q: dict):
        """:func:`slip_ratio_of` on the pure longitudinal curve."""
        return slip_ratio_of(Fx, D_x, q["mfx_shape"], q["kappa_peak"])
