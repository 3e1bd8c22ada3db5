"""A road from a file (manoeuvre ``road_file``, models/centre_line.py): the centre line and widths
of a CSV, smoothed, as arcs; checked against the car; solved like any free-speed manoeuvre."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

import uturn_ocp as uo
from uturn_ocp.models import centre_line

from helpers import bundled, road as road_of, run_cli

HAIRPIN = bundled("nvf_hairpin")


def write_csv(path, x, y, right, left, header=True):
    rows = ["# x_m,y_m,w_tr_right_m,w_tr_left_m"] if header else []
    rows += [",".join(repr(float(v)) for v in row) for row in np.broadcast(x, y, right, left)]
    path.write_text("\n".join(rows) + "\n")
    return path


def problem_file(folder, csv_name, **manoeuvre):
    """The bundled hairpin's car on the road of ``csv_name`` (a file in ``folder``)."""
    data = yaml.safe_load(HAIRPIN.read_text())
    data["name"] = "from_file"
    data["manoeuvre"] = {"type": "road_file", "file": csv_name,
                         "entry_speed": data["manoeuvre"]["entry_speed"], **manoeuvre}
    path = folder / "problem.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def designed(pieces, step=0.5):
    """Points every ``step`` [m] and at every piece's ends of a line of (length, curvature)
    pieces from the origin along x: (s, x, y)."""
    ends = np.r_[0.0, np.cumsum([length for length, _ in pieces])]
    line = centre_line.CentreLine(ends, np.array([k for _, k in pieces]), 0.0, 0.0, 0.0,
                                  np.ones(ends.size), np.ones(ends.size))
    s = np.unique(np.concatenate([np.linspace(a, b, int(math.ceil((b - a) / step)) + 1)
                                  for a, b in zip(ends[:-1], ends[1:])]))
    return (s, *line.xy(s, 0 * s))


def hairpin_csv(folder):
    """The bundled hairpin's own centre line as a road file, the road's half width each side."""
    problem = uo.load_problem(HAIRPIN)
    road = road_of(problem)
    s = np.unique(np.r_[np.arange(0.0, road.arc_start, 0.5),
                        np.linspace(road.arc_start, road.arc_end, 41),
                        np.arange(road.arc_end, road.length, 0.5), road.length])
    x, y = road.xy(s, 0 * s)
    half = problem.road.width / 2
    write_csv(folder / "hairpin.csv", x, y, half, half)
    return problem, road


def test_the_hairpins_centre_line_gives_the_hairpins_road(tmp_path):
    problem, road = hairpin_csv(tmp_path)
    line = road_of(uo.load_problem(problem_file(tmp_path, "hairpin.csv", smoothing=0)))
    assert len(line.pieces) == 3
    assert line.length == pytest.approx(road.length, rel=1e-12)
    assert line.breaks == pytest.approx(road.breaks, rel=1e-12)
    s = np.linspace(0.0, road.length, 301)
    assert np.allclose(line.curvature(s), road.curvature(s), rtol=0, atol=1e-12)
    for n in (0.0, 1.05, -1.05):  # the centre line and the CG's limits
        gap = np.hypot(*(np.subtract(a, b) for a, b in zip(line.xy(s, n + 0 * s),
                                                              road.xy(s, n + 0 * s))))
        assert gap.max() < 1e-9
    for quantity in ("curvature", "left", "right"):
        assert np.allclose(line.data(quantity, s), road.data(quantity, s), rtol=0, atol=1e-12)


def test_a_rounded_designed_line_keeps_its_arcs(tmp_path):
    """Points rounded to 1 um: still one piece per straight and arc, each curvature and length
    within what the rounding allows."""
    pieces = [(8.0, 0.0), (7.0 * math.pi / 3, 1 / 7.0), (5.0, 0.0), (9.0 * math.pi / 2, -1 / 9.0),
              (6.0, 0.0)]
    s, x, y = designed(pieces)
    points = np.column_stack([np.round(x, 6), np.round(y, 6), np.full(s.size, 2.0),
                              np.full(s.size, 2.0)])
    line = centre_line.arcs(points)
    assert len(line.pieces) == len(pieces)
    for (length, k), (got_length, got_k) in zip(pieces, line.pieces):
        assert got_k == pytest.approx(k, abs=1e-5)
        assert got_length == pytest.approx(length, abs=1e-4)


