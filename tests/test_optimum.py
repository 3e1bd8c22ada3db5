"""The default strategy lands on the best known optimum, says whether its starts agreed, and
a sweep and a convergence study follow the best branch.

The reference for the seeded family (``studies.designs.family``) is an independent
brute-force search (``scripts/brute_force.py``: 48 starts per design and model, 34 of them
random) whose table is ``tests/data/brute_force_family.csv``; regenerate it with that script
when the NLP changes.
"""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import convergence
from uturn_ocp.solve import strategies
from uturn_ocp.studies.designs import family

from helpers import BUNDLED, ROOT, run

TABLE = ROOT / "tests" / "data" / "brute_force_family.csv"
GAP = 5e-4
"""The default strategy must reach the best known T within 0.05 %."""
FAMILY = family(uo.load_problem(), 20, 9)
"""The designs of the table (the script's defaults)."""


def _table() -> list[dict]:
    with open(TABLE, newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_table_is_the_scripts_family():
    """The reference table holds every design of the script's seeded family, both models,
    with at least 30 starts solved for each."""
    rows = _table()
    assert len(FAMILY) >= 20 and len(rows) == 2 * len(FAMILY)
    by_name = {(r["design"], r["model"]): r for r in rows}
    for name, changes in FAMILY:
        for model in ("bicycle", "four_wheel"):
            row = by_name[name, model]
            assert json.loads(row["overrides"]) == changes
            assert int(row["solved"]) >= 30


@pytest.mark.slow
@pytest.mark.parametrize("name, changes", FAMILY, ids=[name for name, _ in FAMILY])
def test_the_default_strategy_reaches_the_brute_force_best_on_every_design(name, changes):
    """One design a test (so parallel workers share them out). The bicycle only: the
    brute-force table (tests/data/brute_force_family.csv) was computed before the steered
    front track's moment entered the four-wheel model, whose optima it therefore no longer
    describes; it is to be regenerated with scripts/brute_force.py (docs/validation.md §4)."""
    base = uo.load_problem()
    best = {r["model"]: float(r["best_T"]) for r in _table() if r["design"] == name}
    problem = uo.override(base, changes) if changes else base
    results = uo.solve_models(problem, ["bicycle"])
    for model, r in results.items():
        assert r.success, (model, r.status)
        assert r.final_time <= best[model] * (1 + GAP), (model, r.final_time, best[model])


UTURNS = [name for name, path in BUNDLED.items()
          if uo.load_problem(path).manoeuvre.type == "uturn"]
"""The bundled U-turns: a free-speed manoeuvre has its default start only
(``strategies.starts_of``), so its ten-start search would be its default solve again."""


@pytest.mark.slow
@pytest.mark.parametrize("name", UTURNS)
def test_bundled_problems_match_an_independent_ten_start_search(name):
    """The default (three starts) is never beaten by the tool's full list of ten starts."""
    problem = uo.load_problem(BUNDLED[name])
    default = uo.solve_models(problem)
    wide = uo.solve_models(problem, starts=strategies.MAX_STARTS)
    for model in default:
        assert wide[model].starts["count"] == strategies.MAX_STARTS
        assert default[model].final_time <= wide[model].final_time * (1 + GAP), model


@pytest.mark.slow
def test_nvf_is_on_the_countersteer_branch_and_says_its_starts_disagreed():
    """On NVF the circle start finds the gentle exit; the faster countersteer exit comes from
    the exit start for the bicycle and, with the steered front track's moment, from the free
    exit's optimum for the four-wheel car (docs/validation.md §4): the result keeps the faster
    one and reports all three."""
    results = uo.solve_models(uo.load_problem())
    for model, r in results.items():
        info = r.starts
        assert info["count"] == 3
        assert info["best"] == {"bicycle": "exit", "four_wheel": "free_exit"}[model]
        assert info["distinct_optima"] == 2 and info["agreed"] is False
        found = {run["start"]: run["final_time"] for run in info["runs"]}
        assert r.final_time == pytest.approx(min(found.values()), rel=1e-12)
        assert found["default"] > 1.01 * found[info["best"]]
        chi = r.course_angle
        assert np.degrees(chi.max() - np.pi) > 1.0  # the course overshoots the exit heading
        assert r.trajectory["delta"].min() < -0.05   # and a countersteer brings it back


@pytest.mark.slow
def test_the_exit_is_bang_bang_not_chatter():
    """On the best branch the last 0.3 s of the steer rate is bang-bang: saturated but for
    the switching intervals, at most two sign changes (down, up, and the last interval that
    lands the steer on zero)."""
    for model, r in uo.solve_models(uo.load_problem()).items():
        t, u = r.mesh["t"], r.mesh["delta_rate"]
        exit_ = u[t[:-1] > r.final_time - 0.3]
        limit = uo.load_problem().vehicle.max_steer_rate
        assert np.sum(np.abs(exit_) >= limit * (1 - 1e-6)) >= len(exit_) / 2, exit_
        assert np.sum(np.diff(np.sign(exit_)) != 0) <= 2, exit_


@pytest.mark.slow
def test_a_disagreement_is_printed_and_in_the_json():
    proc = run("solve", "--json")
    assert proc.returncode == 0, proc.stderr
    for model, metrics in json.loads(proc.stdout)["results"].items():
        assert metrics["starts"]["agreed"] is False
        assert f"{model}: the start points reached 2 distinct optima" in proc.stderr


@pytest.mark.slow
def test_a_chained_convergence_study_follows_the_best_branch():
    """Every chained level is no slower than the default strategy alone at that N (the
    chain can only add a better candidate), and the levels converge with a positive order."""
    problem = uo.load_problem()
    chained = convergence.study(problem, "bicycle", (20, 40, 80))
    cold = convergence.study(problem, "bicycle", (20, 40, 80), chained=False)
    for a, b in zip(chained.levels, cold.levels):
        assert a.final_time <= b.final_time * (1 + 1e-5)
    assert all(p > 0 for p in chained.orders["final_time"]), chained.orders
