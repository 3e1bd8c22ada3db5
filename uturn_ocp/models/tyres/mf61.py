"""The Magic Formula 6.1 steady-state forces: pure and combined slip, load, camber and
inflation pressure, with the scaling factors.

Equation numbers (4.Ex) are those of the full MF 6.1 set in Pacejka, *Tyre and Vehicle
Dynamics*, 3rd ed. (Pacejka & Besselink, 2012), section 4.3.2, which the MF-Tyre/MF-Swift
6.1 and 6.2 equation manuals repeat for the forces. Turn slip is left out (every zeta = 1)
and so is the speed dependence of friction (LMUV = 0, so lambda*_mu = lambda_mu in 4.E7;
the reader refuses another LMUV). Forward running is assumed (V_cx > 0: sgn(V_cx) = 1 in
4.E3).

Every function is pure and works alike on floats, numpy arrays and CasADi SX/MX (inputs
broadcast as numpy does): ``p`` maps the ``.tir`` names (``PDY1``, ``LMUY``, ``FNOMIN``,
``NOMPRES``, ``INFLPRES``, ...: :meth:`uturn_ocp.config.tir.TirFile.coefficients`) to
numbers or symbols, so a scaling factor can be an NLP parameter. Forces are in the file's
axis system: a TNO file is in ISO-W, where PKY1 < 0 and a positive slip angle gives a
negative F_y.

Smoothing for the NLP. MF has three non-smooth functions; each is replaced here by a
smooth one that equals it to rounding away from a small band:

- sgn(alpha_y) in E_y (4.E24) -> tanh(alpha_y / EPS_SLIP),
- sgn(kappa_x) in E_x (4.E14) -> tanh(kappa_x / EPS_SLIP),
- |gamma*| in K_ya (4.E25) -> gamma* tanh(gamma* / EPS_CAMBER).

tanh(x / eps) differs from sgn(x) by less than 2 exp(-2 |x| / eps): below 1e-15 for
|x| > 18 eps. In E the sign multiplies (B a - atan(B a)) = O(a^3), so near a = 0 the
smoothing changes F by O(a^3) only. The remaining divisions carry the manual's epsilons
(EPS) and so never divide by zero.
"""
from __future__ import annotations

import math
from typing import Mapping

import casadi as ca
import numpy as np

A_MU = 10.0
"""A_mu of the degressive friction scaling lambda'_mu (4.E8)."""
EPS = 1e-6
"""The small numbers epsilon_x, epsilon_y, epsilon_K of 4.E16, 4.E26 and 4.E27."""
EPS_SLIP = 1e-4
"""Width of the smoothed sign of a slip [rad or -]: exact for |slip| > 2e-3."""
EPS_CAMBER = 1e-4
"""Width of the smoothed |gamma*| [rad]: exact for |gamma| > 2e-3 rad (0.1 deg)."""


class _Numpy:
    sin, cos, tan, atan, tanh, exp, sqrt = (np.sin, np.cos, np.tan, np.arctan, np.tanh,
                                            np.exp, np.sqrt)


class _Casadi:
    sin, cos, tan, atan, tanh, exp, sqrt = (ca.sin, ca.cos, ca.tan, ca.atan, ca.tanh, ca.exp,
                                            ca.sqrt)


_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def _ops(*values):
    """CasADi's functions if any value (or any entry of a mapping) is a CasADi type, else
    numpy's."""
    for v in values:
        items = v.values() if isinstance(v, Mapping) else (v,)
        if any(isinstance(x, _CASADI_TYPES) for x in items):
            return _Casadi
    return _Numpy


def _numeric(x):
    return x if isinstance(x, _CASADI_TYPES) else np.asarray(x, dtype=float)


def _sign(m, x):
    return m.tanh(x / EPS_SLIP)


def _abs_camber(m, g):
    return g * m.tanh(g / EPS_CAMBER)


def _magic(m, B, C, D, E, x):
    """D sin(C atan(B x - E (B x - atan(B x)))): the magic formula (4.E9, 4.E19)."""
    Bx = B * x
    return D * m.sin(C * m.atan(Bx - E * (Bx - m.atan(Bx))))


