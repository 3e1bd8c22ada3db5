"""The tyre of a ``.tir`` file as the problem's tyre (``tyre.tir``, models/tyres/mf61_law.py):
the schema's rules, the signs, the load-dependent slip limit, camber in the force-law
contract, and the limit where MF 6.1 and the magic-formula law coincide."""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from helpers import run_cli
from uturn_ocp.config.tir import read_tir
from uturn_ocp.models import base, build, tyres
from uturn_ocp.models.tyres import mf61, mf61_law
from uturn_ocp.models.tyres.dugoff import dugoff
from uturn_ocp.models.tyres.magic_formula import magic_formula
from uturn_ocp.transcription.structure import Structure

PROBLEMS = Path(uo.config.default_path()).parent
TIR_PROBLEM = PROBLEMS / "nvf_tir.yaml"
TIR = PROBLEMS / "tyres" / "fs_10in.tir"
COEFFS = read_tir(TIR).coefficients()


def _numeric(problem):
    tyre = tyres.TyreModel.of(problem.tyre)
    return tyre, tyre.params.unpack(tyre.params.values(problem))


def test_the_file_is_the_tyre_relative_to_the_problem_file(tmp_path):
    """``tyre.tir`` is read from the problem file's folder; grip, law and combined default to
    the file's (type mf61); the problem means the same from any working directory."""
    problem = uo.load_problem(TIR_PROBLEM)
    assert Path(problem.tyre.tir) == TIR.resolve()
    assert {problem.tyre.grip.type, problem.tyre.law.type, problem.tyre.combined.type} == {"mf61"}
    moved = tmp_path / "car.yaml"
    shutil.copy(TIR_PROBLEM, moved)
    (tmp_path / "tyres").mkdir()
    shutil.copy(TIR, tmp_path / "tyres" / "fs_10in.tir")
    assert Path(uo.load_problem(moved).tyre.tir) == (tmp_path / "tyres" / "fs_10in.tir")


@pytest.mark.parametrize("overrides, path, words", [
    ({"tyre.tir": str(TIR)}, "tyre.grip", "is the file's with tyre.tir"),
    ({"tyre.law": {"type": "mf61"}}, "tyre.law.type", "needs tyre.tir"),
    ({"tyre.scaling": {"LMUY": 1.1}}, "tyre.scaling", "is read only with tyre.tir"),
    ({"tyre.tir": str(TIR), "tyre.grip": None, "tyre.law": None,
      "tyre.scaling": {"LCY": 1.4}}, "tyre.scaling.LCY", "in (1, 2)"),
    ({"tyre.tir": str(TIR), "tyre.grip": None, "tyre.law": None, "tyre.pressure": 2e5},
     "tyre.pressure", "INFLATION_PRESSURE_RANGE"),
])
def test_mixing_the_file_and_the_yaml_tyre_is_one_line(overrides, path, words):
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(None, overrides)
    assert err.value.path == path and words in str(err.value) and "\n" not in str(err.value)


def test_null_parts_take_the_file_and_a_bad_file_names_itself(tmp_path):
    """``--set tyre.tir=... --set tyre.grip=null --set tyre.law=null`` turns the NVF problem
    into nvf_tir; a bad file is refused by its own line, from the file."""
    problem = uo.load_problem(None, {"tyre.tir": str(TIR), "tyre.grip": None, "tyre.law": None})
    bundled = uo.load_problem(TIR_PROBLEM)
    assert problem.tyre == bundled.tyre.model_copy(update={"combined": problem.tyre.combined})
    bad = tmp_path / "bad.tir"
    bad.write_text(TIR.read_text().replace("PDY1                     = 1.6", "PDY1 = nan"))
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(TIR_PROBLEM, {"tyre.tir": str(bad)})
    assert err.value.source == str(bad) and "PDY1" in err.value.path


def test_signs_camber_and_the_mirrored_right_file(tmp_path):
    """Models' signs: a positive slip angle and a positive camber (top leaning left) give a
    positive F_y; the file's ISO-W tyre is F_file(-alpha, -gamma); a file of a right tyre
    (TYRESIDE 'RIGHT') gives its mirror image, -F_file(alpha, gamma)."""
    tyre, q = _numeric(uo.load_problem(TIR_PROBLEM))
    for a, g in [(0.05, 0.0), (0.1, 0.03), (-0.07, -0.02)]:
        F = float(tyre.force(a, 900.0, q, g))
        assert F == pytest.approx(float(mf61.lateral_pure(-a, 900.0, -g, COEFFS)), rel=1e-13)
    assert float(tyre.force(0.05, 900.0, q)) > 0 and float(tyre.force(0.0, 900.0, q, 0.02)) > 0
    right = tmp_path / "right.tir"
    right.write_text(TIR.read_text().replace("TYRESIDE                 = 'LEFT'",
                                             "TYRESIDE                 = 'RIGHT'"))
    tyre_r, q_r = _numeric(uo.load_problem(TIR_PROBLEM, {"tyre.tir": str(right)}))
    assert q_r["tir_side"] == -1.0
    F = float(tyre_r.force(0.1, 900.0, q_r, 0.03))
    assert F == pytest.approx(-float(mf61.lateral_pure(0.1, 900.0, 0.03, COEFFS)), rel=1e-13)


