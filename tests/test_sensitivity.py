"""Parametric sensitivities (analysis.sensitivity): limits where a derivative must vanish,
finite differences of full solves on the same branch, the checks, the command line."""
import json

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import kkt, sensitivity, sparse
from uturn_ocp.ocp.uturn import UTurn
from uturn_ocp.solve import nlp, strategies

from helpers import (assert_matches_finite_differences, bundled, derivatives_of,
                     finite_difference, run_cli)

N = 20
LOAD_TRANSFER_KEYS = ("vehicle.cg_height", "vehicle.track_front", "vehicle.track_rear",
                      "vehicle.load_transfer_front")


@pytest.fixture(scope="module")
def nvf():
    return uo.load_problem()


@pytest.fixture(scope="module")
def nvf_sensitivities(nvf_uturn):
    return {model: sensitivity.of(solution) for model, solution in nvf_uturn.items()}


def test_the_bicycle_does_not_see_cg_height_tracks_or_split(nvf_sensitivities):
    """The bicycle has no lateral load transfer: its T and R_eff cannot depend on h, the
    tracks or the front share of the transfer (to 1e-9), while the four-wheel model's do."""
    bicycle, four = nvf_sensitivities["bicycle"], nvf_sensitivities["four_wheel"]
    for key in LOAD_TRANSFER_KEYS:
        for out in ("final_time", "effective_radius", "width"):
            assert abs(bicycle.entries[key].derivatives[out]) <= 1e-9, (key, out)
    assert four.entries["vehicle.cg_height"].derivatives["effective_radius"] > 1.0
    # the NVF four-wheel car is front-limited (the steered track's moment loads the front):
    # a wider front track moves less load and turns tighter
    assert four.entries["vehicle.track_front"].derivatives["effective_radius"] < -0.1


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_scaling_mass_inertia_and_nominal_load_together_changes_nothing(nvf_sensitivities,
                                                                        model):
    """Dynamic similarity: with m, I_z and F_z,nom scaled by one factor every force and
    moment scales with it (the grip curve is D = F_z mu(F_z / F_z,nom)), so the turn is the
    same: the three elasticities of T and of R_eff sum to zero."""
    s = nvf_sensitivities[model]
    for out in ("final_time", "effective_radius"):
        e = [s.entries[k].elasticities[out]
             for k in ("vehicle.mass", "vehicle.yaw_inertia", "tyre.grip.fz_nom")]
        assert abs(sum(e)) <= 1e-4 * max(abs(v) for v in e), (out, e)


@pytest.mark.slow
def test_without_cg_height_the_four_wheel_model_does_not_see_tracks_or_split(nvf):
    """At h = 0 there is no load transfer, so the tracks and the split do not matter (to
    1e-9). The height itself does, to first order, through one term only: the axles' grip
    loss D(F+dF) + D(F-dF) - 2 D(F) is quadratic in the transfer dF ~ h, but the steered front
    track's yaw moment (t_f/2) sin delta (F_y,fl - F_y,fr) is linear in it. In a left turn it
    turns the car right, which relieves the rear-limited car's rear axle
    (F_yr L = m a_y a + M_track): a little height makes the turn quicker and tighter."""
    _, s = derivatives_of(uo.override(nvf, {"vehicle.cg_height": 0.0}), "four_wheel")
    for key in LOAD_TRANSFER_KEYS[1:]:
        for out in ("final_time", "effective_radius"):
            assert abs(s.entries[key].derivatives[out]) <= 1e-9, (key, out)
    height = s.entries["vehicle.cg_height"].derivatives
    assert height["final_time"] < -1e-2 and height["effective_radius"] < -1e-2


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_derivatives_match_finite_differences_of_full_solves(nvf, model):
    """The KKT derivatives of the leading design values against central differences of warm
    re-solves on the same branch (tol 1e-12: the differences need an exact optimum)."""
    problem = uo.override(nvf, {"solver.tol": 1e-12})
    solution, s = derivatives_of(problem, model)
    assert_matches_finite_differences(solution, s, (
        "vehicle.mass", "tyre.grip.mu_nom", "manoeuvre.speed", "vehicle.weight_front",
        "vehicle.cg_height"))


def test_the_envelope_check_holds_and_elasticities_are_consistent(nvf_sensitivities):
    """dJ/dP from the KKT solve equals dL/dP (envelope theorem); an elasticity is
    d y/d p times p / y; W = 2 R_eff."""
    s = nvf_sensitivities["four_wheel"]
    assert s.checks["envelope_residual"] < 1e-4
    assert s.checks["kkt_residual"] < 1e-9
    d = s.entries["vehicle.mass"]
    e = d.derivatives["effective_radius"] * d.value / s.values["effective_radius"]
    assert d.elasticities["effective_radius"] == pytest.approx(e, rel=1e-12)
    assert d.derivatives["width"] == pytest.approx(2 * d.derivatives["effective_radius"])


