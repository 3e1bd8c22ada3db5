"""Figures checked by their content (the artists and their data), not their bytes: two lines
that coincide are both visible, legends sit outside the data, each manoeuvre gets its aspect,
the g-g diagram follows the collocation polynomials, and every mark the issue asked for is
there. Built from synthetic Results (no solve), so they run in the fast tier."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from matplotlib.lines import Line2D

import uturn_ocp as uo
from uturn_ocp.analysis.convergence import Level, Study
from uturn_ocp.analysis.results import Result
from uturn_ocp.models import WHEELS
from uturn_ocp.report import free_plots, plots, sweep_plots
from uturn_ocp.studies import SweepResult

from helpers import road as road_of

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = {"a": 0.89, "b": 0.64, "track_front": 1.2, "track_rear": 1.2, "max_steer": 0.45,
           "max_steer_rate": 2.0}


def _result(model, trajectory, **known):
    base = Result.failure("p", model, "Solve_Succeeded", "", math.pi)
    return dataclasses.replace(base, success=True, trajectory=trajectory, vehicle=VEHICLE,
                               final_time=float(trajectory["t"][-1]), **known)


def uturn(model, radius=7.0, n=41):
    t = np.linspace(0.0, 2.4, n)
    psi = np.pi * t / t[-1]
    traj = {"t": t, "x": radius * np.sin(psi), "y": radius * (1 - np.cos(psi)), "psi": psi,
            "beta": np.zeros(n), "delta": 0.2 * np.sin(psi), "delta_rate": np.cos(psi)}
    for w in WHEELS:  # left and right tyres equal: the bicycle's case
        traj[f"Fz_{w}"] = np.full(n, 1000.0)
        traj[f"D_{w}"] = np.full(n, 1500.0)
        traj[f"Fy_{w}"] = 1400.0 * np.sin(psi)
    return _result(model, traj, effective_radius=radius, steady_state_radius=radius,
                   steady_state_lateral_acceleration=100.0 / radius)


def free(model, problem, n=30):
    road = road_of(uo.load_problem(ROOT / "problems" / problem))
    s = np.linspace(0.0, road.length, n)
    traj = {"s": s, "n": 0.3 * np.sin(s / road.length * np.pi), "V": 10 + s / road.length,
            "t": s / 10, "F_drive": np.full(n, 100.0), "F_brake": np.zeros(n),
            "ax": np.sin(s), "ay": np.cos(s)}
    for w in WHEELS:
        traj[f"grip_{w}"] = np.linspace(0, 1, n)
        traj[f"D_{w}"] = np.full(n, 1500.0)
        traj[f"Fz_{w}"] = np.full(n, 1000.0)
    fine_s = np.linspace(0.0, road.length, 8 * (n - 1) + 1)
    fine = {"s": fine_s, "interval": np.minimum(np.arange(fine_s.size) // 8, n - 2),
            "ax": np.sin(fine_s), "ay": np.cos(fine_s)}
    return _result(model, traj, road=road, fine=fine, manoeuvre="hairpin")


def lines_with(ax, data) -> list[Line2D]:
    return [l for l in ax.get_lines() if len(l.get_ydata()) == len(data)
            and np.allclose(l.get_ydata(), data, equal_nan=True)]


def legend_outside_the_axes(fig) -> None:
    """Every legend of ``fig`` lies outside the data area of every axes."""
    fig.draw_without_rendering()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent()), (legend, ax)


def distinguishable(a: Line2D, b: Line2D) -> bool:
    """Two lines on the same data that both show: another dash or marker, and the later one
    drawn over the earlier, thinner."""
    return (a.get_linestyle(), a.get_marker()) != (b.get_linestyle(), b.get_marker())


def test_equal_tyres_are_both_visible_and_the_legend_is_outside():
    fig = plots.grip_utilisation_figure({"bicycle": uturn("bicycle")})
    ax = fig.axes[0]
    equal = lines_with(ax, 1400.0 * np.sin(np.pi * np.linspace(0, 1, 41)) / 1500.0)
    assert len(equal) == 4
    left, right = equal[0], equal[1]
    assert distinguishable(left, right) and right.get_zorder() > left.get_zorder()
    assert right.get_linewidth() < left.get_linewidth() and right.get_marker() not in ("", "None")
    legend_outside_the_axes(fig)


def test_two_models_on_the_same_data_are_both_visible():
    same = {"bicycle_free": free("bicycle_free", "nvf_acceleration.yaml"),
            "four_wheel_free": free("four_wheel_free", "nvf_acceleration.yaml")}
    for figure in (free_plots.speed_figure, free_plots.path_figure):
        fig = figure(same)
        ax = fig.axes[0]
        pairs = [l for l in ax.get_lines() if l.get_label().endswith(" s")]
        assert len(pairs) == 2, [l.get_label() for l in ax.get_lines()]
        assert np.allclose(pairs[0].get_ydata(), pairs[1].get_ydata())
        assert distinguishable(*pairs) and pairs[1].get_zorder() > pairs[0].get_zorder()
        legend_outside_the_axes(fig)


def test_the_acceleration_path_is_not_squashed_and_the_hairpin_is_to_scale():
    straight = free_plots.path_figure({"bicycle_free": free("bicycle_free",
                                                            "nvf_acceleration.yaml")})
    ax = straight.axes[0]
    assert ax.get_aspect() == "auto" and "not to scale" in ax.get_ylabel()
    straight.draw_without_rendering()
    box = ax.get_window_extent()
    assert box.height / box.width > 0.2  # 3.5 m across 75 m drawn to scale would be 0.05
    hairpin = free_plots.path_figure({"bicycle_free": free("bicycle_free", "nvf_hairpin.yaml")})
    assert hairpin.axes[0].get_aspect() == 1.0


def test_the_hairpin_path_shows_the_direction_and_names_the_centre_line():
    fig = free_plots.path_figure({"bicycle_free": free("bicycle_free", "nvf_hairpin.yaml")})
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "road centre line" in labels and "direction of travel" in labels
    arrows = [a for a in fig.axes[0].texts if getattr(a, "arrow_patch", None) is not None]
    assert len(arrows) == 1
    (x0, y0), (x1, y1) = arrows[0].xyann, arrows[0].xy
    assert x1 > x0 and abs(y1 - y0) < 1e-9  # along the entry straight, the way the car goes


def test_the_gg_diagram_follows_the_polynomials_with_breaks_between_intervals():
    r = free("bicycle_free", "nvf_hairpin.yaml")
    fig = free_plots.gg_figure({"bicycle_free": r})
    line = next(l for l in fig.axes[0].get_lines() if l.get_label().startswith("bicycle_free:")
                and "collocation" not in l.get_label())
    x = np.asarray(line.get_xdata(), float)
    assert np.isfinite(x).sum() == r.fine["s"].size > 5 * r.trajectory["s"].size
    assert np.isnan(x).sum() == len(r.trajectory["s"]) - 2  # one break between intervals
    nodes = next(l for l in fig.axes[0].get_lines() if "collocation" in l.get_label())
    assert nodes.get_linestyle() == "None" and len(nodes.get_xdata()) == r.trajectory["s"].size


def test_steering_draws_both_limits():
    fig = plots.steering_figure({"bicycle": uturn("bicycle")})
    top, bottom = fig.axes
    def levels(ax):  # the dotted horizontal lines
        return sorted(l.get_ydata()[0] for l in ax.get_lines()
                      if len(set(l.get_ydata())) == 1 and l.get_linestyle() == ":")
    assert levels(bottom) == pytest.approx([-2.0, 2.0])
    assert levels(top) == pytest.approx([-math.degrees(0.45), math.degrees(0.45)])
    legend_outside_the_axes(fig)


def test_the_uturn_path_has_time_marks_car_outlines_and_the_outer_wheel():
    r = uturn("four_wheel")
    fig = plots.trajectory_figure({"bicycle": uturn("bicycle", 6.5), "four_wheel": r})
    ax = fig.axes[0]
    outlines = [l for l in ax.get_lines() if len(l.get_xdata()) == 5
                and np.allclose(l.get_xydata()[0], l.get_xydata()[-1])]
    assert len(outlines) == 2 * plots.OUTLINES
    outer = next(l for l in ax.get_lines() if l.get_label() == "four-wheel: outer front wheel")
    radius = np.hypot(outer.get_xdata(), np.asarray(outer.get_ydata()) - 7.0)
    assert radius.min() > 7.0 + 0.5  # the right front tyre runs outside the CG's circle
    marks = [l for l in ax.get_lines() if l.get_linestyle() == "None" and l.get_marker() in "_|"]
    assert len(marks[0].get_xdata()) == len(np.arange(plots.MARK_EVERY, 2.4, plots.MARK_EVERY))
    assert [t for t in ax.texts if t.get_text() == "1 s"]
    legend_outside_the_axes(fig)


def _sweep():
    rows = []
    for point, mass in enumerate((300.0, 400.0, 500.0)):
        for m, R, T in (("bicycle", 6.5, 2.3), ("four_wheel", 7.0, 2.5)):
            rows.append({"point": point, "vehicle.mass": mass, "model": m, "success": True,
                         "effective_radius": R + point / 10, "steady_state_radius": R,
                         "final_time": T + point / 100, "limited_by": "grip",
                         "optima": 2 if (point, m) == (1, "four_wheel") else 1})
    return SweepResult(("vehicle.mass",), ("bicycle", "four_wheel"), rows)


def test_the_sweep_figure_has_a_time_panel_and_marks_disagreements():
    fig = sweep_plots.line_figure(_sweep())
    assert [ax.get_ylabel().split()[0] for ax in fig.axes] == ["R_eff", "R_eff", "T"]
    for ax, value in ((fig.axes[0], 7.1), (fig.axes[2], 2.51)):
        ring = [l for l in ax.get_lines() if "disagreed" in str(l.get_label())]
        assert len(ring) == 1 and list(ring[0].get_xdata()) == [400.0]
        assert ring[0].get_ydata()[0] == pytest.approx(value)
    legend_outside_the_axes(fig)


@pytest.mark.slow
def test_the_convergence_figure_is_readable_and_names_its_reference():
    levels = [Level(N, True, "ok", 2.0 + 1 / N, 7.0 + (-1) ** N / N, 10, 0.1 * N, 0.1, 1e-6)
              for N in (20, 40, 80)]
    study = Study("nvf", "four_wheel", levels, orders={"final_time": [1.0],
                                                        "effective_radius": [math.nan]},
                  extrapolated={"final_time": 2.0, "effective_radius": math.nan})
    fig = plots.convergence_figure([study])
    width, height = fig.get_size_inches() * 110
    assert width >= 1200 and height >= 800
    labels = [l.get_label() for ax in fig.axes for l in ax.get_lines()]
    assert "four-wheel vs extrapolated limit" in labels
    assert "four-wheel vs finest level N = 80 (no order)" in labels
    assert all(ax.title.get_fontsize() >= 12 for ax in fig.axes)