def _weight(m, B, C, E, x):
    """cos(C atan(B x - E (B x - atan(B x)))): the weighting form of 4.E51, 4.E59."""
    Bx = B * x
    return m.cos(C * m.atan(Bx - E * (Bx - m.atan(Bx))))


def normalised(Fz, p: Mapping, pressure=None):
    """(dfz, dpi, Fz0') of 4.E1, 4.E2a, 4.E2b: the load and pressure increments [-] and the
    scaled nominal load Fz0' = LFZO FNOMIN [N]; ``pressure`` [Pa] (None: INFLPRES)."""
    P = p["INFLPRES"] if pressure is None else pressure
    Fz0 = p["FNOMIN"] * p["LFZO"]
    return (Fz - Fz0) / Fz0, (P - p["NOMPRES"]) / p["NOMPRES"], Fz0


def lambda_prime(lmu):
    """lambda'_mu = A_mu lambda*_mu / (1 + (A_mu - 1) lambda*_mu) (4.E8): the scaling of the
    vertical shifts, which follows a friction scaling degressively."""
    return A_MU * lmu / (1 + (A_MU - 1) * lmu)


# --- lateral, pure side slip (4.E19-4.E30) ---------------------------------------------------

def lateral_terms(alpha, Fz, gamma, p: Mapping, pressure=None) -> dict:
    """The factors of the pure lateral force at slip angle ``alpha`` [rad], load ``Fz`` [N] and
    camber ``gamma`` [rad]: ``B, C, D, E`` (4.E21-4.E26), ``SH``, ``SV`` (4.E27-4.E29), the
    shifted slip ``alpha_y`` (4.E20), ``mu`` (4.E23), ``Kya`` (4.E25), ``Kyg0`` (4.E30)."""
    m = _ops(alpha, Fz, gamma, p, pressure)
    alpha, Fz, gamma = _numeric(alpha), _numeric(Fz), _numeric(gamma)
    dfz, dpi, Fz0 = normalised(Fz, p, pressure)
    a_star = m.tan(alpha)                    # 4.E3 (V_cx > 0)
    g_star = m.sin(gamma)                    # 4.E4
    lp = lambda_prime(p["LMUY"])             # 4.E8 with lambda* = LMUY (4.E7, LMUV = 0)
    mu = ((p["PDY1"] + p["PDY2"] * dfz) * (1 + p["PPY3"] * dpi + p["PPY4"] * dpi ** 2)
          * (1 - p["PDY3"] * g_star ** 2) * p["LMUY"])                                 # 4.E23
    D = mu * Fz                                                                         # 4.E22
    C = p["PCY1"] * p["LCY"]                                                            # 4.E21
    Kya = (p["PKY1"] * Fz0 * (1 + p["PPY1"] * dpi) * (1 - p["PKY3"] * _abs_camber(m, g_star))
           * m.sin(p["PKY4"] * m.atan(Fz / Fz0 / ((p["PKY2"] + p["PKY5"] * g_star ** 2)
                                                 * (1 + p["PPY2"] * dpi)))) * p["LKY"])  # 4.E25
    Kyg0 = Fz * (p["PKY6"] + p["PKY7"] * dfz) * (1 + p["PPY5"] * dpi) * p["LKYC"]       # 4.E30
    SVg = Fz * (p["PVY3"] + p["PVY4"] * dfz) * g_star * p["LKYC"] * lp                  # 4.E28
    SV = Fz * (p["PVY1"] + p["PVY2"] * dfz) * p["LVY"] * lp + SVg                       # 4.E29
    SH = (p["PHY1"] + p["PHY2"] * dfz) * p["LHY"] + (Kyg0 * g_star - SVg) / (Kya + EPS)  # 4.E27
    alpha_y = a_star + SH                                                               # 4.E20
    E = ((p["PEY1"] + p["PEY2"] * dfz)
         * (1 + p["PEY5"] * g_star ** 2 - (p["PEY3"] + p["PEY4"] * g_star) * _sign(m, alpha_y))
         * p["LEY"])                                                                    # 4.E24
    B = Kya / (C * D + EPS)                                                             # 4.E26
    return {"B": B, "C": C, "D": D, "E": E, "SH": SH, "SV": SV, "alpha_y": alpha_y, "mu": mu,
            "Kya": Kya, "Kyg0": Kyg0, "m": m}