@pytest.mark.slow
def test_a_table_value_has_its_own_derivative():
    """A tabulated grip curve: one entry per table value, keyed ``tyre.grip.fy_max[i]``.
    Scaling the whole table by (1 + eps) is the sum of the entries' effects: checked against
    central differences of full solves with the table scaled, and more grip everywhere makes
    the turn tighter."""
    problem = uo.load_problem(bundled("nvf_dugoff_table"), {"solver.tol": 1e-12})
    solution, s = derivatives_of(problem, "four_wheel")
    table = [k for k in s.entries if k.startswith("tyre.grip.fy_max[")]
    fy = list(problem.tyre.grip.fy_max)
    assert len(table) == len(fy)
    kkt = sum(s.entries[k].derivatives["effective_radius"] * v for k, v in zip(table, fy))
    h = 1e-5
    R = []
    for sign in (1, -1):
        scaled = uo.override(problem, {"tyre.grip.fy_max": [v * (1 + sign * h) for v in fy]})
        r = nlp.solve(scaled, "four_wheel", N, warm=solution.warm,
                      fractions=solution.transcription.fractions(solution.P))
        R.append(r.metrics()["effective_radius"])
    fd = (R[0] - R[1]) / (2 * h)
    assert kkt < 0
    assert kkt == pytest.approx(fd, rel=1e-4)
    assert "dugoff" in s.note  # its curvature jump makes the derivatives approximate


@pytest.mark.slow
def test_rows_held_inside_the_relaxed_bounds_are_not_taken_as_exact_equalities():
    """The Dugoff bicycle holds its slip limits at more collocation points than its steer
    rate can hold independently; IPOPT leaves those rows inside its relaxed bounds with
    multipliers of 1e-6 to 1e-3. Measured from the relaxed bound they keep their barrier
    sigma (condensed, or as rows with compliance 1/sigma), and the derivatives match central
    differences of full solves to 1e-4 (from the original bound they were 0.1-0.8 % off; as
    exact equalities above sigma = 1e6 the smallest, fy_max[1], was 1e-3 off)."""
    problem = uo.load_problem(bundled("nvf_dugoff_table"), {"solver.tol": 1e-12})
    solution, s = derivatives_of(problem, "bicycle", intervals=None)
    for key in ("manoeuvre.speed", "vehicle.mass", "vehicle.weight_front",
                "tyre.grip.fy_max[1]", "tyre.grip.fy_max[2]"):
        fd = finite_difference(solution, key)
        for i, out in enumerate(("final_time", "effective_radius")):
            kkt = s.entries[key].derivatives[out]
            assert abs(kkt - fd[i]) <= 1e-4 * abs(fd[i]), (key, out, kkt, fd[i])


def test_an_unsolvable_compliant_form_falls_back_to_exact_equalities(nvf_uturn,
                                                                      nvf_sensitivities,
                                                                      monkeypatch):
    """Where the active rows' barrier form cannot be solved (here made singular on purpose),
    they are taken as exact equalities, the checks and the note say so, and on NVF (whose
    active rows are far from weak) the derivatives are those of the compliant form."""
    solution, s = nvf_uturn["bicycle"], nvf_sensitivities["bicycle"]
    assert s.checks["active_rows"] == "compliant"
    exact = kkt._compliance
    monkeypatch.setattr(kkt, "_compliance", lambda sigma, fixed: np.where(
        fixed, exact(sigma, fixed), np.nan))
    fallback = sensitivity.of(solution)
    assert fallback.checks["active_rows"] == "exact"
    assert "exact equalities" in fallback.note
    for key in ("vehicle.mass", "manoeuvre.speed", "tyre.grip.mu_nom"):
        for out in ("final_time", "effective_radius"):
            assert fallback.entries[key].derivatives[out] == pytest.approx(
                s.entries[key].derivatives[out], rel=1e-6)


def test_a_singular_system_is_a_residual_not_an_exception():
    K = ca.DM([[1.0, 1.0], [1.0, 1.0]])
    _, residual, _ = sparse.linear_solve(ca.sparsify(K), np.array([[1.0], [0.0]]))
    assert not residual <= sparse.RESIDUAL_TOL


