"""A solved primal-dual point moved onto another mesh (transcription.remesh), and the free-speed
default mesh placed on the path limits (solve.refinement.place)."""
from pathlib import Path

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.solve import nlp, refinement
from uturn_ocp.transcription import limit_excess
from uturn_ocp.transcription.error import LIMIT_TOL
from uturn_ocp.transcription.remesh import move, quadrature_weights

ROOT = Path(__file__).resolve().parents[1]
HAIRPIN = uo.load_problem(ROOT / "problems" / "nvf_hairpin.yaml")
FREE_PROBLEMS = ("nvf_hairpin", "fs_ev_hairpin", "nvf_min_hairpin", "nvf_skidpad",
                 "nvf_acceleration", "nvf_lane_change")
"""The bundled free-speed problems of the hairpin family and the lane change (the segment and
the slalom, whose placement also refines on the defect, verify in test_road_file.py and
test_slalom.py)."""


def test_quadrature_weights_are_radaus_and_integrate_the_degree_they_should():
    tr = nlp.transcription(uo.load_problem(), "bicycle", 4)
    w = quadrature_weights(tr.colloc.tau)
    tau = tr.colloc.tau[1:]
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    for k in range(2 * tau.size - 1):  # Radau with d points: exact to degree 2d - 2
        assert w @ tau ** k == pytest.approx(1.0 / (k + 1), abs=1e-13), k
    assert w @ tau ** (2 * tau.size) != pytest.approx(1.0 / (2 * tau.size + 1), abs=1e-6)


@pytest.mark.parametrize("problem, model, N", [(uo.load_problem(), "four_wheel", 12),
                                               (HAIRPIN, "four_wheel_free", 12)])
