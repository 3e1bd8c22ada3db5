"""Non-uniform meshes and adaptive refinement: the mesh is an NLP parameter, the error
estimate measures the dynamics between the collocation points, refinement drives it down."""
import math

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import result_of, verify
from uturn_ocp.config import ProblemError
from uturn_ocp.solve import nlp, refinement, strategies
from uturn_ocp.transcription import Polynomial, defects, error_estimate, limit_excess
from uturn_ocp.transcription.error import LIMIT_TOL
from helpers import bundled, run

NVF = uo.override(uo.load_problem(), {"transcription.degree": 3,
                                      "transcription.grading": 0.0})
"""Refinement is measured from a uniform degree-3 mesh (the bundled default is graded)."""


@pytest.fixture(scope="module")
def coarse():
    r = uo.solve(NVF, "bicycle", 20)
    assert r.success
    return r, nlp.built(NVF, "bicycle", 20).transcription


@pytest.mark.slow
def test_same_n_remesh_reuses_the_build_and_reports_true_mesh_times():
    N = 24
    fractions = np.r_[np.full(12, 0.5 / 12), np.full(12, 0.5 / 12)]
    fractions[:6] *= 0.5
    fractions[6:12] += fractions[:6].sum() / 6  # first half: fine then coarse, sums to 1
    fractions /= fractions.sum()
    uniform = uo.solve(NVF, "bicycle", N)
    skewed = uo.solve(NVF, "bicycle", N, fractions=fractions)
    assert nlp.built(NVF, "bicycle", N) is nlp.built(NVF, "bicycle", N)
    assert uniform.success and skewed.success
    np.testing.assert_allclose(np.diff(skewed.mesh["t"]), fractions * skewed.final_time,
                               rtol=1e-12)
    np.testing.assert_allclose(np.diff(uniform.mesh["t"]), uniform.final_time / N, rtol=1e-12)
    # the trajectory samples lie at t_k + tau_j h_k of the non-uniform mesh
    tr = nlp.built(NVF, "bicycle", N).transcription
    t = skewed.trajectory["t"]
    assert t[3] == pytest.approx(skewed.mesh["t"][1]) and np.all(np.diff(t) > 0)
    assert skewed.course_angle[-1] == pytest.approx(math.pi, abs=1e-8)
    assert tr.fractions(skewed.warm["P"]) == pytest.approx(fractions)


@pytest.mark.slow
def test_explicit_uniform_fractions_give_the_default_solution():
    a = uo.solve(NVF, "four_wheel", 30)
    b = uo.solve(NVF, "four_wheel", 30, fractions=np.full(30, 1 / 30))
    assert a.final_time == pytest.approx(b.final_time, rel=1e-10)
    assert a.effective_radius == pytest.approx(b.effective_radius, rel=1e-9)


def test_with_scales_keeps_the_new_mesh(coarse):
    r, tr = coarse
    manoeuvre = tr.ocp.manoeuvre
    _, guess = manoeuvre.reference(NVF, tr.model)
    scales = manoeuvre.scales(NVF, guess)
    new = tr.parameters(NVF, scales, np.r_[np.full(10, 0.06), np.full(10, 0.04)])
    mixed = tr.with_scales(new, r.warm["P"])
    assert tr.fractions(mixed) == pytest.approx(tr.fractions(new))
    assert tr.fractions(mixed)[0] == pytest.approx(0.06)
    for name in tr.ocp.scale_names:  # the scales are the warm point's own
        assert tr.values(mixed)[name] == tr.values(r.warm["P"])[name]
    with pytest.raises(ValueError, match="fractions"):
        tr.parameters(NVF, scales, np.full(20, 0.06))


def test_defect_vanishes_at_collocation_points_not_between(coarse):
    r, tr = coarse
    at_nodes = defects(tr, r.warm["w"], r.warm["P"], tr.colloc.tau[1:])
    between = error_estimate(tr, r.warm["w"], r.warm["P"])
    assert np.abs(at_nodes).max() < 1e-7
    assert between.max() > 1e3 * np.abs(at_nodes).max()


