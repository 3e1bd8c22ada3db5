"""The speed work of issue 10 changes nothing but speed: the NLP mapped from one interval
Function is the NLP of the per-interval loop, and a solver from the compiled cache reaches the
very same point as the in-memory one (or the in-memory build is used, with a warning).
Timings live in scripts/benchmark.py, never here."""
from __future__ import annotations

import os

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.solve import compiled, nlp, precompile
from uturn_ocp.solve.backends.ipopt import ipopt_options
from uturn_ocp.transcription import Structure, derivatives

from helpers import bundled


def _loop_nlp(tr):
    """The NLP's constraints and objective built interval by interval, collocation point by
    collocation point (the transcription before the mapped interval Function), on the same
    symbols as ``tr.nlp``."""
    ocp, model, colloc = tr.ocp, tr.model, tr.colloc
    N, d, idx = tr.intervals, tr.method.degree, tr.index
    w, P = tr.nlp["x"], tr.nlp["p"]
    q = tr.P.split(P)
    p = P[tr.P.block(model.p)]
    s_x, s_u, s_z = (ca.vertcat(*[q[n] for n in ocp.scaled_by(lay)])
                     for lay in (model.x, model.u, model.z))
    T_scaled = w[idx["T"][0]]
    T = T_scaled * q["scale_T"]
    g_ = {g: w[idx[g][0]] for g in ocp.globals.names}
    X = lambda i: w[i.tolist()] * s_x  # noqa: E731
    rows = []
    for k in range(N):
        Xc = [X(idx["X"][k])] + [X(idx["Xc"][k, j]) for j in range(d)]
        u = w[idx["U"][k].tolist()] * s_u
        for j in range(1, d + 1):
            out = model.f(x=Xc[j], u=u, z=w[idx["Z"][k, j - 1].tolist()] * s_z, p=p)
            slope = sum(colloc.C[r, j] * Xc[r] for r in range(d + 1))
            rows += [(slope - T * q["mesh_fractions"][k] * out["xdot"]) / s_x,
                     out["alg"] / s_z, out["h"]]
            rows += [e for e, _, _ in ocp.path(model.x.split(Xc[j]), g_, q)]
        end = sum(colloc.D[r] * Xc[r] for r in range(d + 1))
        rows.append((X(idx["X"][k + 1]) - end) / s_x)
    rows += [e for e, _, _ in ocp.terminal(model.x.split(X(idx["X"][N])), g_, q)]
    for k in range(N + 1):
        rows += [e for e, _, _ in ocp.nodes(model.x.split(X(idx["X"][k])), g_, q)]
    effort = sum(q["mesh_fractions"][k] * ca.sumsqr(w[idx["U"][k].tolist()]) for k in range(N))
    return ocp.objective(T_scaled, g_) + ocp.control_weight * effort, ca.vertcat(*rows)


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
@pytest.mark.parametrize("settings", [{}, {"manoeuvre.objective": "width"},
                                      {"transcription.scheme": "legendre",
                                       "manoeuvre.exit": "free"}])
