"""Grip curves, force laws and combined slip: peaks, limits, smoothness, concavity, and the
law objects a tyre model is made of."""
import math

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.models import tyres
from uturn_ocp.config.tir import read_tir
from uturn_ocp.models.tyres import mf61


def test_magic_formula_peaks_at_alpha_peak_with_value_D():
    D, C, a_pk = 1500.0, 1.45, math.radians(8)
    alpha = np.linspace(0, 0.5, 200001)
    F = np.asarray(tyres.magic_formula(alpha, D, C, a_pk)).ravel()
    assert abs(alpha[np.argmax(F)] - a_pk) < 1e-5
    assert float(tyres.magic_formula(a_pk, D, C, a_pk)) == pytest.approx(D, rel=1e-12)
    assert F.max() <= D
    a = ca.SX.sym("a")
    slope = ca.Function("s", [a], [ca.jacobian(tyres.magic_formula(a, D, C, a_pk), a)])
    assert abs(float(slope(a_pk))) < 1e-8 * D
    assert float(tyres.magic_formula(-0.05, D, C, a_pk)) == pytest.approx(
        -float(tyres.magic_formula(0.05, D, C, a_pk)))


def test_dugoff_linear_then_saturates_at_D_without_exceeding_it():
    Fz, D, c_alpha = 1000.0, 1700.0, 18.0
    small = 1e-3
    assert float(tyres.dugoff(small, Fz, D, c_alpha)) == pytest.approx(c_alpha * Fz * math.tan(small))
    alpha = np.linspace(-1.5, 1.5, 3001)
    F = np.array([float(tyres.dugoff(a, Fz, D, c_alpha)) for a in alpha])
    assert np.all(np.abs(F) <= D * (1 + 1e-12))
    assert abs(F[-1]) == pytest.approx(D, rel=0.01)
    assert np.all(np.diff(F) >= 0)  # monotone: no peak, only an asymptote


def test_dugoff_value_and_slope_continuous_at_the_switch():
    Fz, D, c_alpha = 1000.0, 1700.0, 18.0
    switch = math.atan(D / (2 * c_alpha * Fz))  # q = D
    a = ca.SX.sym("a")
    F = tyres.dugoff(a, Fz, D, c_alpha)
    f = ca.Function("f", [a], [F, ca.jacobian(F, a)])
    lo, hi = f(switch - 1e-7), f(switch + 1e-7)
    # the step 2e-7 rad times the slope 18 kN/rad is 4e-3 N: anything larger is a jump
    assert abs(float(lo[0]) - float(hi[0])) <= 2e-7 * float(lo[1]) * 1.01
    assert float(lo[1]) == pytest.approx(float(hi[1]), rel=1e-4)


def test_linear_load_sensitivity_nominal_point_and_concavity():
    assert tyres.linear_load_sensitivity(1000.0, 1.6, -0.2, 1000.0) == pytest.approx(1600.0)
    F = np.linspace(0, 3000, 301)
    D = tyres.linear_load_sensitivity(F, 1.6, -0.2, 1000.0)
    assert np.all(np.diff(D, 2) < 0)
    assert np.allclose(np.diff(tyres.linear_load_sensitivity(F, 1.6, 0.0, 1000.0), 2), 0)


FZ = [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]
DMAX = [0.0, 850.0, 1600.0, 2250.0, 2800.0, 3250.0, 3600.0]


def test_table_interpolates_exactly_and_is_smooth_monotone_concave():
    table = tyres.ConcaveTable.fit(FZ, DMAX)
    np.testing.assert_allclose(table.numeric(FZ), DMAX, atol=1e-9)
    assert table.is_concave()
    F = np.linspace(0, 3500, 3501)
    D = table.numeric(F)
    assert np.all(np.diff(D) > 0)
    assert np.all(np.diff(D, 2) <= 1e-9)
    slope = table.slope(F)
    np.testing.assert_allclose(slope[1:-1], (D[2:] - D[:-2]) / 2, rtol=1e-4)
    assert np.max(np.abs(np.diff(slope))) < 0.01  # no kinks: slope changes gradually