@pytest.mark.slow
def test_interpolated_solution_is_a_start_close_to_the_finer_optimum(coarse):
    """The N = 20 solution's polynomial, put on the N = 40 mesh, is within 20 % (relative
    2-norm of the NLP's scaled variables; measured 16 %) of the N = 40 optimum IPOPT reaches
    from it, less than half as far as the default circle start is from that optimum
    (measured 38 %). (Iterations are not compared: from a primal start alone IPOPT took 118
    against the circle's 93 to the same optimum; before the steady state was built from the
    model's declarations the circle reached the other branch, in 188, and the comparison
    held only across branches.)"""
    r, tr = coarse
    poly = Polynomial.of(tr, r.warm["w"], r.warm["P"])
    t = r.trajectory["t"]
    states = np.column_stack([r.trajectory[k] for k in ("x", "y", "psi", "beta", "r", "delta")])
    np.testing.assert_allclose(poly.state(t), states, atol=1e-10)
    fine = uo.solve(NVF, "bicycle", 40, start=poly.start())
    cold = uo.solve(NVF, "bicycle", 40)
    assert fine.success and cold.success
    tr_fine = nlp.transcription(NVF, "bicycle", 40)
    _, guess, P = nlp.parameters(NVF, tr_fine)
    np.testing.assert_array_equal(P, fine.warm["P"])  # the starts are in the optimum's scaling

    def distance(start):
        w0 = np.asarray(tr_fine.start_point(P, start)).ravel()
        return np.linalg.norm(w0 - fine.warm["w"]) / np.linalg.norm(fine.warm["w"])

    interpolated = distance(poly.start())
    circle = distance(tr_fine.ocp.manoeuvre.start(NVF, guess))
    assert interpolated < 0.2, interpolated
    assert interpolated < 0.5 * circle, (interpolated, circle)


@pytest.mark.slow
def test_refinement_reduces_the_estimate_monotonically_to_its_tolerance():
    """The splitting rule on its own (starts=0: each re-mesh solved from the interpolated
    previous solution only, so no other start can change the branch between steps)."""
    tol = 1e-3
    r = result_of(refinement.refine(NVF, "bicycle", tol=tol, max_iter=5, intervals=20,
                                    starts=0))
    steps = r.refinement["steps"]
    errors = [s["max_error"] for s in steps]
    assert r.success and r.refinement["converged"]
    assert len(steps) >= 2 and errors[0] > tol
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] <= tol
    assert [s["intervals"] for s in steps] == sorted(s["intervals"] for s in steps)
    assert r.intervals == steps[-1]["intervals"] and r.intervals < 160
    # closer to a fine uniform mesh's final time than the coarse start was
    fine = uo.solve(NVF, "bicycle", 160)
    assert abs(r.final_time - fine.final_time) < 0.25 * abs(steps[0]["final_time"] - fine.final_time)


def test_split_cuts_only_intervals_above_tolerance():
    f = refinement.split(np.full(4, 0.25), np.array([1e-6, 1e-2, 1e-6, 2e-5]), 1e-5, 3)
    assert f.sum() == pytest.approx(1.0)
    # 1e-2 / 1e-5 = 1000 needs 1000^(1/4) = 5.6 -> capped at 4 pieces; 2e-5 needs 2
    assert f.size == 1 + 4 + 1 + 2


def test_split_cuts_intervals_over_a_limit_between_the_points():
    """An excess over a path limit falls with h^2: 5x the tolerance needs 3 pieces, 20x
    needs 5 (capped at 4); below the tolerance an interval is kept unless its defect is not."""
    excess = np.array([5e-3, 0.0, 2e-2, 5e-4])
    errors = np.array([1e-6, 1e-6, 1e-6, 1e-2])
    f = refinement.split(np.full(4, 0.25), errors, 1e-5, 3, excess=excess, limit_tol=1e-3)
    assert f.sum() == pytest.approx(1.0)
    assert f.size == 3 + 1 + 4 + 4
    assert refinement.split(np.full(4, 0.25), np.full(4, 1e-6), 1e-5, 3,
                            excess=np.full(4, 9e-4)).size == 4


