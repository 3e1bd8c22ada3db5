"""Independent re-integration (verify.py): physics of the check, not stored numbers."""
import json
from dataclasses import replace

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import integrate, verify
from uturn_ocp.models import TyreModel, build
from uturn_ocp.output import jsonable

from helpers import bundled, run
NVF = uo.load_problem()
DEFAULT = NVF.transcription.intervals
COARSE, FINE = 5, 2 * DEFAULT


def at(N):
    return uo.override(NVF, {"transcription.intervals": N})


@pytest.fixture(scope="module")
def solved():
    """{N: {model: (problem, Result)}} for the N this file needs (each solved once)."""
    out = {}
    for N in (COARSE, DEFAULT, FINE):
        problem = at(N)
        out[N] = {m: (problem, r) for m, r in uo.solve_models(problem).items()}
    return out


def check(solved, N, model, **options):
    problem, result = solved[N][model]
    return verify.verify(result, problem, **options)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_default_mesh_reintegration_passes_the_default_tolerance(solved, model):
    """At the default mesh both models re-integrate to < 1 cm and < 1 mrad and keep every
    limit between the nodes (the graded mesh resolves the open-loop unstable exit)."""
    v = check(solved, DEFAULT, model)
    assert v.passed, v.reason
    assert v.max_position_deviation < verify.POSITION_TOL
    assert v.max_heading_deviation < verify.HEADING_TOL
    assert abs(v.final_course_angle_error) < verify.HEADING_TOL
    assert set(v.violations) == {"slip", "wheel_load", "steer", "steer_rate"}
    for name in ("slip", "wheel_load", "steer", "steer_rate"):
        assert v.violation(name) <= 1e-4, name
    assert v.grid_points > DEFAULT * verify.SUBSTEPS


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_deviation_shrinks_with_the_mesh_and_a_coarse_mesh_fails(solved, model):
    coarse, default, fine = (check(solved, N, model) for N in (COARSE, DEFAULT, FINE))
    assert coarse.max_position_deviation > default.max_position_deviation \
        > fine.max_position_deviation
    assert coarse.max_position_deviation > verify.POSITION_TOL
    assert not coarse.passed and coarse.status == "failed"
    assert "position deviation" in coarse.reason


@pytest.mark.slow
def test_tolerance_is_configurable(solved):
    v = check(solved, DEFAULT, "four_wheel")
    tight = check(solved, DEFAULT, "four_wheel", position_tol=v.max_position_deviation / 2,
                  heading_tol=1.0)
    assert not tight.passed and "position deviation" in tight.reason
    loose = check(solved, COARSE, "four_wheel", position_tol=10.0, heading_tol=10.0)
    assert "position deviation" not in loose.reason


@pytest.mark.slow
def test_uses_the_mesh_boundaries_not_a_uniform_grid(solved):
    """Splitting every interval at an uneven point (same steer rate on both halves) is the
    same control on another mesh: the verification must not change (to 0.1 mm; the unstable
    exit amplifies the integrator's restarts). Reading the graded mesh's steer rates on a
    uniform grid is another control, and the check sees it."""
    problem, r = solved[DEFAULT]["four_wheel"]
    t, rate = r.mesh["t"], r.mesh["delta_rate"]
    assert np.ptp(np.diff(t)) > 0.5 * np.diff(t).mean()  # the default mesh is graded
    cut = t[:-1] + np.linspace(0.2, 0.8, t.size - 1) * np.diff(t)
    split_mesh = {"t": np.sort(np.r_[t, cut]), "delta_rate": np.repeat(rate, 2)}
    base = verify.verify(r, problem)
    split = verify.verify(replace(r, mesh=split_mesh), problem)
    assert abs(split.max_position_deviation - base.max_position_deviation) < 1e-4
    uniform = {"t": np.linspace(0.0, t[-1], t.size), "delta_rate": rate}
    wrong = verify.verify(replace(r, mesh=uniform), problem)
    assert wrong.max_position_deviation > 100 * max(base.max_position_deviation, 1e-4)


def test_straight_running_is_exact():
    model = build("four_wheel", TyreModel.of(NVF.tyre))
    sim = integrate.simulate(model, model.param_values(NVF), [0.0, 0.7, 2.0],
                             {"delta_rate": [0.0, 0.0]})
    assert sim.success
    assert np.allclose(sim["x"], NVF.manoeuvre.speed * sim.t, atol=1e-9)
    for name in ("y", "psi", "beta", "r", "delta"):
        assert np.allclose(sim[name], 0.0, atol=1e-12)
    assert np.allclose(sim["Fz_fr"], sim["Fz_fl"])  # no a_y, no transfer


@pytest.mark.slow
def test_a_failed_solve_is_not_verified_not_an_exception(solved):
    _, r = solved[DEFAULT]["bicycle"]
    empty = replace(r, success=False, status="Restoration_Failed", trajectory={}, mesh={},
                    warm={})
    v = verify.verify(empty, NVF)
    assert v.status == "not_verified" and not v.passed
    assert "Restoration_Failed" in v.reason
    d = jsonable(v.as_dict())
    assert d["max_position_deviation"] is None and d["passed"] is False
    json.dumps(d, allow_nan=False)