def test_table_with_a_convex_kink_is_not_concave():
    bad = list(DMAX)
    bad[3] = 2000.0  # slope 800 then 400 then 800: convex at 1500 N
    assert not tyres.ConcaveTable.fit(FZ, bad).is_concave()


@pytest.mark.parametrize("path", uo.bundled_problems(), ids=lambda p: p.stem)
def test_tyre_model_symbolic_and_numeric_agree(path):
    """The tyre of each bundled problem, built symbolically on its parameter layout and
    evaluated through a CasADi Function, equals the plain numeric formulas at the YAML values."""
    problem = uo.load_problem(path)
    model = tyres.TyreModel.of(problem.tyre)
    p, q = model.params.symbols("p")
    alpha, Fz = ca.SX.sym("alpha"), ca.SX.sym("Fz")
    f = ca.Function("tyre", [alpha, Fz, p], [model.grip(Fz, q), model.force(alpha, Fz, q),
                                             model.slip_limit(q)])
    values = model.params.values(problem)
    grip, law = problem.tyre.grip, problem.tyre.law
    for a, load in [(0.03, 400.0), (-0.1, 1200.0), (0.2, 2100.0)]:
        D_sym, F_sym, lim_sym = (float(v) for v in f(a, load, values))
        if grip.type == "mf61":  # the file's tyre (left, TYRESIDE 'LEFT'): F(a) = F_file(-a)
            coeffs = read_tir(problem.tyre.tir).coefficients()
            assert D_sym == pytest.approx(float(mf61.grip(load, coeffs)), rel=1e-12)
            assert F_sym == pytest.approx(float(mf61.lateral_pure(-a, load, 0.0, coeffs)),
                                          rel=1e-12)
            Fz0 = coeffs["FNOMIN"]  # the law's limit without a load: at the nominal load
            assert lim_sym == pytest.approx(float(mf61.peak_slip_angle(Fz0, coeffs)), rel=1e-12)
            continue
        if grip.type == "linear_load_sensitivity":
            D = load * (grip.mu_nom + grip.k_mu * (load - grip.fz_nom) / grip.fz_nom)
        else:
            D = float(tyres.ConcaveTable.fit(grip.fz, grip.fy_max).numeric(load))
        if law.type == "magic_formula":
            B = math.tan(math.pi / (2 * law.shape)) / law.alpha_peak
            F, lim = D * math.sin(law.shape * math.atan(B * a)), law.alpha_peak
        else:
            q_ = 2 * law.cornering_stiffness * load * abs(math.tan(a))
            F = law.cornering_stiffness * load * math.tan(a) if q_ <= D else \
                math.copysign(D - D * D / (2 * q_), a)
            lim = law.slip_limit
        assert D_sym == pytest.approx(D, rel=1e-12)
        assert F_sym == pytest.approx(F, rel=1e-7)  # Dugoff smooths |tan alpha| by 1e-8
        assert lim_sym == lim


# --- combined slip (free speed) --------------------------------------------------------------

COMBINED_Q = {"rbx1": 13.0, "rbx2": 9.7, "rcx1": 1.0, "rby1": 10.6, "rby2": 7.8, "rcy1": 1.06}


def test_longitudinal_magic_formula_peaks_at_kappa_peak_and_inverts():
    D_x, C_x, k_pk = 1800.0, 1.65, 0.1
    kappa = np.linspace(0, 0.4, 400001)
    F = np.asarray(tyres.longitudinal_magic_formula(kappa, D_x, C_x, k_pk)).ravel()
    assert abs(kappa[np.argmax(F)] - k_pk) < 1e-5
    assert F.max() == pytest.approx(D_x, rel=1e-12)
    for share in (-0.9, -0.3, 0.0, 0.5, 0.9):
        k = tyres.slip_ratio_of(share * D_x, D_x, C_x, k_pk)
        assert abs(k) <= k_pk
        assert float(tyres.longitudinal_magic_formula(k, D_x, C_x, k_pk)) == pytest.approx(
            share * D_x, abs=1e-9 * D_x)