def test_smoothing_recovers_a_noisy_lines_curvature():
    """A 10 m-radius quarter circle between straights, measured every 0.5 m with 2 cm noise:
    joined as given its curvature is noise (above 0.3 1/m); smoothed (the default 4 m) it is
    within 0.04 1/m of 0.1 on the arc and of 0 on the straights, 3 m from the joints (over
    ten noise draws the worst were 0.030 and 0.035 1/m)."""
    R = 10.0
    pieces = [(15.0, 0.0), (R * math.pi / 2, 1 / R), (15.0, 0.0)]
    s, x, y = designed(pieces)
    rng = np.random.default_rng(7)
    noisy = np.column_stack([x + rng.normal(0, 0.02, s.size), y + rng.normal(0, 0.02, s.size),
                             np.full(s.size, 2.0), np.full(s.size, 2.0)])
    raw = centre_line.arcs(noisy)
    assert np.max(np.abs(raw.kappa)) > 0.3
    line = centre_line.arcs(centre_line.smoothed(noisy, 4.0, 0.25))
    grid = np.linspace(0.0, line.length, 2000)
    k = line.curvature(grid)
    joints = np.cumsum([length for length, _ in pieces])[:2]
    on_arc = (grid > joints[0] + 3) & (grid < joints[1] - 3)
    straight = (grid < joints[0] - 3) | (grid > joints[1] + 3)
    assert np.max(np.abs(k[on_arc] - 1 / R)) < 0.04
    assert np.max(np.abs(k[straight])) < 0.04
    assert line.length == pytest.approx(s[-1], rel=2e-3)


def test_a_relative_road_file_is_found_from_any_working_directory(tmp_path, monkeypatch):
    hairpin_csv(tmp_path)
    path = problem_file(tmp_path, "hairpin.csv", smoothing=0)
    monkeypatch.chdir(tmp_path.parent)
    assert road_of(uo.load_problem(path)).length > 50


def _write(folder, rows, header="# x_m,y_m,w_tr_right_m,w_tr_left_m"):
    (folder / "road.csv").write_text("\n".join([header] + rows) + "\n")


STRAIGHT = [f"{x:g},0,2,2" for x in range(0, 20, 2)]

BAD = {
    "a NaN": (STRAIGHT[:3] + ["6,nan,2,2"] + STRAIGHT[4:], "line 5: y_m must be a finite number"),
    "a word": (STRAIGHT[:3] + ["6,0,wide,2"] + STRAIGHT[4:],
               "w_tr_right_m must be a finite number"),
    "too few points": (STRAIGHT[:3], "at least 4 points"),
    "a missing value": (STRAIGHT[:3] + ["6,0,2"] + STRAIGHT[4:], "must have 4 comma-separated"),
    "a repeated point": (STRAIGHT[:3] + [STRAIGHT[2]] + STRAIGHT[3:], "at least 0.001 m apart"),
    "a negative width": (STRAIGHT[:3] + ["6,0,-1,2"] + STRAIGHT[4:], "w_tr_right_m must be > 0"),
    "a width below the car": ([f"{x:g},0,0.5,2" for x in range(0, 20, 2)],
                              "leaves no room for the car"),
    "a line that crosses itself": (["0,0,1,1", "10,0,1,1", "10,10,1,1", "5,-5,1,1", "0,-10,1,1"],
                                   "crosses itself"),
    "an inner edge that folds": ([f"{2 * math.sin(a):.6f},{2 - 2 * math.cos(a):.6f},3,3"
                                  for a in np.linspace(0, 2.5, 12)], "the inner edge folds"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_road_file_is_one_line_and_exit_2(case, tmp_path, capsys):
    rows, expected = BAD[case]
    _write(tmp_path, rows)
    code, out, err = run_cli(["solve", problem_file(tmp_path, "road.csv", smoothing=0)],
                             capsys)
    assert code == 2, (case, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "road.csv" in lines[0] and expected in lines[0], (case, err)


@pytest.mark.parametrize("what", ["missing", "directory", "header"])
def test_a_road_file_that_is_not_one_is_refused(what, tmp_path, capsys):
    if what == "directory":
        (tmp_path / "road.csv").mkdir()
    elif what == "header":
        _write(tmp_path, STRAIGHT, header="x_m,y_m,w_tr_right_m")
    expected = {"missing": "must be a readable road file", "directory": "regular file",
                "header": "the header must name the columns"}[what]
    code, _, err = run_cli(["solve", problem_file(tmp_path, "road.csv")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and expected in err, err


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_the_hairpins_own_centre_line_gives_the_hairpins_time(model, tmp_path):
    """The oracle: the same road through the file gives the same minimum time to 1e-6 (the
    road as arcs through its points, the mesh on its pieces, placed alike), and verifies."""
    hairpin_csv(tmp_path)
    from_file = uo.load_problem(problem_file(tmp_path, "hairpin.csv", smoothing=0))
    reference = uo.solve_models(uo.load_problem(HAIRPIN), [model])[model]
    result = uo.solve_models(from_file, [model])[model]
    assert reference.success and result.success
    assert result.final_time == pytest.approx(reference.final_time, rel=1e-6)
    assert uo.verify(result, from_file).passed


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_the_bundled_segment_solves_and_verifies_by_default(model):
    problem = uo.load_problem(bundled("nvf_segment"))
    result = uo.solve_models(problem, [model])[model]
    assert result.success and result.refinement["converged"]
    check = uo.verify(result, problem)
    assert check.passed, check.reason