def test_moved_onto_its_own_mesh_a_point_is_itself(problem, model, N):
    """Every multiplier goes through its density and back with the same weights: on the same
    mesh the moved primal-dual point is the original, block by block."""
    s = nlp.solve(problem, model, N)
    assert s.success
    tr = s.transcription
    moved = move(tr, s.warm, tr, s.P)
    np.testing.assert_allclose(moved["w"], np.clip(s.w, tr.lbw, tr.ubw), atol=1e-9)
    np.testing.assert_allclose(moved["lam_x"], s.lam_x, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(moved["lam_g"], s.lam_g, rtol=1e-9, atol=1e-12)
    assert np.abs(s.lam_g).max() > 1e-3  # the test is not about zeros


@pytest.mark.slow
def test_a_moved_point_starts_a_split_mesh_nearer_its_optimum_than_a_cold_start():
    """On the mesh the limit excess asks for, the warm solve from the moved primal-dual point
    reaches the cold solve's optimum in fewer iterations."""
    model = "bicycle_free"
    s = nlp.solve(HAIRPIN, model, 30)
    tr = s.transcription
    excess = limit_excess(tr, s.w, s.P)
    fractions = refinement.split(tr.fractions(s.P), np.zeros(tr.intervals), 1.0,
                                 tr.method.degree, max_pieces=8,
                                 excess=np.maximum(excess, 4.1 * LIMIT_TOL))
    tr2 = nlp.transcription(HAIRPIN, model, fractions.size)
    _, _, P = nlp.parameters(HAIRPIN, tr2, fractions)
    warm = nlp.solve(HAIRPIN, model, fractions.size, move(tr, s.warm, tr2, P),
                     fractions=fractions)
    cold = nlp.solve(HAIRPIN, model, fractions.size, fractions=fractions)
    assert warm.success and cold.success and warm.attempts == ("warm",)
    assert warm.final_time == pytest.approx(cold.final_time, rel=1e-6)
    assert warm.iterations < 0.7 * cold.iterations, (warm.iterations, cold.iterations)


@pytest.mark.slow
@pytest.mark.parametrize("name", FREE_PROBLEMS)
def test_every_bundled_free_speed_problem_verifies_on_its_default_mesh(name):
    """The default solve places the mesh on the path limits, so the re-integration keeps every
    limit between the nodes (and the position and heading) for both models."""
    problem = uo.load_problem(ROOT / "problems" / f"{name}.yaml")
    results = uo.solve_models(problem)
    for model, r in results.items():
        assert r.success, (name, model, r.status)
        assert r.refinement["kind"].startswith("placement") and r.refinement["converged"]
        check = uo.verify(r, problem)
        assert check.passed, (name, model, check.reason)


def test_placement_is_a_manoeuvre_default_and_a_setting():
    assert uo.workflows.places_mesh(HAIRPIN)
    assert not uo.workflows.places_mesh(uo.load_problem())
    off = uo.override(HAIRPIN, {"transcription.place": False})
    assert not uo.workflows.places_mesh(off)
    on = uo.override(uo.load_problem(), {"transcription.place": True})
    assert uo.workflows.places_mesh(on)


@pytest.mark.slow
def test_placing_a_coarse_mesh_brings_the_optimum_no_further_from_the_converged_one():
    """A mesh placed by splits alone is the coarse mesh with the intervals that needed it
    split: its final time is at least as close to a fine mesh's as the coarse mesh's is."""
    coarse = uo.override(HAIRPIN, {"transcription.place": False})
    model = "bicycle_free"
    first = uo.solve_models(coarse, [model], intervals=30)[model]
    splitting = uo.override(HAIRPIN, {"transcription.place_splits": refinement.PLACE_STEPS})
    placed = uo.solve_models(splitting, [model], intervals=30)[model]
    fine = uo.solve_models(coarse, [model], intervals=160)[model]
    assert placed.intervals > first.intervals
    assert abs(placed.final_time - fine.final_time) <= abs(first.final_time - fine.final_time)


@pytest.mark.slow
def test_the_re_integration_drifts_on_the_weave_and_not_on_the_hairpin():
    """mesh_check: the slalom's first four-wheel solve re-integrates centimetres off its path
    (the yaw transients between the cones under-resolved on N = 40), the hairpin's
    bicycle solve does not; the per-interval excess is interval_excess's."""
    from uturn_ocp.analysis.verify import interval_excess, mesh_check
    from uturn_ocp.workflows import result_of
    slalom = uo.load_problem(ROOT / "problems" / "nvf_slalom.yaml")
    for problem, model, drifting in ((slalom, "four_wheel_free", True),
                                     (HAIRPIN, "bicycle_free", False)):
        r = result_of(nlp.solve(problem, model))
        excess, drifts = mesh_check(r, problem)
        assert drifts is drifting, (model, uo.verify(r, problem).reason)
        assert np.array_equal(excess, interval_excess(r, problem))
        assert (uo.verify(r, problem).max_position_deviation > 0.01) is drifting


@pytest.mark.slow
def test_a_drifting_re_integration_turns_the_placement_into_a_refinement():
    """Once ``check`` reports a drift, the placement splits on the collocation defect at
    PLACE_DEFECT_TOL as well (kind 'placement+defect'); the defect is then measured."""
    model = "bicycle_free"
    first = nlp.solve(HAIRPIN, model, 20)
    calm = refinement.place(HAIRPIN, model, first, max_iter=0,
                            check=lambda s: (np.zeros(s.transcription.intervals), False))
    assert calm.refinement["kind"] == "placement" and calm.refinement["tolerance"] is None
    assert calm.refinement["steps"][0]["max_error"] == 0.0  # not measured
    drifted = refinement.place(HAIRPIN, model, first, max_iter=1,
                               check=lambda s: (np.zeros(s.transcription.intervals), True))
    info = drifted.refinement
    assert info["kind"] == "placement+defect"
    assert info["tolerance"] == refinement.PLACE_DEFECT_TOL
    assert info["steps"][0]["max_error"] > refinement.PLACE_DEFECT_TOL  # N = 20 is coarse
    assert info["steps"][1]["intervals"] > 20  # split on the defect


@pytest.mark.slow
def test_the_combined_slip_fold_is_a_failed_check_not_a_crash():
    """With the combined-slip magic formula a tyre at its longitudinal limit sits at the fold
    of F_x(kappa): between the collocation points Newton may find no slip ratio. The default
    solve (mesh placement) still returns, and --verify reports the fold as its reason."""
    problem = uo.override(HAIRPIN, {"tyre.combined.type": "magic_formula"})
    r = uo.solve_models(problem, ["four_wheel_free"])["four_wheel_free"]
    assert r.success, r.status
    assert r.refinement["kind"] == "placement"
    check = uo.verify(r, problem)
    assert check.status == "failed" and "fold" in check.reason


def test_the_tightened_bounds_are_the_path_limits_of_their_interval_and_no_other_rows():
    """Transcription.limit_rows finds the model's h rows (their bounds are the limits'); a
    backoff moves each finite bound of those rows in its interval inwards, at every
    collocation point, leaves the relaxed drive/brake exclusion and every other row alone,
    and refuses a wrong shape, a negative value or a limit it would close."""
    tr = nlp.transcription(HAIRPIN, "four_wheel_free", 4)
    rows = tr.limit_rows()
    lo, hi = tr.model.h_bounds
    assert rows.shape == (4, tr.method.degree, lo.size)
    np.testing.assert_array_equal(tr.lbg[rows], np.broadcast_to(lo, rows.shape))
    np.testing.assert_array_equal(tr.ubg[rows], np.broadcast_to(hi, rows.shape))
    backoff = np.array([0.0, 0.02, 0.0, 0.0])
    lbg, ubg = tr.bounds(backoff)
    moved = np.flatnonzero((lbg != tr.lbg) | (ubg != tr.ubg))
    relaxed = np.array([lim.relaxation for lim in tr.model.path_limits
                        for _ in range(lim.size)])
    finite = np.isfinite(lo) | np.isfinite(hi)
    assert set(moved) == set(rows[1][:, finite & ~relaxed].ravel())
    np.testing.assert_allclose(ubg[rows[1]][:, np.isfinite(hi) & ~relaxed],
                               np.broadcast_to(hi - 0.02, rows[1].shape)[:, np.isfinite(hi)
                                                                          & ~relaxed])
    np.testing.assert_allclose(lbg[rows[1]][:, np.isfinite(lo)],
                               np.broadcast_to(lo + 0.02, rows[1].shape)[:, np.isfinite(lo)])
    assert relaxed.any() and tr.bounds(None)[0] is tr.lbg and tr.bounds(np.zeros(4))[1] is tr.ubg
    for bad in (np.zeros(3), -backoff, np.full(4, 1.5)):  # shape, sign, closes the slip limit
        with pytest.raises(ValueError):
            tr.bounds(bad)


@pytest.mark.slow
def test_a_hold_keeps_the_limits_between_the_points_at_a_small_and_safe_cost():
    """The four-wheel hairpin's first solve exceeds the friction ellipse between the points
    and fails --verify; the default placement holds the limits on the same mesh (one warm
    re-solve with the limits tightened where they were exceeded), and the held answer
    verifies. A tightened limit can only lengthen the optimal time, and it costs little:
    T rises by less than 0.1 %, far less than the mesh error of the first N = 40."""
    model = "four_wheel_free"
    first = uo.solve_models(uo.override(HAIRPIN, {"transcription.place": False}),
                            [model])[model]
    held = uo.solve_models(HAIRPIN, [model])[model]
    assert not uo.verify(first, HAIRPIN).passed
    info = held.refinement
    assert [st["how"] for st in info["steps"]][:2] == ["first", "hold"]
    assert {st["intervals"] for st in info["steps"]} == {first.intervals}
    assert info["converged"] and info["held"]["intervals"] > 0
    assert 0 < info["held"]["max_backoff"] <= refinement.HOLD_MAX
    assert uo.verify(held, HAIRPIN).passed
    assert first.final_time < held.final_time < 1.001 * first.final_time


@pytest.mark.slow
def test_a_hold_is_solved_with_the_hold_option_set_and_only_lengthens_the_time():
    """The hold re-solves the same NLP from its own solution with IPOPT's 'hold' option set
    (the warm set with the adaptive barrier kept out of its monotone mode), and a tightened
    limit can only lengthen the optimal time."""
    from uturn_ocp.solve.backends.ipopt import HOLD, OPTION_SETS
    assert OPTION_SETS["hold"] == {**OPTION_SETS["warm"], **HOLD}
    problem = uo.override(HAIRPIN, {"transcription.place": False})
    first = nlp.solve(problem, "bicycle_free", 12)
    assert first.success
    backoff = np.full(12, 0.02)
    held = refinement._hold(problem, "bicycle_free", first, backoff)
    assert held.success and held.attempts == ("hold",)
    np.testing.assert_array_equal(held.backoff, backoff)
    assert held.final_time > first.final_time


def test_a_hold_adds_the_excess_and_gives_way_to_a_split_where_it_cannot_help():
    """_held: the excess above LIMIT_TOL is added to the tightening; an interval that would
    need more than HOLD_MAX, a failed re-integration (inf) or an interval the last hold
    tightened that still exceeds as much as before asks for a split (None); an interval
    that exceeds for the first time after a hold is held too."""
    from types import SimpleNamespace
    tol = LIMIT_TOL
    first = SimpleNamespace(backoff=None)
    np.testing.assert_allclose(refinement._held(first, np.array([0.5 * tol, 4 * tol, 0.0])),
                               [0.0, 4 * tol, 0.0])
    assert refinement._held(first, np.array([0.0, refinement.HOLD_MAX + tol])) is None
    assert refinement._held(first, np.array([0.0, np.inf])) is None
    held = SimpleNamespace(backoff=np.array([0.0, 4 * tol, 0.0]))
    before = np.array([0.0, 4 * tol, 0.0])
    assert refinement._held(held, np.array([0.0, 4 * tol, 0.0]), before) is None  # no progress
    np.testing.assert_allclose(refinement._held(held, np.array([0.0, 2 * tol, 3 * tol]), before),
                               [0.0, 6 * tol, 3 * tol])  # less than before, and a newcomer
