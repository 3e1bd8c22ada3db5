"""Messages and files that say what is true (issue 24): tables print "—" for a value that does
not exist and "0.0" for one that rounds to zero, the convergence table says why a triple of
levels has no order, a failed verification gives the excess and the allowance in the limit's
unit, and a run's output directory holds one run with the umask's modes."""
from __future__ import annotations

import json
import math
import os
import stat

import pytest

from uturn_ocp.analysis import convergence, verify
from uturn_ocp.analysis.convergence import Level, Study
from uturn_ocp.models import build
from uturn_ocp.models.tyres import TyreModel
from uturn_ocp import load_problem, output
from uturn_ocp.report import convergence_table
from uturn_ocp.report.tables import NO_VALUE, number


@pytest.mark.parametrize("value, spec, text", [
    (math.nan, ".2f", NO_VALUE), (None, ".4f", NO_VALUE), (-0.0, ".1f", "0.0"),
    (-0.04, ".1f", "0.0"), (-0.06, ".1f", "-0.1"), (-1e-30, ".2e", "-1.00e-30"),
    (-1e-9, ".3f", "0.000"), (2.5, ".4f", "2.5000"),
])
def test_a_table_number(value, spec, text):
    assert number(value, spec) == text


def _study(T, R):
    levels = [Level(N, True, "Solve_Succeeded", t, r, 10, 0.1, 0.1, 1e-6)
              for N, t, r in zip((20, 40, 80, 160), T, R)]
    out = Study("p", "four_wheel", levels)
    for q, values in (("final_time", T), ("effective_radius", R)):
        out.orders[q] = [convergence.observed_order(*values[i:i + 3]) for i in range(2)]
        out.no_order[q] = [convergence.why_no_order(*values[i:i + 3]) for i in range(2)]
        out.extrapolated[q] = convergence.richardson(values[-2], values[-1], out.orders[q][-1])
    return out


def test_the_convergence_table_says_why_there_is_no_order():
    # T converges at order 2; R_eff's differences change sign, then grow
    study = _study([2.4, 2.1, 2.025, 2.00625], [7.0, 7.1, 7.05, 7.2])
    text = convergence_table([study])
    assert "nan" not in text
    line = next(l for l in text.splitlines() if l.strip().startswith("R_eff:"))
    assert f"observed orders {NO_VALUE}, {NO_VALUE}" in line and "no usable order" in line
    assert "no order at N = 20, 40, 80: the differences change sign" in text
    assert "branch change" in text
    assert "no order at N = 40, 80, 160: the differences change sign" in text
    t_line = next(l for l in text.splitlines() if l.strip().startswith("T:"))
    assert "observed orders 2.00, 2.00" in t_line and "no order" not in t_line
    assert convergence.why_no_order(1.0, 1.1, 1.3).startswith("the differences grow")
    assert convergence.why_no_order(1.0, math.nan, 1.3) == "a level did not solve"


def test_a_failed_limit_check_gives_the_excess_and_the_allowance_in_units():
    model = build("four_wheel", TyreModel.of(load_problem().tyre))
    units = verify.limit_units(model)
    assert units["slip"] == "rad" and units["wheel_load"] == "N"
    text = verify.excess_message("slip", 0.000184, 0.14, units["slip"], 1e-3, "t = 1.200 s",
                                 "rear axle")
    assert text == ("slip limit exceeded by 0.000184 rad at t = 1.200 s, rear axle "
                    "(allowed 0.00014 rad = 0.001 x 0.14 rad)")
    assert ">" not in text
    assert "exceeded by 0.0184 at" in verify.excess_message("ellipse", 0.0184, 1.0, "-", 1e-3, "s")


def test_a_run_replaces_the_previous_runs_files_and_nothing_else(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    output.write_run(tmp_path, {tmp_path / "result.json": b"{}", tmp_path / "old.png": b"x"},
                     "solve")
    output.write_run(tmp_path, {tmp_path / "result.json": b"{}"}, "solve")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json", "notes.txt",
                                                            "result.json"]
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["files"] == ["result.json"]
    # a manifest cannot name a file outside the directory
    (tmp_path / "manifest.json").write_text(json.dumps({"files": ["../victim", "notes.txt/.."]}))
    (tmp_path.parent / "victim").write_text("safe")
    output.write_run(tmp_path, {tmp_path / "result.json": b"{}"}, "solve")
    assert (tmp_path.parent / "victim").exists()


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_get_the_umasks_modes(tmp_path, mask, mode):
    old = os.umask(mask)
    try:
        output.write_run(tmp_path, {tmp_path / "result.json": b"{}"}, "solve")
        output.write_json(tmp_path / "sweep.json", {})
    finally:
        os.umask(old)
    for name in ("result.json", "manifest.json", "sweep.json"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, name
