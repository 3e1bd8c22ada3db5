"""Local-minima guard: several starts, the best kept, the spread reported."""
import json

import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import result_of
from uturn_ocp.solve import nlp, strategies
from helpers import run

NVF = uo.load_problem()


@pytest.fixture(scope="module")
def bicycle_starts():
    return result_of(strategies.solve_starts(NVF, "bicycle", 3))


@pytest.mark.slow
def test_best_of_starts_is_no_worse_than_the_single_start(bicycle_starts):
    single = uo.solve_robust(NVF, "bicycle")
    tr = nlp.transcription(NVF, "bicycle")
    best = bicycle_starts
    J_single = tr.objective(single.warm["w"], single.warm["P"])
    J_best = tr.objective(best.warm["w"], best.warm["P"])
    assert best.success and J_best <= J_single + 1e-9
    info = best.starts
    assert info["count"] == 3 and len(info["runs"]) == 3
    objectives = [run["objective"] for run in info["runs"] if run["success"]]
    assert J_best == pytest.approx(min(objectives), abs=1e-9)
    lo, hi = info["final_time"]
    assert lo <= best.final_time <= hi
    assert info["effective_radius"][0] <= best.effective_radius <= info["effective_radius"][1]
    assert 1 <= info["distinct_optima"] <= info["successes"]
    # every optimum found is a real turn: feasible and at least the steady-state half circle
    assert lo >= 3.14159 * best.steady_state_radius / 10.0 * 0.99


@pytest.mark.slow
def test_the_spread_is_in_the_json_and_the_table():
    proc = run("solve", "--model", "bicycle", "-N", "30", "--starts", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)["results"]["bicycle"]["starts"]
    assert info["count"] == 2 and set(info) >= {"final_time", "effective_radius",
                                                "distinct_optima", "best", "runs"}
    proc = run("solve", "--model", "bicycle", "-N", "30", "--starts", "2")
    assert proc.returncode == 0 and "distinct optima" in proc.stdout


def test_distinct_counts_clusters():
    assert strategies.distinct([2.4022, 2.40220001, 2.3631]) == 2
    assert strategies.distinct([1.0]) == 1 and strategies.distinct([]) == 0


@pytest.mark.parametrize("k", ["0", "-1", str(strategies.MAX_STARTS + 1), "two"])
def test_bad_starts_is_one_line_exit_2(k, cli_here):
    proc = cli_here("solve", "--starts", k)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_library_rejects_bad_starts():
    with pytest.raises(ValueError, match="starts"):
        strategies.solve_starts(NVF, "bicycle", 0)