def test_scaling_and_pressure_are_parameters_not_structure():
    """A sweep over LMUY or the pressure re-solves on the same build: the structure is the
    same, the parameter values differ, and LMUY scales the grip."""
    a = uo.load_problem(TIR_PROBLEM)
    b = uo.override(a, {"tyre.scaling.LMUY": 1.05, "tyre.pressure": 9e4})
    assert Structure.of(a, "bicycle") == Structure.of(b, "bicycle")
    (ta, qa), (tb, qb) = _numeric(a), _numeric(b)
    assert qb["tir_LMUY"] == pytest.approx(1.05 * COEFFS["LMUY"]) and qb["tir_pressure"] == 9e4
    assert float(tb.grip(1000.0, {**qb, "tir_pressure": qa["tir_pressure"]})) == \
        pytest.approx(1.05 * float(ta.grip(1000.0, qa)), rel=1e-12)


def test_the_slip_limit_is_the_peak_at_each_load():
    """The law's slip limit is its own peak slip angle at the tyre's load: dF/dalpha = 0
    there, and it grows with load as the file says (7.04 deg at 500 N, 11.91 at 2000 N)."""
    tyre, q = _numeric(uo.load_problem(TIR_PROBLEM))
    assert tyre.load_dependent_slip
    for Fz, deg in [(500.0, 7.04), (2000.0, 11.91)]:
        lim = float(tyre.slip_limit(q, Fz))
        assert math.degrees(lim) == pytest.approx(deg, abs=0.005)
        h = 1e-6
        slope = (float(tyre.force(lim + h, Fz, q)) - float(tyre.force(lim - h, Fz, q))) / (2 * h)
        assert abs(slope) < 1e-3 * float(tyre.grip(Fz, q))


def test_slip_rows_per_tyre_but_never_two_identical_rows():
    """With a load-dependent limit the four-wheel models bound each tyre at its own load (4
    rows); the bicycles' two tyres of an axle carry the same load, so one row per axle (two
    identical rows would break LICQ); a law with one limit keeps the axle rows (SLIP)."""
    tyre = tyres.TyreModel.of(uo.load_problem(TIR_PROBLEM).tyre)
    sizes = {name: next(lim for lim in build(name, tyre).path_limits if lim.name == "slip")
             for name in ("bicycle", "four_wheel", "bicycle_free", "four_wheel_free")}
    assert sizes["four_wheel"].size == sizes["four_wheel_free"].size == 4
    assert sizes["four_wheel"].parts == base.TYRES
    assert sizes["bicycle"].size == 2 and sizes["bicycle"].parts == ("front axle", "rear axle")
    assert sizes["bicycle_free"].size == 2
    plain = tyres.TyreModel.of(uo.load_problem().tyre)
    assert next(lim for lim in build("four_wheel", plain).path_limits
                if lim.name == "slip") is base.SLIP


def test_camber_in_the_contract_of_the_magic_formula_and_dugoff():
    """gamma = 0 leaves each law's expression exactly as it was (so every existing number);
    a camber stiffness c_gamma gives the thrust c_gamma F_z gamma at zero slip (to first order
    in gamma) and keeps the peak D; default camber_stiffness 0: no camber effect."""
    problem = uo.load_problem()
    tyre, q = _numeric(problem)
    alpha, Fz = ca.SX.sym("alpha"), ca.SX.sym("Fz")
    D, C, ap = 1500.0, q["mf_shape"], q["alpha_peak"]
    assert ca.is_equal(tyre.law.force(alpha, Fz, D, q), magic_formula(alpha, D, C, ap), 20)
    assert float(tyre.force(0.0, 1000.0, q, 0.05)) == 0.0  # camber_stiffness 0 by default
    c_gamma, g = 0.8, 1e-4
    q_c = {**q, "c_gamma": c_gamma}
    F = float(tyre.law.force(0.0, 1000.0, D, q_c, g))
    assert F == pytest.approx(c_gamma * 1000.0 * g, rel=1e-6)
    peak = max(float(tyre.law.force(a, 1000.0, D, q_c, 0.05)) for a in np.linspace(0, 0.3, 3001))
    assert peak == pytest.approx(D, rel=1e-6)
    dug, qd = _numeric(uo.load_problem(PROBLEMS / "nvf_dugoff_table.yaml"))
    assert ca.is_equal(dug.law.force(alpha, Fz, D, qd), dugoff(alpha, Fz, D, qd["c_alpha"]), 20)
    F = float(dug.law.force(0.0, 1000.0, D, {**qd, "c_gamma": c_gamma}, g))
    assert F == pytest.approx(c_gamma * 1000.0 * g, rel=1e-6)


