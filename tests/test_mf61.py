"""The MF 6.1 forces: the textbook identities, numeric = symbolic, smooth where MF is not, and
agreement with an implementation we did not write (TyreDyn v0.1.0, scripts/compare_mf61.py)
to 1e-6 relative."""
from __future__ import annotations

import csv
import math
import os
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from uturn_ocp.config.tir import read_tir
from uturn_ocp.models.tyres import mf61

ROOT = Path(__file__).resolve().parents[1]
FS = ROOT / "problems" / "tyres" / "fs_10in.tir"
ALL = ROOT / "tests" / "data" / "mf61_all_terms.tir"
REFERENCE = ROOT / "tests" / "data" / "mf61_tyredyn.csv"
P_FS = read_tir(FS).coefficients()
P_ALL = read_tir(ALL).coefficients()
LOADS = (300.0, 700.0, 1000.0, 1500.0, 2200.0)


def test_the_peak_factor_is_mu_y_fz_at_zero_camber():
    """D_y = mu_y F_z (4.E22) with mu_y = (PDY1 + PDY2 dfz) LMUY at the nominal pressure, and
    for a tyre without vertical shift the largest |F_y0| is D_y, reached at the peak slip."""
    for Fz in LOADS:
        dfz = (Fz - P_FS["FNOMIN"]) / P_FS["FNOMIN"]
        D = mf61.grip(Fz, P_FS)
        assert D == pytest.approx((P_FS["PDY1"] + P_FS["PDY2"] * dfz) * Fz, rel=1e-14)
        alpha = np.radians(np.linspace(-30.0, 30.0, 60001))
        assert np.max(np.abs(mf61.lateral_pure(alpha, Fz, 0.0, P_FS))) == pytest.approx(
            D, rel=1e-9)
        peak = mf61.peak_slip_angle(Fz, P_FS)
        assert abs(mf61.lateral_pure(peak, Fz, 0.0, P_FS)) == pytest.approx(D, rel=1e-13)


def test_a_friction_scaling_scales_the_grip():
    """'What if we had 5 % more grip': LMUY multiplies mu_y (4.E23)."""
    more = dict(P_FS, LMUY=1.05)
    for Fz in LOADS:
        assert mf61.grip(Fz, more) == pytest.approx(1.05 * mf61.grip(Fz, P_FS), rel=1e-14)


@pytest.mark.parametrize("p", [P_FS, P_ALL], ids=["fs_10in", "all_terms"])
def test_cornering_stiffness_is_b_c_d(p):
    """K_ya = B_y C_y D_y (4.E26, up to epsilon_y) at any load and camber."""
    for Fz in LOADS:
        for gamma in np.radians([-3.0, 0.0, 2.0]):
            t = mf61.lateral_terms(0.0, Fz, gamma, p)
            assert t["B"] * (t["C"] * t["D"] + mf61.EPS) == pytest.approx(t["Kya"], rel=1e-14)
            # so B C D = K_ya up to epsilon_y / (C_y D_y), below 1e-8 here
            assert t["B"] * t["C"] * t["D"] == pytest.approx(t["Kya"], rel=1e-8)


def test_cornering_stiffness_is_the_slope_at_zero_slip():
    """dF_y0/d alpha at alpha = 0 (no shifts, zero camber) = K_ya (4.E25), and dF_x0/d kappa
    at kappa = 0 = K_xk (4.E15): derivatives by CasADi of the symbolic forces."""
    a, k = ca.SX.sym("alpha"), ca.SX.sym("kappa")
    dFy = ca.Function("dFy", [a], [ca.jacobian(mf61.lateral_pure(a, 1000.0, 0.0, P_FS), a)])
    dFx = ca.Function("dFx", [k], [ca.jacobian(mf61.longitudinal_pure(k, 1000.0, 0.0, P_FS), k)])
    assert float(dFy(0.0)) == pytest.approx(mf61.cornering_stiffness(1000.0, 0.0, P_FS), rel=1e-9)
    assert float(dFx(0.0)) == pytest.approx(mf61.slip_stiffness(1000.0, P_FS), rel=1e-9)


def test_the_peak_slip_is_where_the_slope_vanishes():
    a, k = ca.SX.sym("alpha"), ca.SX.sym("kappa")
    for p in (P_FS, P_ALL):
        for Fz in LOADS:
            dFy = ca.Function("d", [a], [ca.jacobian(mf61.lateral_pure(a, Fz, 0.0, p), a)])
            dFx = ca.Function("d", [k], [ca.jacobian(mf61.longitudinal_pure(k, Fz, 0.0, p), k)])
            slope = float(dFy(mf61.peak_slip_angle(Fz, p)))
            assert abs(slope) < 1e-9 * abs(mf61.cornering_stiffness(Fz, 0.0, p))
            assert abs(float(dFx(mf61.peak_slip_ratio(Fz, p)))) < 1e-9 * mf61.slip_stiffness(Fz, p)


def test_the_combined_weights_are_one_at_zero_slip():
    """G_xa = 1 at alpha = 0 and G_yk = 1 at kappa = 0 (4.E51, 4.E59, with their shifts
    r_Hx1, r_Hy1, r_Hy2 non-zero), so combined slip reduces to pure slip there."""
    kappa = np.linspace(-0.3, 0.3, 13)
    alpha = np.radians(np.linspace(-15.0, 15.0, 13))
    for Fz in LOADS:
        for gamma in np.radians([-3.0, 0.0, 3.0]):
            assert np.allclose(mf61.weight_x(0.0, kappa, Fz, gamma, P_ALL), 1.0, atol=1e-15)
            assert np.allclose(mf61.weight_y(alpha, 0.0, Fz, gamma, P_ALL), 1.0, atol=1e-15)
            Fx, Fy = mf61.combined(alpha, 0.0, Fz, gamma, P_ALL)
            assert np.allclose(Fy, mf61.lateral_pure(alpha, Fz, gamma, P_ALL), rtol=1e-14)
            Fx, _ = mf61.combined(0.0, kappa, Fz, gamma, P_ALL)
            assert np.allclose(Fx, mf61.longitudinal_pure(kappa, Fz, gamma, P_ALL), rtol=1e-14)