def test_a_degenerate_entry_is_a_range_not_a_number():
    """When the weakly active set changes the derivative beyond DEGENERATE_TOL, the entry
    holds the range and a note, and no number."""
    names = ["final_time"]
    d = {"barrier": np.array([[1.0]]), "stiff": np.array([[1.2]]), "soft": np.array([[0.9]])}
    entry = sensitivity._entry("vehicle.mass", 400.0, np.array([1.0]), None, d, names,
                               {"final_time": 2.0}, (), True)
    assert entry.derivatives["final_time"] is None and entry.elasticities["final_time"] is None
    assert entry.ranges["final_time"] == (0.9, 1.2) and "degenerate" in entry.note
    close = {"barrier": np.array([[1.0]]), "stiff": np.array([[1.0 + 1e-6]]),
             "soft": np.array([[1.0 - 1e-6]])}
    entry = sensitivity._entry("vehicle.mass", 400.0, np.array([1.0]), None, close, names,
                               {"final_time": 2.0}, (), True)
    assert entry.derivatives["final_time"] == 1.0 and entry.note is None
    assert entry.elasticities["final_time"] == pytest.approx(200.0)


def test_rival_extremes_make_the_radius_one_sided():
    t = np.linspace(0.0, 1.0, 201)
    single = {"y": t * (1.5 - t)}  # one peak, the lowest point at the start
    double = {"y": np.abs(np.sin(2 * np.pi * t))}  # two equal peaks
    assert UTurn.metric_weights(single)["ties"] == ()
    assert "effective_radius" in UTurn.metric_weights(double)["ties"]


