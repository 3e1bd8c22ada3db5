"""plots: every figure holds the data of the results it is given, one line per model (or per
tyre and model) in that model's style, with the legend naming it; write_all writes those
figures, all or none, from real (coarse) solves for one or both models."""
import dataclasses
import math

import numpy as np
import pytest
from matplotlib.colors import to_rgba

import uturn_ocp as uo
from uturn_ocp.models import WHEELS
from uturn_ocp.report import plots

FILES = ("trajectory.png", "steering.png", "course_angle.png", "wheel_loads.png",
         "grip_utilisation.png")


@pytest.fixture(scope="module")
def results():
    res = uo.solve_models(uo.override(uo.load_problem(), {"transcription.intervals": 20}))
    assert all(r.success and r.trajectory for r in res.values()), res
    return res


def curves(ax):
    """The lines of ``ax`` that draw a curve (more than one point: not a marker, not the
    legend's empty handle)."""
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 1]


def legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def check_model_line(line, name, result, x, y):
    """``line`` draws (x, y) of model ``name`` in its colour, solid if it converged."""
    np.testing.assert_array_equal(line.get_xdata(), x)
    np.testing.assert_allclose(line.get_ydata(), y, rtol=1e-12, atol=1e-12)
    assert to_rgba(line.get_color()) == to_rgba(plots.model_colour(name))
    assert line.get_linestyle() == ("-" if result.success else "--")
    assert line.get_label().startswith(name)
    assert f"R_eff = {result.effective_radius:.3f} m" in line.get_label()


def check_trajectory(fig, results):
    ax = fig.axes[0]
    lines = curves(ax)
    assert len(lines) == len(results)
    for line, (name, r) in zip(lines, results.items()):
        check_model_line(line, name, r, r.trajectory["x"], r.trajectory["y"])
    # the start (one point for all) and each model's end are marked
    markers = [line for line in ax.get_lines() if len(line.get_xdata()) == 1]
    ends = [(line.get_xdata()[0], line.get_ydata()[0]) for line in markers
            if line.get_marker() == "x"]
    assert ends == [(r.trajectory["x"][-1], r.trajectory["y"][-1]) for r in results.values()]
    texts = legend_texts(ax)
    assert texts == [line.get_label() for line in lines] + ["start", "end"]
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"


def check_steering(fig, results):
    top, bottom = fig.axes
    for ax, values in ((top, lambda r: np.degrees(r.trajectory["delta"])),
                       (bottom, lambda r: r.trajectory["delta_rate"])):
        lines = curves(ax)
        assert len(lines) == len(results)
        for line, (name, r) in zip(lines, results.items()):
            check_model_line(line, name, r, r.trajectory["t"], values(r))
    assert legend_texts(top) == [line.get_label() for line in curves(top)]
    assert "[deg]" in top.get_ylabel() and "[rad/s]" in bottom.get_ylabel()


def check_course_angle(fig, results):
    ax = fig.axes[0]
    lines = curves(ax)
    assert len(lines) == len(results) + 1  # and the target heading
    for line, (name, r) in zip(lines, results.items()):
        check_model_line(line, name, r, r.trajectory["t"], np.degrees(r.course_angle))
    target = lines[-1]
    heading = math.degrees(next(iter(results.values())).heading_change)
    np.testing.assert_allclose(target.get_ydata(), heading)
    assert target.get_linestyle() == "--" and f"{heading:.1f} deg" in target.get_label()


def check_wheel_panels(fig, results, per_wheel, reference):
    """One panel per model titled by it; one line per tyre of ``per_wheel(r)[w]`` in the
    tyre's style; the dotted reference at ``reference``; one legend, on the top panel."""
    assert len(fig.axes) == len(results)
    for ax, (name, r) in zip(fig.axes, results.items()):
        assert ax.get_title().startswith(name)
        lines = curves(ax)
        assert len(lines) == len(WHEELS) + 1
        values = per_wheel(r)
        for line, w in zip(lines, WHEELS):
            np.testing.assert_array_equal(line.get_xdata(), r.trajectory["t"])
            np.testing.assert_allclose(line.get_ydata(), values[w], rtol=1e-12)
            assert line.get_label().startswith(w)
        # right tyres are dashed so that one equal to its left tyre still shows
        assert [line.get_linestyle() for line in lines[:4]] == ["-", "--", "-", "--"]
        assert len({to_rgba(line.get_color()) for line in lines[:4]}) == 4
        np.testing.assert_allclose(lines[-1].get_ydata(), reference)
        assert lines[-1].get_linestyle() == ":"
    assert fig.axes[0].get_legend() is not None
    assert all(ax.get_legend() is None for ax in fig.axes[1:])


