"""Grip curves D(F_z) and lateral force laws F_y(alpha, F_z).

Every function here is pure and works on floats, numpy arrays (where noted) and CasADi
symbols alike. D(F_z) is the largest lateral force one tyre can give at vertical load F_z [N];
each force law reaches (magic formula) or approaches (Dugoff) exactly that value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..config.schema import GripTable, Tyre
from .layout import Entry, Layout


# --- grip curves --------------------------------------------------------------------------

def linear_load_sensitivity(Fz, mu_nom, k_mu, Fz_nom):
    """D = F_z (mu_nom + k_mu (F_z - F_z,nom) / F_z,nom) [N] (Pacejka PDY1/PDY2).

    Concave in F_z for k_mu < 0: a loaded tyre gains grip less than linearly.
    """
    return Fz * (mu_nom + k_mu * (Fz - Fz_nom) / Fz_nom)


def _soft_ramp(x, eps):
    """(x + sqrt(x^2 + eps^2)) / 2: a smooth, convex max(x, 0) with curvature width eps."""
    return 0.5 * (x + (x * x + eps * eps) ** 0.5)


@dataclass(frozen=True)
class ConcaveTable:
    """A smooth grip curve through measured points (F_z,i, D_i).

    D(F) = c0 + c1 F + sum_i w_i rho(F - K_i) over the interior knots K_i, with rho the soft
    ramp above. The coefficients are solved so the curve passes exactly through every point;
    it is C-infinity, and concave everywhere iff every w_i <= 0 (rho is convex). Beyond the
    table it continues linearly with the end slopes.
    """

    knots: tuple[float, ...]
    eps: tuple[float, ...]
    coeffs: tuple[float, ...]  # c0, c1, w_1 .. w_{n-2}

    @classmethod
    def fit(cls, fz, d) -> "ConcaveTable":
        fz, d = np.asarray(fz, float), np.asarray(d, float)
        knots = fz[1:-1]
        gaps = np.diff(fz)
        eps = 0.25 * np.minimum(gaps[:-1], gaps[1:])
        basis = np.column_stack([np.ones_like(fz), fz] +
                                [_soft_ramp(fz - k, e) for k, e in zip(knots, eps)])
        coeffs = np.linalg.solve(basis, d)
        return cls(tuple(knots), tuple(eps), tuple(coeffs))

    def is_concave(self) -> bool:
        w = np.asarray(self.coeffs[2:])
        scale = abs(self.coeffs[1]) + np.abs(w).sum()
        return bool(np.all(w <= 1e-12 * scale))

    @property
    def params(self) -> list[float]:
        return [*self.knots, *self.eps, *self.coeffs]

    @staticmethod
    def evaluate(Fz, params, n_points: int):
        """D(F_z) from a flat parameter vector (knots, eps, coeffs); symbolic or numeric."""
        m = n_points - 2
        knots, eps, c = params[:m], params[m:2 * m], params[2 * m:]
        out = c[0] + c[1] * Fz
        for i in range(m):
            out = out + c[2 + i] * _soft_ramp(Fz - knots[i], eps[i])
        return out

    def numeric(self, Fz):
        return self.evaluate(np.asarray(Fz, float), self.params, len(self.knots) + 2)

    def slope(self, Fz):
        """dD/dF_z [-], numpy only (used by validation)."""
        Fz = np.asarray(Fz, float)
        out = np.full_like(Fz, self.coeffs[1])
        for k, e, w in zip(self.knots, self.eps, self.coeffs[2:]):
            x = Fz - k
            out += w * 0.5 * (1 + x / np.sqrt(x * x + e * e))
        return out


# --- lateral force laws -------------------------------------------------------------------

def magic_formula(alpha, D, C, alpha_peak):
    """F_y = D sin(C atan(B alpha)), B = tan(pi/(2C)) / alpha_peak [N].

    The peak D is reached at alpha = alpha_peak for every load (C in (1, 2)).
    """
    B = ca.tan(math.pi / (2 * C)) / alpha_peak
    return D * ca.sin(C * ca.atan(B * alpha))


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


# --- combined slip (free speed) -----------------------------------------------------------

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


COMBINED = {
    "ellipse": (),
    "magic_formula": (
        Entry("mfx_shape", "-", "longitudinal shape factor C_x", source="tyre.combined.shape"),
        Entry("kappa_peak", "-", "slip ratio of the peak longitudinal force",
              source="tyre.combined.kappa_peak"),
        Entry("rbx1", "-", "G_xa: r_Bx1", source="tyre.combined.rbx1"),
        Entry("rbx2", "-", "G_xa: r_Bx2", source="tyre.combined.rbx2"),
        Entry("rcx1", "-", "G_xa: r_Cx1", source="tyre.combined.rcx1"),
        Entry("rby1", "-", "G_yk: r_By1", source="tyre.combined.rby1"),
        Entry("rby2", "-", "G_yk: r_By2", source="tyre.combined.rby2"),
        Entry("rcy1", "-", "G_yk: r_Cy1", source="tyre.combined.rcy1")),
}
"""Combined-grip type -> its parameters (the free-speed models' own: the constant-speed ones
have no longitudinal force)."""


# --- a tyre: one grip curve and one force law, parameterised -------------------------------

def _table_params(n_points: int) -> tuple[Entry, ...]:
    """The soft-ramp table's parameters (knots, widths, coefficients), derived from the YAML
    points by :meth:`ConcaveTable.fit` (the values are linear in ``tyre.grip.fy_max``)."""
    m = n_points - 2

    def entry(name: str, i: int, unit: str, what: str) -> Entry:
        return Entry(name, unit, f"grip table {what}", source="tyre.grip",
                     derive=lambda problem, k=i: _fitted(problem)[k])

    return (tuple(entry(f"table_knot_{i}", i, "N", "interior knot") for i in range(m))
            + tuple(entry(f"table_eps_{i}", m + i, "N", "soft-ramp width") for i in range(m))
            + tuple(entry(f"table_coeff_{i}", 2 * m + i, "-", "coefficient")
                    for i in range(m + 2)))


def _fitted(problem) -> list[float]:
    g = problem.tyre.grip
    return _fit(tuple(g.fz), tuple(g.fy_max))


@lru_cache(maxsize=64)
def _fit(fz: tuple, fy_max: tuple) -> list[float]:
    return ConcaveTable.fit(fz, fy_max).params


GRIP_CURVES = {
    "linear_load_sensitivity": lambda n: (
        Entry("mu_nom", "-", "peak friction coefficient at F_z,nom", source="tyre.grip.mu_nom"),
        Entry("k_mu", "-", "load sensitivity of mu", source="tyre.grip.k_mu"),
        Entry("fz_nom", "N", "nominal tyre load", source="tyre.grip.fz_nom")),
    "table": _table_params,
}
"""Grip curve type -> its parameters (given the table size)."""

FORCE_LAWS = {
    "magic_formula": (
        Entry("mf_shape", "-", "magic-formula shape factor C", source="tyre.law.shape"),
        Entry("alpha_peak", "rad", "slip angle of the peak force", source="tyre.law.alpha_peak")),
    "dugoff": (
        Entry("c_alpha", "1/rad", "cornering stiffness per unit load",
              source="tyre.law.cornering_stiffness"),
        Entry("slip_limit", "rad", "largest allowed |alpha|", source="tyre.law.slip_limit")),
}
"""Lateral force law type -> its parameters."""


@dataclass(frozen=True)
class TyreModel:
    """Structure of a tyre (which curve, which law, table size); values come as parameters.

    ``params`` is the parameter layout with the YAML source of each value, so the same
    symbolic model serves every parameter set (sweeps re-solve without rebuilding).
    """

    grip_kind: str
    law_kind: str
    n_table: int = 0
    combined_kind: str = "ellipse"
    """How longitudinal and lateral grip combine at free speed (``COMBINED``)."""

    @classmethod
    def of(cls, tyre: Tyre) -> "TyreModel":
        """The structure of a validated ``tyre`` section."""
        grip = tyre.grip
        return cls(grip.type, tyre.law.type, len(grip.fz) if isinstance(grip, GripTable) else 0,
                   tyre.combined.type)

    @property
    def combined_params(self) -> Layout:
        """The parameters of the combined-grip model (none for the ellipse)."""
        return Layout(COMBINED[self.combined_kind])

    @property
    def params(self) -> Layout:
        return Layout(GRIP_CURVES[self.grip_kind](self.n_table) + FORCE_LAWS[self.law_kind])

    def grip(self, Fz, q: dict):
        """D(F_z) [N] given the parameter dict ``q`` (name -> symbol or float)."""
        if self.grip_kind == "linear_load_sensitivity":
            return linear_load_sensitivity(Fz, q["mu_nom"], q["k_mu"], q["fz_nom"])
        names = self.params.names[: 3 * (self.n_table - 2) + 2]
        return ConcaveTable.evaluate(Fz, [q[n] for n in names], self.n_table)

    def force(self, alpha, Fz, q: dict):
        """Lateral force F_y(alpha, F_z) of one tyre [N]."""
        D = self.grip(Fz, q)
        if self.law_kind == "magic_formula":
            return magic_formula(alpha, D, q["mf_shape"], q["alpha_peak"])
        return dugoff(alpha, Fz, D, q["c_alpha"])

    @property
    def twice_differentiable(self) -> bool:
        """Whether F_y is C2 in the slip and the load (the magic formula is; Dugoff's law has
        a curvature jump at saturation, q = D, so second-order results such as parametric
        sensitivities are approximate where tyres cross it)."""
        return self.law_kind != "dugoff"

    def slip_limit(self, q: dict):
        """Largest allowed |alpha| [rad]: the stable side of the curve (the magic formula's
        peak, or Dugoff's ``slip_limit``)."""
        return q["alpha_peak"] if self.law_kind == "magic_formula" else q["slip_limit"]