def test_symbolic_equals_numeric_and_is_twice_differentiable_at_zero():
    """The same functions on SX (every coefficient a parameter too) give the numpy values,
    and the Hessian in (alpha, kappa, gamma) at zero slip and camber, where MF has sgn and
    |.|, is finite."""
    x = ca.SX.sym("x", 4)  # alpha, kappa, Fz, gamma
    q = {k: ca.SX.sym(k) for k in P_ALL}
    Fx, Fy = mf61.combined(x[0], x[1], x[2], x[3], q)
    f = ca.Function("f", [x, ca.vertcat(*q.values())], [ca.vertcat(Fx, Fy)])
    values = ca.vertcat(*P_ALL.values())
    for point in ([0.1, 0.05, 900.0, 0.02], [-0.2, -0.1, 1800.0, -0.04]):
        ref = np.array(mf61.combined(*point, P_ALL))
        assert np.allclose(np.array(f(point, values)).ravel(), ref, rtol=1e-13)
    slips = ca.vertcat(x[0], x[1], x[3])
    H = ca.Function("H", [x, ca.vertcat(*q.values())], [ca.hessian(Fy, slips)[0]])
    assert np.all(np.isfinite(np.array(H([0.0, 0.0, 1000.0, 0.0], values))))


def test_smoothing_is_exact_away_from_zero():
    """tanh(x / EPS) replaces sgn(x): away from |x| > 20 EPS it equals it to rounding."""
    x = np.array([-1.0, -2.1e-3, 2.1e-3, 0.3])
    assert np.array_equal(np.tanh(x / mf61.EPS_SLIP), np.sign(x))
    g = np.array([-0.05, -2.1e-3, 2.1e-3, 0.05])
    assert np.allclose(g * np.tanh(g / mf61.EPS_CAMBER), np.abs(g), rtol=0, atol=1e-17)


def _reference_rows():
    with open(REFERENCE, newline="") as fh:
        return list(csv.DictReader(fh))


QUANTITIES = ("Fy0", "Fx0", "Fx", "Fy", "Kya", "Kxk")


def _ours(p, alpha, kappa, Fz, gamma, P):
    Fx, Fy = mf61.combined(alpha, kappa, Fz, gamma, p, P)
    return {"Fy0": mf61.lateral_pure(alpha, Fz, gamma, p, P),
            "Fx0": mf61.longitudinal_pure(kappa, Fz, gamma, p, P), "Fx": Fx, "Fy": Fy,
            "Kya": mf61.cornering_stiffness(Fz, gamma, p, P), "Kxk": mf61.slip_stiffness(Fz, p, P)}


def test_forces_agree_with_tyredyn_to_1e_6():
    """Against TyreDyn's values on scripts/compare_mf61.py's grid (3200 points: slip angle,
    slip ratio, load, camber, two pressures; two tyres, one with every force coefficient in
    use), stored in tests/data/mf61_tyredyn.csv: relative to |theirs|, floored at 1e-3 F_z
    for forces that pass through zero."""
    rows = _reference_rows()
    assert len(rows) == 3200
    worst = 0.0
    for name, p in (("mf61_all_terms.tir", P_ALL), ("fs_10in.tir", P_FS)):
        sel = [r for r in rows if r["tir"] == name]
        col = {k: np.array([float(r[k]) for r in sel]) for k in sel[0] if k != "tir"}
        mine = _ours(p, col["alpha"], col["kappa"], col["Fz"], col["gamma"], col["pressure"])
        for q in QUANTITIES:
            floor = 1e-3 * col["Fz"] if q.startswith("F") else 0.0
            rel = np.abs(np.asarray(mine[q]) - col[q]) / np.maximum(np.abs(col[q]), floor)
            worst = max(worst, float(np.max(rel)))
    assert worst < 1e-6, worst


@pytest.mark.skipif(not os.environ.get("TYREDYN_PATH"),
                    reason="TYREDYN_PATH (a TyreDyn v0.1.0 checkout) not set")
def test_forces_agree_with_tyredyn_itself():
    """The comparison script itself, with TyreDyn run live."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import compare_mf61

    assert compare_mf61.main(["--tyredyn", os.environ["TYREDYN_PATH"]]) == 0


def test_bundled_tyre_matches_the_nvf_tyre_at_its_nominal_point():
    """fs_10in.tir is built to reproduce the NVF problem's tyre at zero camber: mu 1.6 and
    load sensitivity -0.2 at 1000 N, peak near 8 deg (tan alpha vs alpha: 8.04 deg)."""
    assert mf61.grip(1000.0, P_FS) / 1000.0 == pytest.approx(1.6)
    assert mf61.grip(1500.0, P_FS) / 1500.0 == pytest.approx(1.5)
    assert math.degrees(mf61.peak_slip_angle(1000.0, P_FS)) == pytest.approx(8.04, abs=0.01)
    assert mf61.peak_slip_ratio(1000.0, P_FS) == pytest.approx(0.0998, abs=1e-3)
