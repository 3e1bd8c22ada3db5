"""plots: every figure holds the data of the results it is given, one line per model (or per
tyre and model) in that model's colour and its place's line style, with the figure's legend
naming it; write_all writes those figures, all or none, from real (coarse) solves for one or
both models. What the redesigned figures added (time marks, car outlines, the outer wheel's
radius, the steer limits' levels, legends outside the data, coinciding tyres visible) is
tests/test_figures.py's."""
import dataclasses
import math

import numpy as np
import pytest
from matplotlib.colors import to_rgba

import uturn_ocp as uo
from uturn_ocp.analysis.results import result_of
from uturn_ocp.models import WHEELS, registry
from uturn_ocp.report import plots

FILES = ("trajectory.png", "steering.png", "course_angle.png", "wheel_loads.png",
         "grip_utilisation.png")


@pytest.fixture(scope="module")
def results(nvf_uturn):
    res = {model: result_of(solution) for model, solution in nvf_uturn.items()}
    assert all(r.trajectory for r in res.values()), res
    return res


def curves(ax):
    """The lines of ``ax`` that draw a curve (more than one point: not a marker, not a
    legend's empty handle)."""
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 1]


def model_lines(ax):
    """The lines of ``ax`` labelled as a model's curve: the model's name, then its R_eff and
    status (the outer wheel's track, labelled "<model label>: ...", the outlines and the
    marks are not)."""
    return [line for line in ax.get_lines()
            if line.get_label().split(" ")[0] in registry.names()]


def figure_legend(fig):
    """The texts of the one legend of ``fig``: on the figure, none on an axes."""
    assert len(fig.legends) == 1
    assert all(ax.get_legend() is None for ax in fig.axes)
    return [t.get_text() for t in fig.legends[0].get_texts()]


def check_model_line(line, name, index, result, x, y):
    """``line`` draws (x, y) of model ``name``, the ``index``-th drawn, in its colour: solid
    for the first, dashed for the second, dotted if it did not converge; its label names it,
    its R_eff and, unconverged, its status."""
    np.testing.assert_array_equal(line.get_xdata(), x)
    np.testing.assert_allclose(line.get_ydata(), y, rtol=1e-12, atol=1e-12)
    assert to_rgba(line.get_color()) == to_rgba(plots.model_colour(name))
    assert line.get_linestyle() == (":" if not result.success else ("-", "--")[index])
    label = line.get_label()
    assert label.startswith(f"{name} ")
    assert f"R_eff = {result.effective_radius:.3f} m" in label
    assert (result.status in label) == (not result.success)


def check_models_distinguishable(lines):
    """Two models' lines differ in colour and in dash or marker, and the second is thinner
    and drawn over the first, so both show where they coincide."""
    if len(lines) == 2:
        first, second = lines
        assert to_rgba(first.get_color()) != to_rgba(second.get_color())
        assert ((first.get_linestyle(), first.get_marker())
                != (second.get_linestyle(), second.get_marker()))
        assert second.get_marker() not in ("", "None", None)
        assert second.get_linewidth() < first.get_linewidth()
        assert second.get_zorder() > first.get_zorder()


def check_models(ax, results, x, y):
    """One line per model of ``results`` on ``ax``, in order, each drawing (x(r), y(r))."""
    lines = model_lines(ax)
    assert len(lines) == len(results)
    for i, (line, (name, r)) in enumerate(zip(lines, results.items())):
        check_model_line(line, name, i, r, x(r), y(r))
    check_models_distinguishable(lines)
    return lines


def check_trajectory(fig, results):
    """The CG path y(x) of each model on equal axes; the start (one point for all) and each
    model's end marked in its colour; each model's outer front wheel in its colour; the
    figure's legend names the models, the start and the end."""
    (ax,) = fig.axes
    lines = check_models(ax, results, lambda r: r.trajectory["x"], lambda r: r.trajectory["y"])
    ends = [line for line in ax.get_lines()
            if line.get_marker() == "x" and len(line.get_xdata()) == 1]
    assert [(line.get_xdata()[0], line.get_ydata()[0]) for line in ends] == [
        (r.trajectory["x"][-1], r.trajectory["y"][-1]) for r in results.values()]
    assert [to_rgba(line.get_color()) for line in ends] == [
        to_rgba(plots.model_colour(name)) for name in results]
    (start,) = [line for line in ax.get_lines() if line.get_label() == "start"]
    for r in results.values():
        assert (start.get_xdata()[0], start.get_ydata()[0]) == (r.trajectory["x"][0],
                                                                r.trajectory["y"][0])
    for name in results:
        (outer,) = [line for line in ax.get_lines()
                    if line.get_label() == f"{plots.model_label(name)}: outer front wheel"]
        assert to_rgba(outer.get_color()) == to_rgba(plots.model_colour(name))
    texts = figure_legend(fig)
    assert [t for t in texts if t in {line.get_label() for line in lines}] == [
        line.get_label() for line in lines]
    assert "start" in texts and "end" in texts
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"


