"""The NLP solver behind a seam (``solver.backend``, ``solve.backends``): the registry's
contract, the stage-wise layout of the transcription (``transcription.stages``) and its maps
back, and fatrop as an opt-in backend whose failures are statuses."""
from __future__ import annotations

import typing
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.config import ProblemError, fatrop as fatrop_options, messages, schema
from uturn_ocp.solve import compiled, nlp
from uturn_ocp.solve.backends import BACKENDS, KINDS, Backend, backend
from uturn_ocp.solve.backends import fatrop as fatrop_backend
from uturn_ocp.transcription import Structure
from uturn_ocp.transcription.stages import COPY, stage_layout

ROOT = Path(__file__).resolve().parents[1]
NVF = uo.load_problem()
HAIRPIN = uo.override(uo.load_problem(ROOT / "problems" / "nvf_hairpin.yaml"),
                      {"transcription.place": False})
N_SMALL = 12
METHODS = ("options", "prepare", "solver", "arguments", "outcome", "derivative_functions")


def on(backend_name: str, problem=NVF, **options):
    changes = {"solver.backend": backend_name}
    if options:
        changes[f"solver.{backend_name}"] = options
    return uo.override(problem, changes)


def test_every_backend_keeps_the_contract_and_the_schema_names_exactly_the_registry():
    literal = typing.get_args(schema.Solver.model_fields["backend"].annotation)
    assert set(literal) == set(BACKENDS) == set(messages.ALLOW_LISTS)
    assert schema.Solver().backend == "ipopt"
    for name, b in BACKENDS.items():
        assert isinstance(b, Backend) and b.name == name and backend(name) is b
        assert name in schema.Solver.model_fields, name  # solver.<backend>: its options
        assert isinstance(b.compiled, bool)
        for method in METHODS:
            assert getattr(type(b), method) is not getattr(Backend, method), (name, method)
        assert tuple(b.option_sets) == KINDS, name
        for kind in KINDS:
            for speed in ("constant", "free"):
                options = b.options(NVF.solver, kind, speed)
                hash(tuple(sorted(options.items())))  # the build cache's key
    with pytest.raises(uo.ArgumentError, match="must be one of"):
        backend("knitro")


def test_the_options_of_one_backend_are_refused_under_the_other():
    assert on("fatrop", mu_init=0.1).solver.fatrop == {"mu_init": 0.1}
    assert on("ipopt", mu_init=0.1).solver.ipopt == {"mu_init": 0.1}
    with pytest.raises(ProblemError, match="read only with solver.backend: fatrop"):
        uo.override(NVF, {"solver.fatrop": {"mu_init": 0.1}})
    with pytest.raises(ProblemError, match="read only with solver.backend: ipopt"):
        uo.override(NVF, {"solver.backend": "fatrop", "solver.ipopt": {"mu_init": 0.1}})
    with pytest.raises(ProblemError, match="solver.fatrop.bogus: is not an allowed fatrop"):
        on("fatrop", bogus=1)


def test_the_problem_options_reach_fatrop_and_win():
    options = backend("fatrop").options(on("fatrop", mu_init=0.2, tol=1e-7).solver, "warm",
                                        "constant")
    assert options["fatrop.mu_init"] == 0.2 and options["fatrop.tol"] == 1e-7
    assert options["fatrop.max_iter"] == NVF.solver.max_iter
    assert backend("fatrop").options(NVF.solver, "fallback", "free")["fatrop.max_iter"] == \
        3 * NVF.solver.max_iter


def test_docs_list_every_allowed_fatrop_option():
    text = (ROOT / "docs" / "input.md").read_text()
    section = text[text.index("## fatrop options"):]
    for name in fatrop_options.ALLOWED:
        assert f"| `{name}` |" in section, name
    assert "| `solver.backend` |" in text and "| `solver.ipopt`, `solver.fatrop` |" in text


@pytest.mark.parametrize("problem, model", [(NVF, "bicycle"), (HAIRPIN, "bicycle_free")],
                         ids=["uturn-free-horizon", "hairpin-globals"])