def test_the_mapped_interval_nlp_is_the_loop_nlp(model, settings):
    """Same rows in the same order with the same values and derivatives, the manoeuvre's
    path constraints (the width objective's 0 <= y <= W) included."""
    problem = uo.override(uo.load_problem(), settings)
    tr = Structure.of(problem, model, 5).build()
    f_loop, g_loop = _loop_nlp(tr)
    w, P = tr.nlp["x"], tr.nlp["p"]
    both = ca.Function("both", [w, P], [tr.nlp["f"], f_loop, tr.nlp["g"], g_loop,
                                        ca.jacobian(tr.nlp["g"], w), ca.jacobian(g_loop, w)])
    rng = np.random.default_rng(3)
    f, f_ref, g, g_ref, J, J_ref = both(rng.uniform(0.2, 1, w.numel()),
                                        rng.uniform(0.5, 1.5, P.numel()))
    assert g.numel() == g_ref.numel() == tr.lbg.size
    assert float(f) == pytest.approx(float(f_ref), rel=1e-14)
    np.testing.assert_allclose(np.asarray(g).ravel(), np.asarray(g_ref).ravel(), rtol=1e-13,
                               atol=1e-13)
    np.testing.assert_array_equal(np.asarray(J.sparsity()), np.asarray(J_ref.sparsity()))
    np.testing.assert_allclose(J.full(), J_ref.full(), rtol=1e-13, atol=1e-13)
    if settings.get("manoeuvre.objective") == "width":
        assert np.isinf(tr.lbg).any()  # the path constraint y/scale_W - W <= 0 is there


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nvf_hairpin", "nvf_skidpad"])
def test_merged_subexpressions_change_the_operations_not_the_nlp(name):
    """The free-speed NLP with the interval's common subexpressions merged (``ca.cse``) has
    the rows, values, Jacobian and Lagrangian Hessian of the unmerged one (to rounding), with
    fewer operations; the U-turn is built unmerged."""
    import dataclasses
    problem = uo.load_problem(bundled(name))
    structure = Structure.of(problem, "four_wheel_free", 6)
    merged = structure.build()
    assert merged.ocp.merge_subexpressions
    plain = structure.method.transcribe(dataclasses.replace(structure.ocp(),
                                                            merge_subexpressions=False))
    assert not Structure.of(uo.load_problem(), "four_wheel", 6).build().ocp.merge_subexpressions
    assert merged.interval.n_instructions() < plain.interval.n_instructions()
    values = []
    for tr in (merged, plain):
        w, P = tr.nlp["x"], tr.nlp["p"]
        lam = ca.SX.sym("lam", tr.nlp["g"].numel())
        lag = tr.nlp["f"] + ca.dot(lam, tr.nlp["g"])
        values.append(ca.Function("v", [w, P, lam], [tr.nlp["g"], ca.jacobian(tr.nlp["g"], w),
                                                     ca.hessian(lag, w)[0]]))
    rng = np.random.default_rng(5)
    n_w, n_p, n_g = merged.nlp["x"].numel(), merged.nlp["p"].numel(), merged.lbg.size
    point = (rng.uniform(0.2, 1, n_w), merged.parameters(problem, _scales(merged, problem)),
             rng.uniform(-1, 1, n_g))
    assert n_p == point[1].size
    for a, b in zip(values[0](*point), values[1](*point)):
        np.testing.assert_array_equal(np.asarray(a.sparsity()), np.asarray(b.sparsity()))
        scale = max(1.0, float(np.max(np.abs(b.full()))))
        np.testing.assert_allclose(a.full(), b.full(), rtol=1e-11, atol=1e-11 * scale)


