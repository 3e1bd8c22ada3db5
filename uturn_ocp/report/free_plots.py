"""PNG figures of free-speed runs (hairpin, skidpad, acceleration), one function per figure,
each taking ``{model name: Result}`` and returning a bare :class:`matplotlib.figure.Figure`.

Figures
-------
path.png
    The road (edges, centre line, the footprint limits of the CG) and each model's CG path,
    with where braking starts marked.
speed.png
    Speed V [m/s] and the drive and brake forces [N] vs distance s, the arc shaded.
gg.png
    The g-g diagram: body accelerations a_x vs a_y [g] of each model, with the circle of the
    tyres' grip at the entry loads, sum D / sum F_z, for reference.
ellipse_use.png
    Per-tyre friction-ellipse use sqrt((F_x/D_x)^2 + (F_y/D)^2) [-] vs distance, one panel per
    model, with the 1.0 limit.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from matplotlib.figure import Figure

from ..analysis.results import Result
from ..models import G, WHEELS
from .styles import model_colour as _colour, model_style, outside_legend, wheel_style


def _drawable(results: dict) -> dict:
    return {n: r for n, r in results.items() if r.trajectory and len(r.trajectory.get("s", ()))}


def _style(name: str, r: Result, index: int) -> dict:
    return model_style(name, index, r.success, len(r.trajectory["s"]))


def _label(name: str, r: Result) -> str:
    text = f"{name}: {r.final_time:.3f} s"
    return text if r.success else text + f" [not converged: {r.status}]"


def _shade_arc(ax, r: Result) -> None:
    road = r.road
    if road is None:
        return
    spans = road.curved_spans()
    if spans and (spans[0][0] > 0 or spans[-1][1] < road.length):  # not curved throughout
        for k, (a, b) in enumerate(spans):
            ax.axvspan(a, b, color="0.9", zorder=0, label="curved road" if k == 0 else None)


STRAIGHT_ASPECT = 0.25
"""Height over width of the acceleration run's path panel: a 75 m by 3.5 m road drawn to
scale is a thin line, so its lateral axis is stretched (and says so)."""


def path_figure(results: dict) -> Figure:
    """The road (edges, centre line, the CG's limits), each model's CG path with where braking
    starts, and the direction of travel. A road with an arc is drawn to scale; a straight
    (the acceleration run) with its lateral axis stretched."""
    drawn = _drawable(results)
    road = next((r.road for r in drawn.values() if r.road is not None), None)
    straight = road is not None and not road.curved_spans()
    if road is not None and not straight:
        x0, y0 = road.xy(np.linspace(0.0, road.length, 400), np.zeros(400))
        aspect = (np.ptp(y0) + road.width) / max(np.ptp(x0) + road.width, 1e-9)
    else:
        aspect = STRAIGHT_ASPECT
    fig = Figure(figsize=(10, float(np.clip(10 * aspect, 3.5, 10)) + 2.0), layout="constrained")
    ax = fig.subplots()
    if road is not None:
        s = np.linspace(0.0, road.length, 800)
        # the CG's limits: the footprint on the road
        for n, style in ((0 * s, dict(color="0.6", linestyle="-.", linewidth=0.8,
                                      label="road centre line")),
                         (road.data("left", s), dict(color="0.4", linestyle=":", linewidth=1.0,
                                                     label="the CG's limits (footprint on "
                                                     "the road)")),
                         (-road.data("right", s), dict(color="0.4", linestyle=":",
                                                       linewidth=1.0))):
            ax.plot(*road.xy(s, n), **style)
        left, right = road.edges(s)
        for k, n in enumerate((left, -right)):
            ax.plot(*road.xy(s, n), color="k", linewidth=1.6,
                    label="road edges" if k == 0 else None)
        # the direction of travel: an arrow along the centre line near the start
        ends = 0.02 * road.length + np.array([0.0, min(4.0, 0.08 * road.length)])
        (xa, xb), (ya, yb) = road.xy(ends, np.zeros(2))
        ax.annotate("", xy=(xb, yb), xytext=(xa, ya),
                    arrowprops=dict(arrowstyle="-|>", color="0.2", lw=1.5), zorder=6)
        ax.plot([], [], color="0.2", marker=r"$\rightarrow$", markersize=12, linestyle="none",
                label="direction of travel")
    for i, (name, r) in enumerate(drawn.items()):
        t = r.trajectory
        x, y = road.xy(t["s"], t["n"]) if road is not None else (t["s"], t["n"])
        ax.plot(x, y, label=_label(name, r), **_style(name, r, i))
        start = r.extra.get("braking_start")
        if start is not None and np.isfinite(start):
            k = int(np.argmin(np.abs(t["s"] - start)))
            ax.plot(x[k], y[k], "v", color=_colour(name, i), markersize=9, zorder=7,
                    label=f"{name}: braking starts")
    if straight:
        ax.set_aspect("auto")
        ax.set_ylabel("y [m] (stretched: not to scale)")
    else:
        ax.set_aspect("equal")
        ax.set_ylabel("y [m]")
    ax.set_xlabel("x [m]")
    ax.grid(True, alpha=0.3)
    outside_legend(fig, ax, ncol=3)
    fig.suptitle("path of the CG on the road")
    return fig


def speed_figure(results: dict) -> Figure:
    fig = Figure(figsize=(9, 6.5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    drawn = _drawable(results)
    for i, (name, r) in enumerate(drawn.items()):
        t, style = r.trajectory, _style(name, r, i)
        top.plot(t["s"], t["V"], label=_label(name, r), **style)
        if "F_drive" in t:  # drive and brake share the model's line: brake is negative
            bottom.plot(t["s"], t["F_drive"] - t["F_brake"], label=_label(name, r), **style)
    if drawn:
        first = next(iter(drawn.values()))
        _shade_arc(top, first)
        _shade_arc(bottom, first)
    top.set_ylabel("speed V [m/s]")
    bottom.set_ylabel("drive (+) / brake (-) force [N]")
    bottom.set_xlabel("distance along the road s [m]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    outside_legend(fig, top, bottom, ncol=3)
    fig.suptitle("speed and longitudinal forces vs distance")
    return fig


def _by_interval(samples: dict) -> tuple:
    """a_y, a_x [g] of the fine samples (``Result.fine``) with a break between intervals: the
    accelerations jump where the controls do, and a chord across a jump is no state the car
    was in."""
    ay, ax = samples["ay"] / G, samples["ax"] / G
    if "interval" not in samples:
        return ay, ax
    cut = np.flatnonzero(np.diff(samples["interval"])) + 1
    return np.insert(ay, cut, np.nan), np.insert(ax, cut, np.nan)


def gg_figure(results: dict) -> Figure:
    fig = Figure(figsize=(7, 7), layout="constrained")
    ax = fig.subplots()
    drawn = _drawable(results)
    for i, (name, r) in enumerate(drawn.items()):
        t = r.trajectory
        style = _style(name, r, i)
        style.pop("marker", None), style.pop("markevery", None)
        ax.plot(*_by_interval(r.fine if "ay" in r.fine else t), label=_label(name, r), **style)
        ax.plot(t["ay"] / G, t["ax"] / G, "o" if i == 0 else "s", color=style["color"],
                markersize=2.5, linestyle="none", zorder=style["zorder"],
                label=f"{name}: collocation points")
    for r in drawn.values():
        t = r.trajectory
        if all(f"D_{w}" in t for w in WHEELS):
            radius = sum(t[f"D_{w}"][0] for w in WHEELS) / sum(t[f"Fz_{w}"][0] for w in WHEELS)
            phi = np.linspace(0, 2 * np.pi, 200)
            ax.plot(radius * np.cos(phi), radius * np.sin(phi), "k:", linewidth=1.2,
                    label=f"sum D / sum F_z at the entry loads ({radius:.3f})")
            break
    ax.set_xlabel("lateral acceleration a_y [g]")
    ax.set_ylabel("longitudinal acceleration a_x [g]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    outside_legend(fig, ax, ncol=2)
    fig.suptitle("g-g diagram (body axes)")
    return fig


def ellipse_use_figure(results: dict) -> Figure:
    drawn = {n: r for n, r in _drawable(results).items() if "grip_fl" in r.trajectory}
    n = max(len(drawn), 1)
    fig = Figure(figsize=(9, 3.0 * n + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, sharey=True, squeeze=False)[:, 0])
    for ax, (name, r) in zip(axes, drawn.items()):
        t = r.trajectory
        for w in WHEELS:
            ax.plot(t["s"], t[f"grip_{w}"], label=w, **wheel_style(w, len(t["s"])))
        ax.axhline(1.0, color="k", linestyle=":", linewidth=1.2, label="limit 1.0")
        _shade_arc(ax, r)
        ax.set_title(_label(name, r))
        ax.set_ylabel("ellipse use [-]")
        ax.grid(True, alpha=0.3)
    outside_legend(fig, axes[0], ncol=6)
    axes[-1].set_xlabel("distance along the road s [m]")
    fig.suptitle("friction-ellipse use per tyre")
    return fig


FIGURES: dict[str, Callable[[dict], Figure]] = {
    "path.png": path_figure,
    "speed.png": speed_figure,
    "gg.png": gg_figure,
    "ellipse_use.png": ellipse_use_figure,
}
"""File name -> figure function of the free-speed runs."""
