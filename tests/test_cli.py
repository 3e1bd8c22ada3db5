"""The command line end to end, through a subprocess, as a user runs it (the bad-input cases
of the fast tier in this process, ``cli_here``)."""
import csv
import json

import pytest

import uturn_ocp as uo
from uturn_ocp.analysis.results import METRICS
from uturn_ocp.models import TyreModel, build

from helpers import bundled, run

FAST = ["-N", "20"]


@pytest.mark.slow
def test_table_shows_both_models_and_the_ratio():
    proc = run("solve", *FAST)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "problem: nvf" in out
    assert "bicycle" in out and "four_wheel" in out
    for label in ("effective radius R_eff [m]", "CG path width 2 R_eff [m]", "final time [s]",
                  "steady-state radius [m]", "peak lateral accel. [g]", "iterations",
                  "solve time [s]"):
        assert label in out
    ratio = float(out.split("radius ratio:")[1].split()[0])
    assert ratio > 1.0


@pytest.mark.slow
def test_json_is_one_object_with_the_promised_keys():
    proc = run("solve", *FAST, "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)  # exactly one JSON document, nothing else on stdout
    assert data["problem"] == "nvf"
    assert set(data["results"]) == {"bicycle", "four_wheel"}
    for metrics in data["results"].values():
        assert set(METRICS) <= set(metrics)
        assert metrics["success"] is True
    bike, four = (data["results"][m]["effective_radius"] for m in ("bicycle", "four_wheel"))
    assert data["radius_ratio"] == pytest.approx(four / bike)


@pytest.mark.slow
def test_out_and_plot_write_json_csv_and_figures(tmp_path):
    proc = run("solve", *FAST, "--out", str(tmp_path / "run"), "--plot", "--json")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "run"
    assert json.loads((out / "result.json").read_text()) == json.loads(proc.stdout)
    for model in ("bicycle", "four_wheel"):
        with open(out / f"trajectory_{model}.csv") as fh:
            rows = list(csv.reader(fh))
        problem = uo.load_problem()
        m = build(model, TyreModel.of(problem.tyre))
        assert tuple(rows[0]) == ("t",) + m.x.names + m.u.names + m.z.names + m.y.names
        assert rows[0][:11] == ["t", "x", "y", "psi", "beta", "r", "delta", "delta_rate", "ay",
                                "alpha_f", "alpha_r"]
        degree = problem.transcription.degree
        assert len(rows) == 1 + 20 * degree + 1  # t = 0 and every Radau point
        data = {k: [float(r[i]) for r in rows[1:]] for i, k in enumerate(rows[0])}
        assert data["t"][0] == 0 and all(b > a for a, b in zip(data["t"], data["t"][1:]))
    for name in ("trajectory", "steering", "course_angle", "wheel_loads", "grip_utilisation"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_one_model_and_overrides(tmp_path):
    proc = run("solve", bundled("nvf_high_cg"), *FAST, "--model",
               "four_wheel", "--set", "vehicle.mass=380", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert list(data["results"]) == ["four_wheel"] and data["radius_ratio"] is None


@pytest.mark.slow
def test_solver_failure_exits_1_with_the_ipopt_status():
    proc = run("solve", *FAST, "--set", "solver.max_iter=2")
    assert proc.returncode == 1
    assert "Maximum_Iterations_Exceeded" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert "Maximum_Iterations_Exceeded" in proc.stdout  # the table still shows what was found


def test_plot_without_out_is_bad_input(cli_here):
    proc = cli_here("solve", "--plot")
    assert proc.returncode == 2 and "--out" in proc.stderr


@pytest.mark.slow
def test_models_side_by_side_give_the_results_one_after_the_other_does():
    """``--jobs 2`` solves the two models in forked processes: every number but the times is
    the one of ``--jobs 1``."""
    one, two = (run("solve", *FAST, "--json", "--jobs", jobs) for jobs in ("1", "2"))
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    timing = {"solve_time", "build_time", "total_solve_time", "wall_time"}

    def numbers(x, path=""):
        if isinstance(x, dict):
            for k, v in x.items():
                if k not in timing:
                    yield from numbers(v, f"{path}.{k}")
        elif isinstance(x, list):
            for i, v in enumerate(x):
                yield from numbers(v, f"{path}[{i}]")
        else:
            yield path, x

    a, b = dict(numbers(json.loads(one.stdout))), dict(numbers(json.loads(two.stdout)))
    assert a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k] and a[k] == a[k]] == []  # nan != nan aside


def test_bad_jobs_is_one_line_exit_2(cli_here):
    proc = cli_here("solve", "--jobs", "0")
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "--jobs" in proc.stderr, proc.stderr