@pytest.mark.parametrize("Fz", [500.0, 824.0, 1000.0, 1500.0])
def test_where_mf61_and_the_magic_formula_law_coincide(Fz):
    """Pure slip, zero camber, E_y = 0 (the bundled file), D from PDY1 and PDY2 as the linear
    grip curve and C = PCY1: with the law's alpha_peak = tan(pi/(2C)) / |B_y(F_z)| the MF
    force at alpha equals the law's at tan(alpha), to 1e-9."""
    assert COEFFS["PEY1"] == COEFFS["PEY2"] == 0
    tyre, q = _numeric(uo.load_problem(TIR_PROBLEM))
    D_lin = Fz * (COEFFS["PDY1"] + COEFFS["PDY2"] * (Fz - COEFFS["FNOMIN"]) / COEFFS["FNOMIN"])
    assert float(tyre.grip(Fz, q)) == pytest.approx(D_lin, rel=1e-14)
    C = COEFFS["PCY1"]
    B = abs(float(mf61.lateral_terms(0.0, Fz, 0.0, COEFFS)["B"]))
    alpha_peak = math.tan(math.pi / (2 * C)) / B
    for a in np.linspace(-0.3, 0.3, 25):
        F_mf = float(tyre.force(a, Fz, q))
        F_law = float(magic_formula(math.tan(a), D_lin, C, alpha_peak))
        assert abs(F_mf - F_law) <= 1e-9 * D_lin


@pytest.mark.slow
def test_nvf_tir_solves_and_verifies_with_both_models():
    problem = uo.load_problem(TIR_PROBLEM)
    results = uo.solve_models(problem)
    checks = uo.verify_all(results, problem)
    for name, result in results.items():
        assert result.success, name
        assert checks[name].passed, name
    assert results["four_wheel"].metrics()["effective_radius"] > results["bicycle"].metrics()["effective_radius"]


ALL_TERMS = Path(__file__).parent / "data" / "mf61_all_terms.tir"


def _straight(name, problem):
    """The outputs of model ``name`` running straight at 10 m/s (zero slip angle, camber,
    steer; every slip ratio of a combined-slip model 0.05)."""
    model = build(name, tyres.TyreModel.of(problem.tyre))
    X = [10.0 if e.name == "V" else 0.0 for e in model.x.entries]
    Z = [0.05 if e.name.startswith("kappa") else 0.0 for e in model.z.entries]
    P = model.param_values(problem)
    y = model.evaluate(X, np.zeros(model.u.size), Z, P)["y"][0]
    return model, model.y.unpack(y)