def lateral_pure(alpha, Fz, gamma, p: Mapping, pressure=None):
    """F_y0 = D_y sin(C_y atan(B_y a_y - E_y (B_y a_y - atan(B_y a_y)))) + S_Vy [N] (4.E19)."""
    t = lateral_terms(alpha, Fz, gamma, p, pressure)
    return _magic(t["m"], t["B"], t["C"], t["D"], t["E"], t["alpha_y"]) + t["SV"]


def cornering_stiffness(Fz, gamma, p: Mapping, pressure=None):
    """K_ya = dF_y0/d alpha* at alpha_y = 0 [N/rad] (4.E25); B_y C_y D_y equals it up to
    epsilon_y (4.E26)."""
    return lateral_terms(0.0, Fz, gamma, p, pressure)["Kya"]


def grip(Fz, p: Mapping, pressure=None):
    """D_y(F_z) = mu_y F_z at zero camber [N] (4.E22, 4.E23): the peak factor, the grip curve
    the path limits use. The peak |F_y0| is D_y plus the vertical shift S_Vy, which is zero
    for a tyre without ply-steer (PVY1 = PVY2 = 0)."""
    return lateral_terms(0.0, Fz, 0.0, p, pressure)["D"]


def _peak_argument(m, C, E, iterations: int = 12):
    """The x > 0 with C atan(x - E (x - atan x)) = pi/2, where sin peaks: Newton on
    g(x) = (1 - E) x + E atan x - tan(pi / (2 C)), increasing in x for E < 1, from the E = 0
    root (a fixed number of steps, so it is a symbolic expression too)."""
    target = m.tan(math.pi / (2 * C))
    x = target
    for _ in range(iterations):
        g = (1 - E) * x + E * m.atan(x) - target
        x = x - g / ((1 - E) + E / (1 + x * x))
    return x


def peak_slip_angle(Fz, p: Mapping, pressure=None):
    """The slip angle alpha > 0 [rad] of the peak |F_y0| at zero camber, per load: where
    C_y atan(...) of 4.E19 reaches pi/2 (needs 1 < C_y < 2 and E_y < 1), with E_y on the
    alpha_y > 0 branch, alpha = atan(x / |B_y| - S_Hy) (4.E3, 4.E20)."""
    t = lateral_terms(0.0, Fz, 0.0, p, pressure)
    m = t["m"]
    dfz, _, _ = normalised(_numeric(Fz), p, pressure)
    E = (p["PEY1"] + p["PEY2"] * dfz) * (1 - p["PEY3"]) * p["LEY"]  # 4.E24, alpha_y > 0
    x = _peak_argument(m, t["C"], E)
    B_abs = m.sqrt(t["B"] * t["B"])
    return m.atan(x / B_abs - t["SH"])


# --- longitudinal, pure longitudinal slip (4.E9-4.E18) ----------------------------------------

def longitudinal_terms(kappa, Fz, gamma, p: Mapping, pressure=None) -> dict:
    """The factors of the pure longitudinal force at slip ratio ``kappa`` [-]: ``B, C, D, E``
    (4.E11-4.E16), ``SH``, ``SV`` (4.E17, 4.E18), ``kappa_x`` (4.E10), ``mu`` (4.E13),
    ``Kxk`` (4.E15)."""
    m = _ops(kappa, Fz, gamma, p, pressure)
    kappa, Fz, gamma = _numeric(kappa), _numeric(Fz), _numeric(gamma)
    dfz, dpi, _ = normalised(Fz, p, pressure)
    lp = lambda_prime(p["LMUX"])
    SH = (p["PHX1"] + p["PHX2"] * dfz) * p["LHX"]                                       # 4.E17
    SV = Fz * (p["PVX1"] + p["PVX2"] * dfz) * p["LVX"] * lp                             # 4.E18
    kappa_x = kappa + SH                                                                # 4.E10
    C = p["PCX1"] * p["LCX"]                                                            # 4.E11
    mu = ((p["PDX1"] + p["PDX2"] * dfz) * (1 + p["PPX3"] * dpi + p["PPX4"] * dpi ** 2)
          * (1 - p["PDX3"] * gamma ** 2) * p["LMUX"])                                   # 4.E13
    D = mu * Fz                                                                         # 4.E12
    E = ((p["PEX1"] + p["PEX2"] * dfz + p["PEX3"] * dfz ** 2)
         * (1 - p["PEX4"] * _sign(m, kappa_x)) * p["LEX"])                              # 4.E14
    Kxk = (Fz * (p["PKX1"] + p["PKX2"] * dfz) * m.exp(p["PKX3"] * dfz)
           * (1 + p["PPX1"] * dpi + p["PPX2"] * dpi ** 2) * p["LKX"])                   # 4.E15
    B = Kxk / (C * D + EPS)                                                             # 4.E16
    return {"B": B, "C": C, "D": D, "E": E, "SH": SH, "SV": SV, "kappa_x": kappa_x, "mu": mu,
            "Kxk": Kxk, "m": m}