@pytest.mark.parametrize("name, model, settings", [
    ("nvf", "bicycle", {}),
    ("nvf", "four_wheel", {"transcription.scheme": "legendre", "manoeuvre.exit": "free"}),
    ("nvf", "four_wheel", {"manoeuvre.objective": "width"}),
    ("nvf_hairpin", "four_wheel_free", {}),
    ("nvf_skidpad", "bicycle_free", {}),
])
def test_the_assembled_derivatives_are_the_symbolic_ones(name, model, settings):
    """IPOPT's Jacobian, Lagrangian Hessian (upper triangle) and objective gradient assembled
    from one interval's derivatives (``transcription.derivatives``) have the values (1e-12),
    on a pattern within theirs, of the whole NLP's symbolic derivatives at a random point, with a
    random objective factor and multipliers; the NLP handed to nlpsol has the same f and g.
    The cases cover a free horizon, Legendre, a path constraint, globals and a fixed
    horizon with merged subexpressions."""
    path = bundled(name)
    problem = uo.override(uo.load_problem(path), settings)
    tr = Structure.of(problem, model, 6).build()
    nlp, functions = derivatives.for_ipopt(tr)
    w, P, f, g = (tr.nlp[k] for k in ("x", "p", "f", "g"))
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    symbolic = {
        "jac_g": ca.Function("j", [w, P], [g, ca.jacobian(g, w)]),
        "hess_lag": ca.Function("h", [w, P, lam_f, lam_g], [ca.triu(
            ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])]),
        "grad_f": ca.Function("f", [w, P], [f, ca.gradient(f, w)]),
    }
    rng = np.random.default_rng(3)
    x = rng.uniform(0.2, 1.0, w.numel())
    p = tr.parameters(problem, _scales(tr, problem))
    args = {"jac_g": (x, p), "grad_f": (x, p),
            "hess_lag": (x, p, rng.uniform(0.5, 2), rng.uniform(-1, 1, g.numel()))}
    for key, reference in symbolic.items():
        for a, b in zip(functions[key].call(list(args[key])), reference.call(list(args[key]))):
            # the pattern: the symbolic one's, less the structural zeros that the whole
            # graph's merged subexpressions leave in the free-speed Hessian
            assert a.sparsity().is_subset(b.sparsity()), key
            scale = max(1.0, float(np.max(np.abs(b.full()))))
            np.testing.assert_allclose(a.full(), b.full(), rtol=0, atol=1e-12 * scale)
    mx = ca.Function("mx", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    sx = ca.Function("sx", [w, P], [f, g])
    for a, b in zip(mx(x, p), sx(x, p)):
        np.testing.assert_allclose(a.full(), b.full(), rtol=0, atol=1e-12)


def test_the_hessian_pattern_sums_what_neighbouring_intervals_share():
    """Two intervals of two variables sharing the middle one (w = [a, b, c]; interval 0 on
    (a, b), interval 1 on (b, c)), each with a dense symmetric Hessian: the upper triangle is
    interval 0's on (a, b), interval 1's on (b, c), and their sum at (b, b)."""
    V = np.array([[0, 1], [1, 2]])
    pattern, upper, summing = derivatives.hessian_pattern(ca.Sparsity.dense(2, 2),
                                                          ca.Sparsity(3, 3), V, 3)
    h0, h1 = np.array([[1.0, 2.0], [2.0, 3.0]]), np.array([[5.0, 7.0], [7.0, 11.0]])
    stacked = np.concatenate([h0.ravel(order="F"), h1.ravel(order="F")])[upper]
    H = ca.DM(pattern, ca.mtimes(summing, ca.DM(stacked))).full()
    np.testing.assert_array_equal(H, [[1, 2, 0], [0, 3 + 5, 7], [0, 0, 11]])


def test_the_jacobian_pattern_orders_the_stacked_nonzeros_by_column():
    """Interval k's rows are k m + its own, its columns V[:, k]; the permutation takes the
    stacked nonzeros [interval 0, interval 1, rest] into the pattern's column-major order."""
    V = np.array([[0, 1], [1, 2]])
    local = ca.Sparsity.triplet(1, 2, [0, 0], [0, 1])  # one row on both variables
    rest = ca.Sparsity.triplet(1, 3, [0], [2])  # a terminal row on c
    pattern, order = derivatives.jacobian_pattern(local, rest, V, 3)
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0])  # interval 0 (a, b), interval 1 (b, c), rest
    J = ca.DM(pattern, ca.DM(values[order])).full()
    np.testing.assert_array_equal(J, [[1, 2, 0], [0, 3, 4], [0, 0, 5]])