@pytest.mark.slow
def test_limit_excess_sees_between_the_points_what_the_reintegration_sees():
    """The default free-speed hairpin, four-wheel model: at the collocation points the
    friction ellipse is kept (to the NLP's tolerance), between them the polynomial's states,
    with the algebraics the dynamics give, exceed it in the interval where the independent
    re-integration (IDAS) finds its largest excess, and by a similar amount."""
    problem = uo.load_problem(bundled("nvf_hairpin"))
    r = nlp.solve(problem, "four_wheel_free")
    tr = r.transcription
    at_points = limit_excess(tr, r.w, r.P, tr.colloc.tau[1:])
    between = limit_excess(tr, r.w, r.P)
    assert at_points.max() < 1e-6
    assert between.max() > 10 * LIMIT_TOL
    result = result_of(r)
    v = verify.verify(result, problem)
    k = int(np.argmax(between))
    s_mesh = np.asarray(result.mesh["s"])
    assert s_mesh[k] <= v.violations_at["ellipse"] <= s_mesh[k + 1]
    assert 0.5 < between[k] / v.violation("ellipse") < 2.0


@pytest.mark.slow
def test_refine_from_yaml_and_command_line(tmp_path):
    problem = uo.override(NVF, {"transcription.refine": True, "transcription.intervals": 20,
                                "transcription.refine_tol": 1e-2,
                                "transcription.refine_max_iter": 2})
    results = uo.solve_models(problem, ("bicycle",))
    info = results["bicycle"].refinement
    assert info["tolerance"] == 1e-2 and info["max_iter"] == 2
    assert results["bicycle"].metrics()["refinement"] == info
    # the YAML settings drive it: at most 2 re-meshes, and 'converged' says whether the last
    # mesh met the YAML tolerance
    steps = info["steps"]
    assert 1 <= len(steps) <= 3 and all(s["success"] for s in steps)

    def met(step):
        return step["max_error"] <= 1e-2 and step["max_limit_excess"] <= info["limit_tolerance"]
    assert info["converged"] == met(steps[-1])
    assert info["converged"] or len(steps) == 3  # not met: the whole budget was spent
    assert not any(met(s) for s in steps[:-1])  # it stopped at the first that met it
    assert results["bicycle"].intervals == steps[-1]["intervals"]
    proc = run("solve", "--model", "bicycle", "-N", "20", "--refine", "--set",
               "transcription.refine_tol=0.01", "--json")
    assert proc.returncode == 0, proc.stderr
    assert "refinement" in proc.stdout


@pytest.mark.parametrize("key, value, allowed", [
    ("transcription.refine", "yes", "true or false"),
    ("transcription.refine_tol", 0.0, "> 0"),
    ("transcription.refine_tol", -1e-3, "> 0"),
    ("transcription.refine_max_iter", 0, ">= 1"),
    ("transcription.refine_max_iter", 2.5, "integer"),
    ("transcription.place_splits", -1, ">= 0"),
    ("transcription.place_splits", 17, "<= 16"),
    ("transcription.place_splits", 1.5, "integer"),
])
def test_bad_refinement_settings_are_one_line_errors(key, value, allowed):
    with pytest.raises(ProblemError) as info:
        uo.override(NVF, {key: value})
    message = str(info.value)
    assert key in message and allowed in message and "\n" not in message


@pytest.mark.slow
def test_refinement_keeps_the_best_branch():
    """From the graded default at N = 20, the interpolated solution alone drifts from the
    countersteer turn to the slower gentle-exit turn (1.6 % slower for the bicycle, measured
    in docs/validation.md §3); with the default strategy re-tried on every new mesh the refined
    T must be within 0.1 % of the best branch on a fine fixed mesh, solved independently."""
    problem = uo.load_problem()
    reference = strategies.solve_starts(problem, "bicycle", 2, 160).final_time
    r = refinement.refine(problem, "bicycle", tol=1e-4, max_iter=4, intervals=20)
    assert r.success and r.refinement["converged"]
    assert r.final_time <= reference * 1.001
    # and the branch the interpolated-only refinement lands on is measurably slower
    alone = refinement.refine(problem, "bicycle", tol=1e-4, max_iter=4, intervals=20, starts=0)
    assert alone.final_time > reference * 1.005
