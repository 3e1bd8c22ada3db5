"""Independent re-integration (verify.py): physics of the check, not stored numbers."""
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uturn_ocp import loader, solver, verify, vehicles
from uturn_ocp.tyres import TyreModel

ROOT = Path(__file__).resolve().parents[1]
NVF = loader.load(None)


def at(N):
    return loader.override(NVF, {"transcription.intervals": N})


@pytest.fixture(scope="module")
def solved():
    """{N: {model: (problem, Result)}} for the N this file needs (each solved once)."""
    out = {}
    for N in (5, 60, 120):
        problem = at(N)
        out[N] = {m: (problem, r) for m, r in solver.solve_models(problem).items()}
    return out


def check(solved, N, model, **options):
    problem, result = solved[N][model]
    return verify.verify(result, problem, **options)


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_fine_mesh_reintegration_passes_the_default_tolerance(solved, model):
    """At N = 120 both models re-integrate to < 1 cm and < 1 mrad and keep every limit
    between the nodes. (At the default N = 60 only the bicycle does: docs/model.md §12.)"""
    v = check(solved, 120, model)
    assert v.passed, v.reason
    assert v.max_position_deviation < verify.POSITION_TOL
    assert v.max_heading_deviation < verify.HEADING_TOL
    assert abs(v.final_course_angle_error) < verify.HEADING_TOL
    for name in ("slip_violation", "wheel_load_violation", "steer_violation",
                 "steer_rate_violation"):
        assert getattr(v, name) <= 1e-6, name
    assert v.grid_points > 120 * verify.SUBSTEPS


def test_default_mesh_bicycle_passes(solved):
    v = check(solved, 60, "bicycle")
    assert v.passed, v.reason


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_deviation_shrinks_with_the_mesh_and_a_coarse_mesh_fails(solved, model):
    coarse, default, fine = (check(solved, N, model) for N in (5, 60, 120))
    assert coarse.max_position_deviation > default.max_position_deviation \
        > fine.max_position_deviation
    assert coarse.max_position_deviation > verify.POSITION_TOL  # 3 cm / 1.1 m measured
    assert not coarse.passed and coarse.status == "failed"
    assert "position deviation" in coarse.reason


def test_tolerance_is_configurable(solved):
    v = check(solved, 120, "four_wheel")
    tight = check(solved, 120, "four_wheel", position_tol=v.max_position_deviation / 2,
                  heading_tol=1.0)
    assert not tight.passed and "position deviation" in tight.reason
    loose = check(solved, 60, "four_wheel", position_tol=1.0, heading_tol=1.0)
    assert loose.passed, loose.reason


def test_uses_the_mesh_boundaries_not_a_uniform_grid(solved):
    """Splitting every interval at an uneven point (same steer rate on both halves) is the
    same control on a non-uniform mesh: the verification must not change. (Only to 1e-3:
    the open-loop unstable exit amplifies the integrator's 1e-10 restarts; a uniform-grid
    reading of this mesh would be off by metres.)"""
    problem, r = solved[60]["four_wheel"]
    t, rate = r.mesh["t"], r.mesh["delta_rate"]
    cut = t[:-1] + np.linspace(0.2, 0.8, t.size - 1) * np.diff(t)
    mesh = {"t": np.sort(np.r_[t, cut]), "delta_rate": np.repeat(rate, 2)}
    base = verify.verify(r, problem)
    split = verify.verify(replace(r, mesh=mesh), problem)
    assert split.max_position_deviation == pytest.approx(base.max_position_deviation, rel=1e-3)
    assert split.max_heading_deviation == pytest.approx(base.max_heading_deviation, rel=1e-3)


def test_straight_running_is_exact():
    model = vehicles.build("four_wheel", TyreModel.of(NVF.tyre))
    sim = verify.simulate(model, model.param_values(NVF), [0.0, 0.7, 2.0], [0.0, 0.0])
    assert sim.success
    assert np.allclose(sim.x[:, 0], NVF.manoeuvre.speed * sim.t, atol=1e-9)
    assert np.allclose(sim.x[:, 1:], 0.0, atol=1e-12)
    assert np.allclose(sim.Fz[:, 1], sim.Fz[:, 0])  # no a_y, no transfer


def test_a_failed_solve_is_not_verified_not_an_exception(solved):
    _, r = solved[60]["bicycle"]
    empty = replace(r, success=False, status="Restoration_Failed", trajectory={}, mesh={},
                    warm={})
    v = verify.verify(empty, NVF)
    assert v.status == "not_verified" and not v.passed
    assert "Restoration_Failed" in v.reason
    d = v.as_dict()
    assert d["max_position_deviation"] is None and d["passed"] is False
    json.dumps(d)


def run(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "uturn_ocp", "solve", *args],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)


def test_cli_verify_json_and_exit_codes():
    ok = run("-N", "120", "--verify", "--json")
    assert ok.returncode == 0, ok.stderr
    data = json.loads(ok.stdout)
    for m in ("bicycle", "four_wheel"):
        v = data["results"][m]["verification"]
        assert v["passed"] is True and v["max_position_deviation"] < 0.01
    coarse = run("-N", "5", "--model", "four_wheel", "--verify")
    assert coarse.returncode == 1
    assert "verification failed" in coarse.stderr and "Traceback" not in coarse.stderr
    assert "verification" in coarse.stdout and "failed" in coarse.stdout
    bad = run("--verify", "--verify-tol", "0")
    assert bad.returncode == 2 and "--verify-tol" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