@pytest.mark.slow
def test_cli_verify_json_and_exit_codes():
    ok = run("solve", "--verify", "--json")  # the default mesh
    assert ok.returncode == 0, ok.stderr
    data = json.loads(ok.stdout)
    for m in ("bicycle", "four_wheel"):
        v = data["results"][m]["verification"]
        assert v["passed"] is True and v["max_position_deviation"] < 0.01
    coarse = run("solve", "-N", "5", "--model", "four_wheel", "--verify")
    assert coarse.returncode == 1
    assert "verification failed" in coarse.stderr and "Traceback" not in coarse.stderr
    assert "verification" in coarse.stdout and "failed" in coarse.stdout
    bad = run("solve", "--verify", "--verify-tol", "0")
    assert bad.returncode == 2 and "--verify-tol" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_a_limit_excess_is_located_by_time_and_entry():
    """The worst excess of each limit comes with where it is: the sample's time and, for a
    limit per axle or per tyre, which one (a synthetic simulation, three samples)."""
    model = build("four_wheel", TyreModel.of(NVF.tyre))
    t = np.array([0.0, 0.5, 1.0])
    h = np.zeros((t.size, model.h.size))
    slip = model.h.slice("slip")
    h[1, slip.start + 1] = 1.2                      # the rear axle at 1.2 x its slip limit
    loads = {f"Fz_{w}": np.full(t.size, 500.0) for w in ("fl", "fr", "rl", "rr")}
    loads["Fz_fr"][2] = -7.0                        # the front-right tyre pulls on the road
    columns = {**loads, "delta": np.zeros(t.size), "delta_rate": np.zeros(t.size)}
    sim = integrate.Simulation(t, columns, h, np.full_like(h, 0.1), np.array([-1, 0, 0]), True, "")
    values = {"m": 300.0, "delta_max": 0.45, "delta_rate_max": 1.0}
    out = verify.limit_excess(model, sim, values)
    assert out["slip"][:3] == pytest.approx((0.2 * 0.1, 0.1, 0.5))
    assert out["slip"][3] == "rear axle"
    assert out["wheel_load"][:3] == pytest.approx((7.0, 300.0 * 9.81, 1.0), rel=1e-3)
    assert out["wheel_load"][3] == "fr tyre"
    assert out["steer"][2:] == (0.0, "")            # one entry: no part named


@pytest.mark.slow
def test_solve_and_verify_reintegrates_a_placed_solution_once(monkeypatch):
    """``solve_and_verify`` (what ``solve --verify`` runs) gives the Result of
    ``solve_models`` and the Verification of ``verify``, and re-integrates the final
    solution once: the mesh placement's last check and the verification share it (the
    skidpad's placement checks its first solve, which holds). Without the shared
    re-integration, ``verify`` integrates it again, to the same Verification."""
    skidpad = uo.override(uo.load_problem(bundled("nvf_skidpad")),
                          {"transcription.intervals": 10})
    calls = []
    real = verify.simulate
    monkeypatch.setattr(verify, "simulate", lambda *a, **k: calls.append(1) or real(*a, **k))
    results, checks = uo.solve_and_verify(skidpad, ["four_wheel_free"])
    result, fused = results["four_wheel_free"], checks["four_wheel_free"]
    assert result.refinement["kind"] == "placement" and len(result.refinement["steps"]) == 1
    assert len(calls) == 1 and fused.passed
    verify._last_run.clear()
    again = verify.verify(result, skidpad)
    assert len(calls) == 2
    assert jsonable(again.as_dict()) == jsonable(fused.as_dict())
    alone = uo.solve_models(skidpad, ["four_wheel_free"])["four_wheel_free"]
    assert alone.final_time == result.final_time and alone.iterations == result.iterations


@pytest.mark.slow
def test_a_model_whose_process_dies_under_solve_and_verify_is_a_status(monkeypatch):
    """A model's forked process killed without a word (SIGKILL, as the out-of-memory killer
    would) gives that model a failed Result (``worker_died``) and a 'not_verified'
    Verification; the other model is solved and verified."""
    import os
    import signal

    from uturn_ocp import workflows
    skidpad = uo.override(uo.load_problem(bundled("nvf_skidpad")),
                          {"transcription.intervals": 10})
    real = workflows._solve_model

    def dies_on_four_wheel(problem, model, *rest):
        if model == "four_wheel_free":
            os.kill(os.getpid(), signal.SIGKILL)
        return real(problem, model, *rest)

    monkeypatch.setattr(workflows, "_solve_model", dies_on_four_wheel)
    results, checks = uo.solve_and_verify(skidpad, jobs=2)
    assert results["four_wheel_free"].status == workflows.WORKER_DIED
    assert checks["four_wheel_free"].status == "not_verified"
    assert results["bicycle_free"].success and checks["bicycle_free"].passed