def longitudinal_pure(kappa, Fz, gamma, p: Mapping, pressure=None):
    """F_x0 = D_x sin(C_x atan(B_x k_x - E_x (B_x k_x - atan(B_x k_x)))) + S_Vx [N] (4.E9)."""
    t = longitudinal_terms(kappa, Fz, gamma, p, pressure)
    return _magic(t["m"], t["B"], t["C"], t["D"], t["E"], t["kappa_x"]) + t["SV"]


def slip_stiffness(Fz, p: Mapping, pressure=None):
    """K_xk = dF_x0/d kappa at kappa_x = 0 [N] (4.E15)."""
    return longitudinal_terms(0.0, Fz, 0.0, p, pressure)["Kxk"]


def peak_slip_ratio(Fz, p: Mapping, pressure=None):
    """The slip ratio kappa > 0 [-] of the peak F_x0 at zero camber, per load: where
    C_x atan(...) of 4.E9 reaches pi/2 (needs 1 < C_x < 2 and E_x < 1), with E_x on the
    kappa_x > 0 branch, kappa = x / |B_x| - S_Hx (4.E10)."""
    t = longitudinal_terms(0.0, Fz, 0.0, p, pressure)
    m = t["m"]
    dfz, _, _ = normalised(_numeric(Fz), p, pressure)
    E = (p["PEX1"] + p["PEX2"] * dfz + p["PEX3"] * dfz ** 2) * (1 - p["PEX4"]) * p["LEX"]
    x = _peak_argument(m, t["C"], E)
    return x / m.sqrt(t["B"] * t["B"]) - t["SH"]


# --- combined slip (4.E50-4.E67) ---------------------------------------------------------------

def weight_x(alpha, kappa, Fz, gamma, p: Mapping):
    """G_xa [-] (4.E51-4.E57): the share of F_x0 left at slip angle ``alpha``; 1 at alpha = 0."""
    m = _ops(alpha, kappa, Fz, gamma, p)
    alpha, kappa, Fz, gamma = (_numeric(v) for v in (alpha, kappa, Fz, gamma))
    dfz = (Fz - p["FNOMIN"] * p["LFZO"]) / (p["FNOMIN"] * p["LFZO"])
    g_star = m.sin(gamma)
    SH = p["RHX1"]                                                                      # 4.E57
    alpha_s = m.tan(alpha) + SH                                                         # 4.E53
    B = (p["RBX1"] + p["RBX3"] * g_star ** 2) * m.cos(m.atan(p["RBX2"] * kappa)) * p["LXAL"]
    C = p["RCX1"]                                                                       # 4.E55
    E = p["REX1"] + p["REX2"] * dfz                                                     # 4.E56
    return _weight(m, B, C, E, alpha_s) / _weight(m, B, C, E, SH)                 # 4.E51, 4.E52


def weight_y(alpha, kappa, Fz, gamma, p: Mapping):
    """G_yk [-] (4.E59-4.E65): the share of F_y0 left at slip ratio ``kappa``; 1 at kappa = 0."""
    m = _ops(alpha, kappa, Fz, gamma, p)
    alpha, kappa, Fz, gamma = (_numeric(v) for v in (alpha, kappa, Fz, gamma))
    dfz = (Fz - p["FNOMIN"] * p["LFZO"]) / (p["FNOMIN"] * p["LFZO"])
    a_star, g_star = m.tan(alpha), m.sin(gamma)
    B = ((p["RBY1"] + p["RBY4"] * g_star ** 2) * m.cos(m.atan(p["RBY2"] * (a_star - p["RBY3"])))
         * p["LYKA"])                                                                   # 4.E62
    C = p["RCY1"]                                                                       # 4.E63
    E = p["REY1"] + p["REY2"] * dfz                                                     # 4.E64
    SH = p["RHY1"] + p["RHY2"] * dfz                                                    # 4.E65
    return _weight(m, B, C, E, kappa + SH) / _weight(m, B, C, E, SH)        # 4.E59-4.E61