@pytest.mark.slow
@pytest.mark.parametrize("name, model", [("nvf", "four_wheel"), ("nvf_hairpin", "bicycle_free")])
def test_the_assembled_solver_reaches_the_symbolic_solvers_point(name, model):
    """IPOPT on the assembled derivatives takes the iterations of IPOPT on nlpsol's own
    symbolic derivatives, to the same point (1e-10), from the default start, N = 40."""
    problem = uo.load_problem(bundled(name))
    tr = Structure.of(problem, model).build()
    options = ipopt_options(problem.solver, "cold", "free" if "free" in model else "constant")
    plain = ca.nlpsol("plain", "ipopt", tr.nlp, options)
    assembled_nlp, functions = derivatives.for_ipopt(tr)
    assembled = ca.nlpsol("assembled", "ipopt", assembled_nlp, {**options, **functions})
    P, x0 = nlp.default_start(problem, tr)
    bounds = dict(lbx=tr.lbw, ubx=tr.ubw, lbg=tr.lbg, ubg=tr.ubg)
    a, b = assembled(x0=x0, p=P, **bounds), plain(x0=x0, p=P, **bounds)
    assert assembled.stats()["success"] and plain.stats()["success"]
    assert assembled.stats()["iter_count"] == plain.stats()["iter_count"]
    np.testing.assert_allclose(np.asarray(a["x"]).ravel(), np.asarray(b["x"]).ravel(),
                               rtol=0, atol=1e-10)


@pytest.mark.slow
def test_a_looser_linear_solve_residual_reaches_the_same_optimum():
    """``solver.ipopt.residual_ratio_max: 1e-6`` (fewer iterative-refinement back-solves per
    step, docs/hairpin.md §5.1) reaches IPOPT and changes how each Newton step is solved, not
    the NLP: the four-wheel hairpin on its fixed N = 40 mesh ends at the default's final time
    to 1e-9 and at its point to 1e-6 in the scaled variables, both converged to
    ``solver.tol``."""
    problem = uo.override(uo.load_problem(bundled("nvf_hairpin")),
                          {"transcription.place": False})
    loose = uo.override(problem, {"solver.ipopt": {"residual_ratio_max": 1e-6}})
    for kind in ("cold", "warm"):
        assert ipopt_options(loose.solver, kind, "free")["ipopt.residual_ratio_max"] == 1e-6
    a, b = (nlp.solve(p, "four_wheel_free") for p in (problem, loose))
    assert a.success and b.success
    assert abs(b.final_time - a.final_time) <= 1e-9 * a.final_time
    np.testing.assert_allclose(b.w, a.w, rtol=0, atol=1e-6)


def _scales(tr, problem) -> dict:
    manoeuvre = tr.ocp.manoeuvre
    return manoeuvre.scales(problem, manoeuvre.reference(problem, tr.model)[1])


# --- the compiled cache ----------------------------------------------------------------------

N_SMALL = 8
"""A mesh small enough to compile in a few seconds."""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An enabled compiled cache in a fresh folder, and fresh builds before and after."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv(compiled.ENV, "1")
    nlp.forget_builds()
    yield tmp_path / "uturn_ocp"
    nlp.forget_builds()


def test_the_cache_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compiled.cache_dir() == tmp_path / "uturn_ocp"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/dir")  # not absolute: ignored (XDG spec)
    assert compiled.cache_dir() == compiled.Path(os.path.expanduser("~")) / ".cache" / \
        "uturn_ocp"
    monkeypatch.delenv(compiled.ENV, raising=False)
    assert not compiled.enabled()
    monkeypatch.setenv(compiled.ENV, "1")
    assert compiled.enabled()


def test_the_library_name_changes_with_the_nlp(cache):
    problem = uo.load_problem()
    names = set()
    for model, n, settings in (("bicycle", 6, {}), ("bicycle", 7, {}), ("four_wheel", 6, {}),
                               ("bicycle", 6, {"manoeuvre.exit": "free"})):
        s = Structure.of(uo.override(problem, settings), model, n)
        names.add(compiled.library_path(s, nlp._transcription(s)[0]))
    assert len(names) == 4 and all(p.parent == cache for p in names)