def check_steering(fig, results):
    """delta [deg] over delta_rate [rad/s] vs time, a line per model in each; one legend
    naming each model once (though drawn twice) and the two limits."""
    top, bottom = fig.axes
    lines = check_models(top, results, lambda r: r.trajectory["t"],
                         lambda r: np.degrees(r.trajectory["delta"]))
    check_models(bottom, results, lambda r: r.trajectory["t"],
                 lambda r: r.trajectory["delta_rate"])
    assert figure_legend(fig) == [line.get_label() for line in lines] + [
        "steer limit", "steer-rate limit"]
    assert "[deg]" in top.get_ylabel() and "[rad/s]" in bottom.get_ylabel()


def check_course_angle(fig, results):
    """chi [deg] vs time, a line per model, and the target heading change dashed; the legend
    names both."""
    (ax,) = fig.axes
    lines = check_models(ax, results, lambda r: r.trajectory["t"],
                         lambda r: np.degrees(r.course_angle))
    heading = math.degrees(next(iter(results.values())).heading_change)
    (target,) = [line for line in ax.get_lines()
                 if line.get_label().startswith("target heading change")]
    np.testing.assert_allclose(target.get_ydata(), heading)
    assert target.get_linestyle() == "--" and f"{heading:.1f} deg" in target.get_label()
    assert figure_legend(fig) == [line.get_label() for line in lines] + [target.get_label()]


def check_wheel_panels(fig, results, per_wheel, reference):
    """One panel per model titled by it (its name, R_eff, and status when unconverged); in
    each, one line per tyre of ``per_wheel(r)[w]`` in the tyre's colour (the same in every
    panel, right tyres dashed) and the dotted reference at ``reference``, nothing else; one
    legend, on the figure (formerly on the top panel; now below all panels), naming the tyres
    and the reference."""
    assert len(fig.axes) == len(results)
    for ax, (name, r) in zip(fig.axes, results.items()):
        title = ax.get_title()
        assert title.startswith(f"{name} ") and (r.status in title) == (not r.success)
        lines = curves(ax)
        assert len(lines) == len(WHEELS) + 1
        values = per_wheel(r)
        for line, w in zip(lines, WHEELS):
            np.testing.assert_array_equal(line.get_xdata(), r.trajectory["t"])
            np.testing.assert_allclose(line.get_ydata(), values[w], rtol=1e-12)
            assert line.get_label().startswith(f"{w} ")
            assert to_rgba(line.get_color()) == to_rgba(plots.WHEEL_STYLE[w]["color"])
        # right tyres are dashed so that one equal to its left tyre still shows
        assert [line.get_linestyle() for line in lines[:4]] == ["-", "--", "-", "--"]
        assert len({to_rgba(line.get_color()) for line in lines[:4]}) == 4
        np.testing.assert_allclose(lines[-1].get_ydata(), reference)
        assert lines[-1].get_linestyle() == ":"
    texts = figure_legend(fig)
    assert [t.split(" ")[0] for t in texts[:4]] == list(WHEELS)
    assert texts[4:] == [curves(fig.axes[0])[-1].get_label()]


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
def test_a_non_converged_model_is_drawn_dotted_with_its_status(results):
    """A model whose solve did not converge is drawn dotted, in either place, with its status
    in its label (and in its panel's title). The redesign draws the second converged model
    dashed, so "not converged" changed from dashed to dotted: this test used to ask for
    dashed."""
    for rough_model in ("bicycle", "four_wheel"):
        rough = dataclasses.replace(results[rough_model], success=False,
                                    status="Maximum_Iterations_Exceeded")
        mixed = {**results, rough_model: rough}
        for filename, figure in plots.FIGURES.items():
            CHECKS[filename](figure(mixed), mixed)
        lines = {line.get_label().split(" ")[0]: line
                 for line in model_lines(plots.trajectory_figure(mixed).axes[0])}
        assert lines[rough_model].get_linestyle() == ":"
        assert "Maximum_Iterations_Exceeded" in lines[rough_model].get_label()
        (converged,) = set(lines) - {rough_model}
        assert lines[converged].get_linestyle() in ("-", "--")
        assert "Maximum_Iterations_Exceeded" not in lines[converged].get_label()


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
    """A solve that failed before sampling (empty trajectory, NaN metrics) is not drawn: no
    line, panel, legend entry or title names it, no line is in its colour (outside the
    per-tyre panels, whose colours are the tyres'), and the model drawn takes the first
    place's style; with nothing to draw nothing is written."""
    failed = dataclasses.replace(results["bicycle"], success=False, status="casadi_error",
                                 effective_radius=math.nan, trajectory={})
    mixed = {"bicycle": failed, "four_wheel": results["four_wheel"]}
    for filename, figure in plots.FIGURES.items():
        fig = figure(mixed)
        CHECKS[filename](fig, {"four_wheel": results["four_wheel"]})
        texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
        texts += [ax.get_title() for ax in fig.axes]
        texts += [line.get_label() for ax in fig.axes for line in ax.get_lines()]
        assert not [t for t in texts if "bicycle" in t], filename
        if filename in ("trajectory.png", "steering.png", "course_angle.png"):
            colour = to_rgba(plots.model_colour("bicycle"))
            assert not [line for ax in fig.axes for line in ax.get_lines()
                        if to_rgba(line.get_color()) == colour], filename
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