@pytest.mark.parametrize("name", ["bicycle", "four_wheel", "bicycle_free", "four_wheel_free"])
def test_a_right_wheel_has_the_mirror_image_tyre(name):
    """A file with ply-steer and conicity terms (the all-terms test file) is handed: a right
    wheel's tyre is the left one's mirror image, -F_y(-alpha, -gamma), as MF-Tyre mirrors a
    file used on the other side. Running straight, each tyre pushes sideways, but the right one
    as much the other way, so no axle pushes the car off its line; with the left tyre on every
    wheel (before the mirroring) each axle pushed 2 F_y(0, 0). The bundled tyre is symmetric,
    so it is not handed and the bicycles keep one slip row per axle."""
    free = {"tyre.combined": {"type": "mf61"}} if name.endswith("free") else {}
    problem = uo.load_problem(PROBLEMS / ("nvf_tir_hairpin.yaml" if free else "nvf_tir.yaml"),
                              {"tyre.tir": str(ALL_TERMS), **free})
    model, y = _straight(name, problem)
    assert model.tyre.handed
    tyre, q = _numeric(problem)
    left = float(y["Fy_fl"])
    assert abs(left) > 10.0                       # the file's ply-steer and conicity
    if not free:
        assert left == pytest.approx(float(tyre.force(0.0, y["Fz_fl"], q)), rel=1e-12)
    for axle in ("f", "r"):
        pair = float(y[f"Fy_{axle}l"]), float(y[f"Fy_{axle}r"])
        assert pair[0] + pair[1] == pytest.approx(0.0, abs=1e-9 * abs(left))
    slip = next(lim for lim in model.path_limits if lim.name == "slip")
    assert slip.size == 4                         # a right wheel's limit is its mirror's
    assert float(tyre.slip_limit(q, 900.0, -1.0)) != pytest.approx(
        float(tyre.slip_limit(q, 900.0, 1.0)), rel=1e-6)
    a = 0.04
    assert float(tyre.force(a, 900.0, q, 0.01, -1.0)) == pytest.approx(
        -float(tyre.force(-a, 900.0, q, -0.01)), rel=1e-13)
    assert not tyres.TyreModel.of(uo.load_problem(TIR_PROBLEM).tyre).handed


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nvf_tir", "nvf_tir_hairpin"])
def test_the_bundled_tir_problems_verify_for_both_models(name, capsys):
    """The issue's end to end: ``solve problems/nvf_tir.yaml --verify`` (the U-turn) and
    ``nvf_tir_hairpin.yaml --verify`` (free speed) run both models on the file's tyre and
    pass the re-integration; the four-wheel car, losing grip to its load transfer, is the
    slower."""
    code, out, err = run_cli(["solve", PROBLEMS / f"{name}.yaml", "--verify", "--json"], capsys)
    assert code == 0, err
    results = json.loads(out)["results"]
    assert set(results) == {"bicycle", "four_wheel"} or set(results) == {"bicycle_free",
                                                                          "four_wheel_free"}
    for r in results.values():
        assert r["success"] and r["verification"]["passed"]
    bicycle, four_wheel = (results[k] for k in sorted(results))
    assert four_wheel["final_time"] > bicycle["final_time"]


def test_the_stable_side_row_is_the_combined_curves_slope_over_the_slip_stiffness():
    """With the file's combined slip each tyre's row is dF_x/dkappa of G_xa F_x0 at its slip
    angle and load, over K_xk: 1 at zero slip, 0 at the pure peak without a slip angle; a
    slip angle moves the combined peak to a larger slip ratio (G_xa grows with kappa), so
    there the row is still positive at the pure peak. The path limit keeps it at least
    STABLE_MARGIN."""
    from uturn_ocp.models.free_speed import STABLE_MARGIN, STABLE_SIDE, stable_side_rows
    problem = uo.load_problem(PROBLEMS / "nvf_tir_hairpin.yaml", {"tyre.combined.type": "mf61"})
    tyre, q = _numeric(problem)
    q = {**q, **tyre.combined_params.unpack(tyre.combined_params.values(problem))}
    model = build("four_wheel_free", tyre)
    assert STABLE_SIDE in model.path_limits and STABLE_SIDE.lower == STABLE_MARGIN
    p = mf61_law.file_values(q)
    kappa = ca.SX.sym("kappa", 4)
    alpha, Fz = [0.0, 0.0, 0.12, 0.12], [900.0, 900.0, 1100.0, 1100.0]
    a_sx, Fz_sx = [ca.SX(a) for a in alpha], [ca.SX(F) for F in Fz]  # as in a model
    _, residual = tyre.combined.forces(a_sx, [kappa[i] for i in range(4)], [0.0] * 4,
                                       [0.0] * 4, [0.0] * 4, q, Fz_sx)
    f = ca.Function("rows", [kappa], [stable_side_rows(tyre, residual,
                                                       [kappa[i] for i in range(4)], Fz_sx,
                                                       q)[0]])

    def rows(k):
        return f([k] * 4).full().ravel()

    P = q["tir_pressure"]
    assert rows(0.0)[0] == pytest.approx(1.0, rel=1e-9)
    peak = float(mf61.peak_slip_ratio(900.0, p, P))
    h = 1e-6
    for k in (0.02, 0.06, 0.9 * peak):
        Fx = [float(mf61.weight_x(-alpha[2], kk, 1100.0, 0.0, p)
                    * mf61.longitudinal_pure(kk, 1100.0, 0.0, p, P)) for kk in (k + h, k - h)]
        slope = (Fx[0] - Fx[1]) / (2 * h) / float(mf61.slip_stiffness(1100.0, p, P))
        assert rows(k)[2] == pytest.approx(slope, rel=1e-6)
    pure, combined = rows(peak)[0], rows(peak)[2]
    assert abs(pure) < 1e-6 and combined > STABLE_MARGIN  # short of the combined peak