CHECKS = {
    "trajectory.png": check_trajectory,
    "steering.png": check_steering,
    "course_angle.png": check_course_angle,
    "wheel_loads.png": lambda fig, res: check_wheel_panels(
        fig, res, lambda r: {w: r.trajectory[f"Fz_{w}"] for w in WHEELS}, 0.0),
    "grip_utilisation.png": lambda fig, res: check_wheel_panels(
        fig, res, lambda r: r.grip_utilisation(), 1.0),
}


def test_every_figure_is_checked():
    assert tuple(plots.FIGURES) == FILES == tuple(CHECKS)


@pytest.mark.parametrize("models", [("bicycle", "four_wheel"), ("bicycle",), ("four_wheel",)],
                         ids="+".join)
@pytest.mark.parametrize("filename", FILES)
def test_figure_draws_each_model_s_data(results, filename, models):
    chosen = {m: results[m] for m in models}
    fig = plots.FIGURES[filename](chosen)
    assert fig.get_suptitle()
    CHECKS[filename](fig, chosen)


@pytest.mark.slow
def test_a_non_converged_model_is_drawn_dashed_with_its_status(results):
    rough = dataclasses.replace(results["four_wheel"], success=False,
                                status="Maximum_Iterations_Exceeded")
    mixed = {"bicycle": results["bicycle"], "four_wheel": rough}
    for filename, figure in plots.FIGURES.items():
        CHECKS[filename](figure(mixed), mixed)
    line = curves(plots.trajectory_figure(mixed).axes[0])[1]
    assert line.get_linestyle() == "--" and "Maximum_Iterations_Exceeded" in line.get_label()


def describe(fig) -> bytes:
    """What a figure draws, in a few bytes: its title and each panel's curves."""
    panels = [f"{ax.get_title()}:{len(curves(ax))}" for ax in fig.axes]
    return f"{fig.get_suptitle()}|{';'.join(panels)}".encode()


@pytest.fixture
def fast_png(monkeypatch):
    """``plots.png`` without rendering (``describe``): what write_all writes, and where, is
    checked against the figures; the rendering is test_write_all_renders_each_figure's."""
    monkeypatch.setattr(plots, "png", lambda fig, dpi=plots.DPI: describe(fig))


def check_written(paths, out, results):
    """write_all wrote the five files, each holding its own figure of ``results``."""
    assert paths == [out / name for name in FILES]
    for path in paths:
        assert path.read_bytes() == describe(plots.FIGURES[path.name](results)), path.name


def test_write_all_writes_each_figure_of_both_models(results, tmp_path, fast_png):
    check_written(plots.write_all(results, tmp_path), tmp_path, results)


def test_write_all_creates_the_output_directory(results, tmp_path, fast_png):
    out = tmp_path / "a" / "b"
    one = {"four_wheel": results["four_wheel"]}
    check_written(plots.write_all(one, out), out, one)


def test_a_model_without_trajectory_is_left_out(results, tmp_path, fast_png):
    """A solve that failed before sampling (empty trajectory, NaN metrics) is not drawn; with
    nothing to draw nothing is written."""
    failed = dataclasses.replace(results["bicycle"], success=False, status="casadi_error",
                                 effective_radius=math.nan, trajectory={})
    mixed = {"bicycle": failed, "four_wheel": results["four_wheel"]}
    for filename, figure in plots.FIGURES.items():
        CHECKS[filename](figure(mixed), {"four_wheel": results["four_wheel"]})
    check_written(plots.write_all(mixed, tmp_path), tmp_path, mixed)
    assert plots.write_all({"bicycle": failed}, tmp_path / "none") == []
    assert not (tmp_path / "none").exists()


@pytest.mark.slow
def test_write_all_renders_each_figure(results, tmp_path):
    """The files are PNG images of their figures: decoded, each has the figure's size in
    pixels (inches x DPI) and is not blank."""
    from matplotlib.image import imread
    paths = plots.write_all(results, tmp_path)
    assert paths == [tmp_path / name for name in FILES]
    for path in paths:
        width, height = plots.FIGURES[path.name](results).get_size_inches() * plots.DPI
        image = imread(path)
        assert image.shape[:2] == (round(height), round(width)), path.name
        assert image[..., :3].std() > 0.01, path.name  # lines on a background


def test_target_heading_is_reached_by_the_terminal_course_angle(results):
    heading = uo.load_problem().manoeuvre.heading_change
    assert plots.target_heading(results) == heading
    for result in results.values():
        assert result.course_angle[-1] == pytest.approx(heading, abs=1e-6)