def test_a_problem_file_cannot_enable_the_compiler():
    """The cache is a setting of the machine (an environment variable), not of the untrusted
    problem file."""
    with pytest.raises(uo.ProblemError):
        uo.override(uo.load_problem(), {"solver.compiled": True})


@pytest.mark.slow
def test_the_compiled_solver_reaches_the_same_point(cache):
    """First use compiles (and solves in memory), the next build loads the library; both
    solves, and one without the cache, land on the same point (the compiled code does the
    same floating-point operations)."""
    problem = uo.load_problem()
    first = nlp.solve(problem, "bicycle", N_SMALL)
    libraries = list(cache.glob("*.so"))
    assert len(libraries) == 1 and first.success
    nlp.forget_builds()
    loaded = nlp.built(problem, "bicycle", N_SMALL)
    assert loaded.library == str(libraries[0])
    again = nlp.solve(problem, "bicycle", N_SMALL)
    warm = nlp.solve(uo.override(problem, {"vehicle.mass": 405.0}), "bicycle", N_SMALL,
                     warm=again.warm)
    os.environ.pop(compiled.ENV)
    nlp.forget_builds()
    reference = nlp.solve(problem, "bicycle", N_SMALL)
    assert nlp.built(problem, "bicycle", N_SMALL).library is None
    warm_reference = nlp.solve(uo.override(problem, {"vehicle.mass": 405.0}), "bicycle",
                               N_SMALL, warm=reference.warm)
    for a, b in ((again, reference), (first, reference), (warm, warm_reference)):
        assert a.success and a.iterations == b.iterations
        np.testing.assert_allclose(a.w, b.w, rtol=1e-12, atol=1e-12)
        assert a.final_time == pytest.approx(b.final_time, rel=1e-12)


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_without_a_compiler_the_in_memory_build_is_used(cache, monkeypatch):
    monkeypatch.setattr(compiled, "COMPILER", "no-such-c-compiler-here")
    with pytest.warns(compiled.CompiledCacheWarning, match="no C compiler"):
        solution = nlp.solve(uo.load_problem(), "bicycle", N_SMALL)
    assert solution.success and nlp.built(uo.load_problem(), "bicycle", N_SMALL).library is None
    assert not list(cache.glob("*.so"))


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_a_failing_compiler_falls_back(cache, monkeypatch):
    monkeypatch.setattr(compiled, "COMPILER", "false")  # runs, exits 1
    with pytest.warns(compiled.CompiledCacheWarning, match="failed"):
        solution = nlp.solve(uo.load_problem(), "bicycle", N_SMALL)
    assert solution.success and not list(cache.glob("*.so"))
    assert not list(cache.glob(".build-*")) and not list(cache.glob("*.lock"))


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_too_little_memory_for_gcc_falls_back(cache, monkeypatch):
    monkeypatch.setattr(compiled, "GCC_MEMORY_PER_BYTE", 1e9)
    with pytest.warns(compiled.CompiledCacheWarning, match="GB"):
        solution = nlp.solve(uo.load_problem(), "bicycle", N_SMALL)
    assert solution.success and not list(cache.glob("*.so"))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*no C compiler")
def test_a_broken_library_is_removed_and_the_solve_goes_on(cache, monkeypatch):
    monkeypatch.setattr(compiled, "COMPILER", "no-such-c-compiler-here")  # (part of the name)
    problem = uo.load_problem()
    s = Structure.of(problem, "bicycle", N_SMALL)
    path = compiled.library_path(s, nlp._transcription(s)[0])
    path.parent.mkdir(parents=True)
    path.write_bytes(b"not a shared library")
    with pytest.warns(compiled.CompiledCacheWarning, match="cannot load"):
        solution = nlp.solve(problem, "bicycle", N_SMALL)
    assert solution.success and not path.exists()


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_a_compilation_in_progress_is_not_started_twice(cache, monkeypatch):
    problem = uo.load_problem()
    s = Structure.of(problem, "bicycle", N_SMALL)
    path = compiled.library_path(s, nlp._transcription(s)[0])
    path.parent.mkdir(parents=True)
    path.with_suffix(".lock").touch()
    with pytest.warns(compiled.CompiledCacheWarning, match="another process"):
        assert nlp.solve(problem, "bicycle", N_SMALL).success
    assert not path.exists() and path.with_suffix(".lock").exists()


