"""What ``python -m uturn_ocp tyre FILE.tir`` prints: the numbers a user checks first of a
Magic Formula tyre (peak friction, stiffnesses, load sensitivity, peak slips, camber, relaxation
lengths), as a JSON-able dict (:func:`summary`) and one screen of text (:func:`tyre_table`).
The figures are in ``tyre_plots``."""
from __future__ import annotations

import math

import numpy as np

from ..config.tir import TirFile
from ..models.tyres import mf61

LOAD_FACTORS = (0.5, 1.0, 1.5, 2.0)
"""The loads of the table and the curves, as multiples of FNOMIN."""
CAMBER_DEG = 3.0
"""The camber [deg] whose effect on the peak lateral force is reported."""


def loads(p: dict) -> np.ndarray:
    """The four loads [N] of the table and the curves."""
    return p["FNOMIN"] * np.asarray(LOAD_FACTORS)


def _peak_abs_fy(Fz: float, gamma: float, p: dict) -> float:
    """The largest |F_y0| [N] over alpha in [-25, 25] deg (both sides: camber makes them
    differ), on a 0.01 deg grid."""
    alpha = np.radians(np.linspace(-25.0, 25.0, 5001))
    return float(np.max(np.abs(mf61.lateral_pure(alpha, Fz, gamma, p))))


def summary(tir: TirFile) -> dict:
    """The summary of a read ``.tir`` at its INFLPRES (SI units; angles also in degrees)."""
    p = tir.coefficients()
    Fz0 = p["FNOMIN"]
    Kya = float(mf61.cornering_stiffness(Fz0, 0.0, p))
    step = 0.01 * Fz0
    dmu = (mf61.grip(Fz0 + step, p) / (Fz0 + step) - mf61.grip(Fz0 - step, p) / (Fz0 - step))
    sigma_x, sigma_y = mf61.relaxation_lengths(Fz0, p)
    gamma = math.radians(CAMBER_DEG)
    rows = []
    for Fz in loads(p):
        alpha_peak = float(mf61.peak_slip_angle(Fz, p))
        rows.append({
            "Fz": float(Fz),
            "mu_y": float(mf61.grip(Fz, p) / Fz),
            "mu_x": float(mf61.longitudinal_terms(0.0, Fz, 0.0, p)["mu"]),
            "cornering_stiffness": float(mf61.cornering_stiffness(Fz, 0.0, p)),
            "slip_stiffness": float(mf61.slip_stiffness(Fz, p)),
            "alpha_peak": alpha_peak,
            "alpha_peak_deg": math.degrees(alpha_peak),
            "kappa_peak": float(mf61.peak_slip_ratio(Fz, p)),
        })
    return {
        "file": tir.source,
        "model": tir.model,
        "nominal_load": Fz0,
        "pressure": p["INFLPRES"],
        "nominal_pressure": p["NOMPRES"],
        "mu_y": rows[1]["mu_y"],
        "mu_x": rows[1]["mu_x"],
        "cornering_stiffness": Kya,
        "cornering_stiffness_per_load": Kya / Fz0,
        "slip_stiffness": float(mf61.slip_stiffness(Fz0, p)),
        "load_sensitivity": float(dmu / 0.02),
        "alpha_peak_deg": rows[1]["alpha_peak_deg"],
        "kappa_peak": rows[1]["kappa_peak"],
        "camber_force_per_deg": float(mf61.lateral_pure(0.0, Fz0, math.radians(1.0), p)),
        "camber_peak_change": _peak_abs_fy(Fz0, gamma, p) / _peak_abs_fy(Fz0, 0.0, p) - 1.0,
        "relaxation_length_x": float(sigma_x),
        "relaxation_length_y": float(sigma_y),
        "iso_sign": Kya < 0,
        "loads": rows,
    }


def _length(value: float) -> str:
    return "not in the file" if not math.isfinite(value) else f"{value:.3f} m"


def tyre_table(s: dict) -> str:
    """One screen of text of a :func:`summary`."""
    Fz0 = s["nominal_load"]
    sign = ("a positive slip angle gives F_y < 0 (ISO-W axes, PKY1 < 0)" if s["iso_sign"]
            else "a positive slip angle gives F_y > 0")
    lines = [
        f"{s['file']}: {s['model']}, at {s['pressure'] / 1e3:.1f} kPa (coefficients at "
        f"{s['nominal_pressure'] / 1e3:.1f} kPa)",
        f"  at the nominal load F_z0 = {Fz0:.0f} N:",
        f"    peak friction          mu_y = {s['mu_y']:.3f}, mu_x = {s['mu_x']:.3f}",
        f"    cornering stiffness    K_ya = {s['cornering_stiffness']:.0f} N/rad "
        f"({s['cornering_stiffness'] * math.pi / 180:.0f} N/deg, "
        f"{s['cornering_stiffness_per_load']:.2f} per unit load)",
        f"    slip stiffness         K_xk = {s['slip_stiffness']:.0f} N",
        f"    load sensitivity       d mu_y / d(F_z/F_z0) = {s['load_sensitivity']:.3f}",
        f"    peak slips             alpha = {s['alpha_peak_deg']:.2f} deg, kappa = "
        f"{s['kappa_peak']:.3f}",
        f"    camber                 F_y = {s['camber_force_per_deg']:.1f} N per deg at zero "
        f"slip; {CAMBER_DEG:g} deg changes the peak |F_y| by "
        f"{100 * s['camber_peak_change']:+.2f} %",
        f"    relaxation lengths     sigma_x = {_length(s['relaxation_length_x'])}, sigma_y = "
        f"{_length(s['relaxation_length_y'])}",
        f"  sign: {sign}",
        "",
        f"  {'F_z [N]':>8} {'mu_y':>6} {'mu_x':>6} {'K_ya [N/rad]':>13} {'K_xk [N]':>9} "
        f"{'alpha_peak [deg]':>17} {'kappa_peak':>10}",
    ]
    for r in s["loads"]:
        lines.append(f"  {r['Fz']:8.0f} {r['mu_y']:6.3f} {r['mu_x']:6.3f} "
                     f"{r['cornering_stiffness']:13.0f} {r['slip_stiffness']:9.0f} "
                     f"{r['alpha_peak_deg']:17.2f} {r['kappa_peak']:10.3f}")
    return "\n".join(lines)