def test_combined_weights_are_one_at_pure_slip_and_fall_with_the_other_slip():
    alpha, kappa = math.radians(6), 0.08
    G_xa, G_yk = (float(g) for g in tyres.combined_weights(0.0, kappa, COMBINED_Q))
    assert G_xa == pytest.approx(1.0, abs=1e-15)  # no side slip: the full F_x0
    G_xa, G_yk = (float(g) for g in tyres.combined_weights(alpha, 0.0, COMBINED_Q))
    assert G_yk == pytest.approx(1.0, abs=1e-15)  # no slip ratio: the full F_y0
    G_xa, G_yk = (float(g) for g in tyres.combined_weights(alpha, kappa, COMBINED_Q))
    assert 0 < G_xa < 1 and 0 < G_yk < 1
    # closed form of the cosine weighting functions
    B_xa = 13.0 * math.cos(math.atan(9.7 * kappa))
    assert G_xa == pytest.approx(math.cos(math.atan(B_xa * alpha)), rel=1e-14)
    B_yk = 10.6 * math.cos(math.atan(7.8 * alpha))
    assert G_yk == pytest.approx(math.cos(1.06 * math.atan(B_yk * kappa)), rel=1e-14)


@pytest.mark.parametrize("path", uo.bundled_problems(), ids=lambda p: p.stem)
def test_a_tyre_model_is_its_sections_laws(path):
    """``TyreModel.of`` takes each law from its registry by the section's type, with the
    table's size as its structure; equal sections give equal (cache-key) models."""
    tyre = uo.load_problem(path).tyre
    model = tyres.TyreModel.of(tyre)
    assert (model.grip_curve.name, model.law.name, model.combined.name) == (
        tyre.grip.type, tyre.law.type, tyre.combined.type)
    assert model == tyres.TyreModel.of(tyre) and hash(model) == hash(tyres.TyreModel.of(tyre))
    if tyre.grip.type == "table":
        assert model.grip_curve.n_points == len(tyre.grip.fz)
        assert model.grip_curve.load_range(tyre.grip) == (tyre.grip.fz[0], tyre.grip.fz[-1])
    else:
        assert model.grip_curve.load_range(tyre.grip) is None


def test_both_combined_models_keep_the_pure_slip_force_without_slip_ratio():
    """At kappa = 0 and F_x = 0 the combined-slip magic formula's lateral force is the
    pure-slip F_y0 and its residual vanishes (G_yk = 1, F_x0(0) = 0); the friction ellipse
    always keeps F_y0 and has no residual."""
    q = {**COMBINED_Q, "mfx_shape": 1.65, "kappa_peak": 0.1}
    Fy0, D_x, alpha = [1500.0, -800.0], [1800.0, 1700.0], [0.05, -0.03]
    Fy, residual = tyres.COMBINED["magic_formula"]().forces(alpha, [0.0, 0.0], [0.0, 0.0],
                                                           Fy0, D_x, q)
    assert np.allclose(np.asarray(Fy).ravel(), Fy0, rtol=1e-15)
    assert np.allclose(np.asarray(residual).ravel(), 0.0, atol=1e-12)
    Fy, residual = tyres.COMBINED["ellipse"]().forces(alpha, [], [600.0, 0.0], Fy0, D_x, {})
    assert np.asarray(Fy).ravel().tolist() == Fy0 and residual.shape == (0, 1)
    # the magic formula's start slip ratio inverts its own F_x0
    k = tyres.COMBINED["magic_formula"]().start_slip_ratio(900.0, 1800.0, q)
    assert float(tyres.longitudinal_magic_formula(k, 1800.0, 1.65, 0.1)) == pytest.approx(900.0)
