"""plots.write_all: five valid PNGs from real (coarse) solves, for one or both models."""
import dataclasses
import math

import pytest

import uturn_ocp as uo
from uturn_ocp.report import plots

FILES = ("trajectory.png", "steering.png", "course_angle.png", "wheel_loads.png",
         "grip_utilisation.png")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_BYTES = 30_000  # these figures are 50-200 kB; a titled empty axes at the same size is ~17 kB


@pytest.fixture(scope="module")
def results():
    res = uo.solve_models(uo.override(uo.load_problem(), {"transcription.intervals": 20}))
    assert all(r.success and r.trajectory for r in res.values()), res
    return res


def check_pngs(paths, out):
    assert [p.name for p in paths] == list(FILES)
    for name in FILES:
        path = out / name
        assert path.is_file(), name
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE), name
        assert len(data) > MIN_BYTES, (name, len(data))


@pytest.mark.slow
def test_both_models_write_five_pngs(results, tmp_path):
    check_pngs(plots.write_all(results, tmp_path), tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("model", uo.MODELS)
def test_one_model_alone(results, tmp_path, model):
    check_pngs(plots.write_all({model: results[model]}, tmp_path), tmp_path)


@pytest.mark.slow
def test_creates_the_output_directory(results, tmp_path):
    out = tmp_path / "a" / "b"
    check_pngs(plots.write_all(results, out), out)


@pytest.mark.slow
def test_a_model_without_trajectory_is_skipped(results, tmp_path):
    """A solve that failed before sampling (empty trajectory, NaN metrics) is left out."""
    failed = dataclasses.replace(results["bicycle"], success=False, status="casadi_error",
                                 effective_radius=math.nan, trajectory={})
    mixed = {"bicycle": failed, "four_wheel": results["four_wheel"]}
    check_pngs(plots.write_all(mixed, tmp_path), tmp_path)
    assert plots.write_all({"bicycle": failed}, tmp_path / "none") == []
    assert not (tmp_path / "none").exists()


@pytest.mark.slow
def test_a_non_converged_model_is_still_drawn(results, tmp_path):
    """A result with a trajectory but no convergence is drawn (dashed, status in its label)."""
    rough = dataclasses.replace(results["four_wheel"], success=False,
                                status="Maximum_Iterations_Exceeded")
    fig = plots.trajectory_figure({"bicycle": results["bicycle"], "four_wheel": rough})
    labels = [t.get_text() for t in fig.legends[0].get_texts()]  # outside the axes
    assert any("Maximum_Iterations_Exceeded" in label for label in labels)
    check_pngs(plots.write_all({"four_wheel": rough}, tmp_path), tmp_path)


def test_figures_are_built_from_results(results):
    """Each figure function returns a Figure with a title and labelled axes holding curves."""
    for figure in plots.FIGURES.values():
        fig = figure(results)
        assert fig._suptitle is not None and fig._suptitle.get_text()
        for ax in fig.axes:
            assert ax.get_ylabel() and ax.get_lines()
        assert fig.axes[-1].get_xlabel()


def test_target_heading_is_reached_by_the_terminal_course_angle(results):
    heading = uo.load_problem().manoeuvre.heading_change
    assert plots.target_heading(results) == heading
    for result in results.values():
        assert result.course_angle[-1] == pytest.approx(heading, abs=1e-6)