@pytest.mark.slow
def test_the_command_line_prints_sorts_writes_json_and_the_tornado(tmp_path, capsys):
    code, out, err = run_cli(["solve", "--sensitivities", "-N", N, "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    for model in ("bicycle", "four_wheel"):
        entry = data["results"][model]["sensitivities"]["vehicle.mass"]
        assert set(entry) >= {"final_time", "effective_radius", "width", "elasticity",
                              "value", "unit"}
        assert entry["unit"] == "kg" and entry["value"] == 400.0
        assert data["results"][model]["sensitivity_checks"]["envelope_residual"] < 1e-4
    code, out, err = run_cli(["solve", "--sensitivities", "-N", N, "--out", tmp_path / "o",
                              "--plot"], capsys)
    assert code == 0, err
    assert (tmp_path / "o" / "sensitivities.png").stat().st_size > 10_000
    assert "four-wheel minus bicycle, d(R_eff)/dp" in out
    for model in ("bicycle", "four_wheel"):
        rows = table_rows(out, model)
        assert len(rows) >= 10 and rows[0].split()[0] == "manoeuvre.speed"
        radius = [abs(float(row.split()[-1])) for row in rows]  # e(R_eff), the last column
        assert radius == sorted(radius, reverse=True)


def table_rows(out: str, model: str) -> list[str]:
    """The rows of ``model``'s sensitivity table in the printed output."""
    lines = out.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{model}: sensitivities"))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("  checks"))
    return lines[start + 2:end]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nvf_hairpin", "nvf_acceleration"])
def test_free_speed_time_derivatives_match_finite_differences(name):
    """Free speed: dT/dp from the KKT system against central differences of full solves,
    each design on its own mesh (the hairpin's nodes follow the arc's ends, so a straight's
    length moves them), to 1e-4; on the hairpin, with longitudinal transfer, the bicycle
    sees h too."""
    problem = uo.load_problem(bundled(name))
    for model in ("bicycle_free", "four_wheel_free"):
        solution = strategies.solve_starts(problem, model)
        s = sensitivity.of(solution)
        assert s.outputs == ("final_time",)
        assert s.checks["envelope_residual"] < 1e-5
        keys = ["vehicle.mass", "vehicle.cg_height", "tyre.grip.mu_nom",
                "vehicle.powertrain.max_drive_force"]
        if name == "nvf_hairpin":
            keys += ["road.entry_length", "road.inner_radius"]
        for key in keys:
            kkt = s.entries[key].derivatives["final_time"]
            value = s.entries[key].value
            h = 1e-5 * value
            T = [nlp.solve(sensitivity.with_value(problem, key, value + sg * h), model,
                           warm=solution.warm).final_time for sg in (1, -1)]
            fd = (T[0] - T[1]) / (2 * h)
            # a derivative near zero against 1 % of T / value (an elasticity error of 1e-6)
            scale = max(abs(fd), 1e-2 * s.values["final_time"] / value)
            assert abs(kkt - fd) <= 1e-4 * scale, (model, key, kkt, fd)
        if name == "nvf_hairpin":  # braking into the arc: longitudinal transfer costs time
            assert s.entries["vehicle.cg_height"].derivatives["final_time"] > 0.1


@pytest.mark.slow
def test_a_value_that_makes_the_mesh_jump_has_no_derivative():
    """On the FS-rules hairpin the straights' lengths move a whole interval between road
    pieces within the step (integer interval counts): T jumps there, so those entries are
    null with a note instead of a number, and the other entries are unaffected."""
    problem = uo.load_problem(bundled("nvf_min_hairpin"))
    s = sensitivity.of(strategies.solve_starts(problem, "bicycle_free"))
    for key in ("road.entry_length", "road.exit_length"):
        entry = s.entries[key]
        assert entry.derivatives["final_time"] is None and "jumps" in entry.note
    assert s.entries["vehicle.mass"].derivatives["final_time"] > 0


@pytest.mark.slow
def test_a_held_solution_has_the_derivatives_of_its_tightened_problem():
    """The default free-speed solve holds its limits by tightening them (solve.refinement):
    its KKT system is the tightened problem's (Solution.bounds), so dT/dp equals central
    differences of warm re-solves with the same tightening, to 1e-4. Taken from the NLP's own
    bounds instead, the tightened rows active at the optimum would look inactive."""
    from uturn_ocp.analysis.verify import mesh_check
    from uturn_ocp.solve import refinement
    from uturn_ocp.workflows import result_of
    problem = uo.load_problem(bundled("nvf_hairpin"))
    model = "four_wheel_free"
    held = refinement.place(problem, model, strategies.solve_starts(problem, model),
                            check=lambda s: mesh_check(result_of(s), problem), splits=0)
    assert held.backoff is not None and held.backoff.max() > 1e-3
    s = sensitivity.of(held)
    for key in ("vehicle.mass", "vehicle.cg_height", "tyre.grip.mu_nom"):
        value = s.entries[key].value
        h = 1e-5 * value
        T = [nlp.solve(sensitivity.with_value(problem, key, value + sg * h), model,
                       warm=held.warm, backoff=held.backoff).final_time for sg in (1, -1)]
        fd = (T[0] - T[1]) / (2 * h)
        kkt_value = s.entries[key].derivatives["final_time"]
        assert abs(kkt_value - fd) <= 1e-4 * max(abs(fd), 1e-2 * held.final_time / value), \
            (key, kkt_value, fd)


@pytest.mark.slow
def test_the_order_leaves_out_the_control_jumps_and_keeps_the_band():
    """``sparse.ordering_pattern`` drops the given couplings (both ways, in the kept rows'
    numbering) and nothing else; on the four-wheel hairpin's KKT pattern at N = 40 the band
    order without the control-jump couplings is about as narrow as on the NLP without the
    jump term (182 against 141, the jumps' own entries included), where following them
    would double it (277)."""
    band_order, ordering_pattern = sparse.band_order, sparse.ordering_pattern

    kept = np.array([0, 2, 3])  # K's rows 0, 2 and 3, dense: 0, 1 and 2 of the pattern
    out = ordering_pattern(ca.Sparsity.dense(3, 3), kept,
                           np.array([[2, 3], [0, 1]]))  # (0, 1): K's row 1 is not kept
    rows, cols = (np.asarray(a) for a in out.get_triplet())
    assert out.nnz() == 7 and not np.any((rows == 1) & (cols == 2)) \
        and not np.any((rows == 2) & (cols == 1))

    def bandwidth(tr, unordered):
        w, g, f = tr.nlp["x"], tr.nlp["g"], tr.nlp["f"]
        lam = ca.SX.sym("lam", g.numel())
        H = ca.hessian(f + ca.dot(lam, g), w)[0].sparsity()
        J = ca.jacobian(g, w).sparsity()
        K = ca.blockcat([[ca.DM(H, 1), ca.DM(J.T, 1)], [ca.DM(J, 1), ca.DM(J.size1(), J.size1())]])
        pattern = K.sparsity() + K.sparsity().T
        kept = np.arange(pattern.size1())
        order = band_order(ordering_pattern(pattern, kept, unordered))
        at = np.empty_like(order)
        at[order] = np.arange(order.size)
        rows, cols = (np.asarray(a) for a in pattern.get_triplet())
        dense = sparse.dense_rows(pattern)  # ordered last, outside the band
        inside = ~dense[rows] & ~dense[cols]
        return int(np.abs(at[rows] - at[cols])[inside].max())

    problem = uo.override(uo.load_problem(bundled("nvf_hairpin")), {"transcription.place": False})
    tr = nlp.transcription(problem, "four_wheel_free", 40)
    assert tr.ocp.jump_weight > 0
    with_jumps_ignored, followed = bandwidth(tr, tr.jump_pairs()), bandwidth(tr, None)
    without = bandwidth(nlp.transcription(uo.override(problem, {"transcription.jump_weight": 0}),
                                          "four_wheel_free", 40), None)
    assert with_jumps_ignored <= 1.35 * without and followed > 1.4 * with_jumps_ignored, \
        (with_jumps_ignored, without, followed)