def lateral_shift_kappa(alpha, kappa, Fz, gamma, p: Mapping, pressure=None):
    """S_Vyk [N] (4.E66, 4.E67): the 'kappa-induced ply-steer' force of combined slip,
    D_Vyk sin(r_Vy5 atan(r_Vy6 kappa)) LVYKA, D_Vyk = mu_y F_z (r_Vy1 + r_Vy2 dfz + r_Vy3
    gamma*) cos(atan(r_Vy4 alpha*))."""
    t = lateral_terms(alpha, Fz, gamma, p, pressure)
    m = t["m"]
    kappa, Fz, gamma = _numeric(kappa), _numeric(Fz), _numeric(gamma)
    dfz, _, _ = normalised(Fz, p, pressure)
    D = (t["mu"] * Fz * (p["RVY1"] + p["RVY2"] * dfz + p["RVY3"] * m.sin(gamma))
         * m.cos(m.atan(p["RVY4"] * m.tan(_numeric(alpha)))))                           # 4.E67
    return D * m.sin(p["RVY5"] * m.atan(p["RVY6"] * kappa)) * p["LVYKA"]                # 4.E66


def combined(alpha, kappa, Fz, gamma, p: Mapping, pressure=None):
    """(F_x, F_y) [N] at combined slip: F_x = G_xa F_x0 (4.E50), F_y = G_yk F_y0 + S_Vyk
    (4.E58)."""
    Fx = weight_x(alpha, kappa, Fz, gamma, p) * longitudinal_pure(kappa, Fz, gamma, p, pressure)
    Fy = (weight_y(alpha, kappa, Fz, gamma, p) * lateral_pure(alpha, Fz, gamma, p, pressure)
          + lateral_shift_kappa(alpha, kappa, Fz, gamma, p, pressure))
    return Fx, Fy


def _relaxation_length(K, Fz, p: Mapping, pressure, key: str, c: str):
    """|K| / C [m], C the carcass stiffness ``key`` (1 + c1 dfz + c2 dfz^2)(1 + c3 dpi); NaN
    where the file gives no ``key``."""
    if key not in p:
        return math.nan
    m = _ops(Fz, p, pressure)
    dfz, dpi, _ = normalised(_numeric(Fz), p, pressure)
    C = (p[key] * (1 + p.get(c + "1", 0.0) * dfz + p.get(c + "2", 0.0) * dfz ** 2)
         * (1 + p.get(c + "3", 0.0) * dpi))
    return m.sqrt(K * K) / C


def lateral_relaxation_length(Fz, p: Mapping, pressure=None):
    """sigma_y [m] at zero slip and camber: the cornering stiffness over the lateral carcass
    stiffness, |K_ya| / C_y (MF-Swift 6.1: C_y = LATERAL_STIFFNESS (1 + PCFY1 dfz + PCFY2
    dfz^2)(1 + PCFY3 dpi)); NaN where the file gives no LATERAL_STIFFNESS."""
    return _relaxation_length(cornering_stiffness(Fz, 0.0, p, pressure), Fz, p, pressure,
                              "LATERAL_STIFFNESS", "PCFY")


def relaxation_lengths(Fz, p: Mapping, pressure=None):
    """(sigma_x, sigma_y) [m] at zero slip and camber: the slip stiffness over the carcass
    stiffness, sigma = K / C (MF-Swift 6.1: C_x = LONGITUDINAL_STIFFNESS (1 + PCFX1 dfz +
    PCFX2 dfz^2)(1 + PCFX3 dpi), C_y likewise with PCFY*: :func:`lateral_relaxation_length`);
    NaN where the file gives no carcass stiffness."""
    return (_relaxation_length(slip_stiffness(Fz, p, pressure), Fz, p, pressure,
                               "LONGITUDINAL_STIFFNESS", "PCFX"),
            lateral_relaxation_length(Fz, p, pressure))