def test_the_stage_layout_is_the_transcription_in_another_order(problem, model):
    """Rows, objective and bounds of the stage NLP at the stage image of a point are the
    transcription's; the point and the multipliers map back (a shared variable's bound
    multipliers summed over its copies)."""
    tr = nlp.transcription(problem, model, N_SMALL)
    st = stage_layout(tr)
    P, w = nlp.default_start(problem, tr)
    w = w + 0.01 * np.sin(np.arange(w.size))  # not on any bound or special point
    tool = ca.Function("tool", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["f"], tr.nlp["g"]])
    stage = ca.Function("stage", [st.nlp["x"], st.nlp["p"]], [st.nlp["f"], st.nlp["g"]])
    f, g = (np.asarray(a).ravel() for a in tool(w, P))
    v = st.stage_point(w)
    fs, gs = (np.asarray(a).ravel() for a in stage(v, P))
    own = st.rows != COPY
    assert fs[0] == pytest.approx(f[0], rel=1e-12)
    np.testing.assert_allclose(gs[own], g[st.rows[own]], rtol=0, atol=1e-12)
    assert np.all(gs[~own] == 0) and sorted(st.rows[own]) == list(range(g.size))
    assert sum(st.nx[:-1]) + sum(st.nu) + st.nx[-1] == v.size
    assert sum(st.ng) + sum(st.nx[1:]) == gs.size  # dynamics: a row per next-stage state
    np.testing.assert_array_equal(st.point(v), w)
    np.testing.assert_array_equal(st.lbx, tr.lbw[st.where])
    lam_x, lam_g = st.multipliers(np.ones(v.size), np.arange(gs.size, dtype=float))
    copies = np.bincount(st.where, minlength=w.size)
    np.testing.assert_array_equal(lam_x, copies)
    assert copies.max() == tr.intervals + 1  # T, or the hairpin's final-time global
    if tr.ocp.jump_weight:  # each control but the last also the next stage's copy
        assert np.all(copies[tr.index["U"][:-1]] == 2) and np.all(copies[tr.index["U"][-1]] == 1)
    np.testing.assert_array_equal(lam_g[st.rows[own]], np.flatnonzero(own))


@pytest.fixture(scope="module")
def pair():
    """The default U-turn at N_SMALL, bicycle, by IPOPT and by fatrop."""
    return (nlp.solve(NVF, "bicycle", N_SMALL),
            nlp.solve(on("fatrop"), "bicycle", N_SMALL))


@pytest.mark.slow
def test_fatrop_solves_the_default_uturn_to_ipopts_optimum(pair):
    """The same optimum, primal and dual, in the transcription's own order: a fatrop
    solution is a normal Solution (trajectory, metrics, warm start)."""
    ipopt, fatrop = pair
    assert ipopt.success and fatrop.success, (fatrop.status, fatrop.message)
    assert fatrop.status == "Success" and fatrop.iterations > 0
    assert fatrop.final_time == pytest.approx(ipopt.final_time, rel=1e-6)
    assert fatrop.metrics()["effective_radius"] == pytest.approx(
        ipopt.metrics()["effective_radius"], rel=1e-4)
    scale = np.abs(ipopt.lam_g).max()
    np.testing.assert_allclose(fatrop.lam_g, ipopt.lam_g, rtol=0, atol=1e-4 * scale)
    np.testing.assert_allclose(fatrop.lam_x, ipopt.lam_x, rtol=0,
                               atol=1e-4 * np.abs(ipopt.lam_x).max())
    assert set(fatrop.warm) == {"w", "lam_x", "lam_g", "P"}


def test_a_fatrop_failure_is_a_status_with_its_point():
    short = uo.override(on("fatrop"), {"solver.max_iter": 3})
    result = nlp.solve(short, "bicycle", N_SMALL)
    assert not result.success and result.status == "Maximum_Iterations_Exceeded"
    assert "solver.max_iter" in result.message and result.has_point


def test_fatrop_statuses_and_the_guard_on_a_reported_success():
    status = fatrop_backend._status
    assert status(0, 40, True, 100) == "Success"
    assert status(0, 0, False, 100) == "Invalid_Point"
    assert status(-1, 5, True, 100) == "Exception"
    assert status(1, 101, True, 100) == "Maximum_Iterations_Exceeded"
    assert status(1, 40, True, 100) == "Not_Converged"
    assert set(fatrop_backend.FATROP_STATUS) == {"Success", "Invalid_Point", "Exception",
                                                 "Maximum_Iterations_Exceeded", "Not_Converged"}
    st = stage_layout(nlp.transcription(NVF, "bicycle", N_SMALL))
    nan = {"x": np.full(st.lbx.size, np.nan), "lam_x": np.zeros(st.lbx.size),
           "lam_g": np.zeros(st.lbg.size), "g": np.zeros(st.lbg.size), "f": 1.0}
    out = backend("fatrop").outcome(st, nan, {"return_status": 0, "iter_count": 0},
                                    {"fatrop.max_iter": 100})
    assert out.status == "Invalid_Point" and not out.success


def test_the_compiled_cache_is_ipopt_only_and_fatrop_builds_in_memory(monkeypatch):
    monkeypatch.setenv(compiled.ENV, "1")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        b = nlp.built(on("fatrop"), "bicycle", N_SMALL)
    assert b.library is None and b.backend == "fatrop"
    assert any(issubclass(w.category, compiled.CompiledCacheWarning)
               and "IPOPT solvers only" in str(w.message) for w in caught)


def test_no_derivative_functions_come_from_a_fatrop_build_alone():
    nlp.forget_builds()
    nlp.built(on("fatrop"), "bicycle", N_SMALL)
    structure = Structure.of(NVF, "bicycle", N_SMALL)
    assert nlp.derivative_functions(structure) == {}
    nlp.built(NVF, "bicycle", N_SMALL)
    assert set(nlp.derivative_functions(structure)) == {"grad_f", "jac_g", "hess_lag"}