def test_precompile_reports_a_missing_compiler(cache, monkeypatch, capsys):
    monkeypatch.setattr(compiled, "COMPILER", "no-such-c-compiler-here")
    with pytest.warns(compiled.CompiledCacheWarning):
        code = precompile.main(["--model", "bicycle", "--intervals", str(N_SMALL)])
    assert code == 1 and "no C compiler" in capsys.readouterr().out


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_a_large_mesh_is_not_compiled_on_first_use(cache, monkeypatch):
    monkeypatch.setattr(compiled, "AUTO_POINTS", 4 * N_SMALL - 1)
    with pytest.warns(compiled.CompiledCacheWarning, match="precompile"):
        assert nlp.solve(uo.load_problem(), "bicycle", N_SMALL).success
    assert not list(cache.glob("*.so"))


@pytest.mark.slow  # a solve each (~1 s): CI, not the fast tier
def test_a_large_source_is_not_compiled_on_first_use(cache, monkeypatch):
    monkeypatch.setattr(compiled, "AUTO_SOURCE_BYTES", 1000)
    with pytest.warns(compiled.CompiledCacheWarning, match="MB of C"):
        assert nlp.solve(uo.load_problem(), "bicycle", N_SMALL).success
    assert not list(cache.glob("*.so"))


@pytest.mark.skipif(os.name != "posix", reason="the limit is set through a POSIX shell")
def test_the_compiler_runs_under_a_memory_limit():
    import subprocess
    limited = compiled._memory_limited(["sh", "-c", "ulimit -v"], 2 ** 31)
    out = subprocess.run(limited, capture_output=True, text=True, check=True).stdout
    assert int(out) == 2 ** 31 // 1024


def test_a_remembered_reference_is_the_one_of_its_own_problem(monkeypatch):
    """``nlp.reference`` gives each problem the manoeuvre reference computed for that problem
    (its steady circle and speed profile), so a sweep's designs never share one, and the
    same problem asks for it once; the remembered ones are dropped oldest first (here at 2,
    so that a few designs overflow it)."""
    monkeypatch.setattr(nlp, "MAX_REFERENCES", 2)
    monkeypatch.setattr(nlp, "_REFERENCES", {})
    hairpin = uo.load_problem(bundled("nvf_hairpin"))
    tr = nlp.transcription(hairpin, "four_wheel_free", 10)
    first = nlp.reference(hairpin, tr)
    assert nlp.reference(hairpin, tr) is first
    for k in range(nlp.MAX_REFERENCES + 2):  # designs made and dropped, as a sweep does
        heavier = uo.override(hairpin, {"vehicle.mass": hairpin.vehicle.mass + 10.0 * (k + 1)})
        steady, guess = nlp.reference(heavier, nlp.transcription(heavier, "four_wheel_free", 10))
        fresh_steady, fresh_guess = tr.ocp.manoeuvre.reference(heavier, tr.model)
        assert steady.Fz == fresh_steady.Fz and steady.ay == fresh_steady.ay
        assert steady.Fz != first[0].Fz  # its own design's loads, not the first one's
        s = np.linspace(0.0, guess.road.length, 7)
        assert guess.T == fresh_guess.T and np.array_equal(guess.V(s), fresh_guess.V(s))
    assert len(nlp._REFERENCES) == nlp.MAX_REFERENCES
    again = nlp.reference(hairpin, tr)
    assert again is not first and again[0] == first[0]  # dropped, computed again
