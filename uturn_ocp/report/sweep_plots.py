"""Figures of a sweep: functions of a :class:`studies.SweepResult` only (rows in, Figure out).

The metric is the U-turn's R_eff, or for a free-speed manoeuvre (hairpin, skidpad,
acceleration: no R_eff) the final time T. One swept axis: the metric of each model against the
swept value (for R_eff with the model's steady-state radius V^2/a_y,max dotted in the same
colour), the four-wheel/bicycle ratio on a second panel and, for R_eff, the objective T on a
third; points whose candidates reached different optima are ringed. Two axes: filled contour maps of
the metric per model and of the ratio. In both, points where a wheel lifted (so load
transfer, not grip, bounded the turn) are marked, and points that did not solve are crossed
out.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..config.schema import unit_of
from ..models import PAIR, registry
from ..studies import SweepResult, radius_ratios, time_ratios
from ..studies.run import time_pair
from .plots import save
from .styles import model_colour, model_label, model_style


@dataclass(frozen=True)
class Metric:
    """What a sweep figure plots: a result column, its axis label and short name, the
    reference line (a column drawn dashed, or None), the bicycle/four-wheel pair of a sweep
    and its ratios (functions of the SweepResult), the title and the file stem."""

    column: str
    label: str
    short: str
    reference: str | None
    pair: object
    ratios: object
    title: str
    stem: str


RADIUS = Metric("effective_radius", "radius [m]", "R_eff", "steady_state_radius",
                lambda result: PAIR, radius_ratios, "Tightest U-turn", "sweep_radius")
TIME = Metric("final_time", "time [s]", "T", None, time_pair, time_ratios, "Minimum time",
              "sweep_time")


def metric_of(result: SweepResult) -> Metric:
    """TIME when the sweep ran a free-speed model (which has no R_eff), else RADIUS."""
    free = any(registry.info(m).speed == "free" for m in result.models)
    return TIME if free else RADIUS


def axis_label(key: str) -> str:
    """``vehicle.mass`` -> ``vehicle.mass [kg]`` (the unit the schema documents for the key)."""
    unit = unit_of(key)
    return f"{key} [{unit}]" if unit else key


def _rows(result: SweepResult, model: str) -> list[dict]:
    return sorted((r for r in result.rows if r["model"] == model), key=lambda r: r["point"])


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def line_figure(result: SweepResult) -> Figure:
    """The metric (solid; R_eff with the steady-state radius dashed) vs the one swept value,
    per model; for R_eff also the objective, the final time T, on its own panel; the
    four-wheel/bicycle ratio below when both models of the pair ran. Points where the
    candidates reached different optima are ringed (the best is kept), points where a wheel
    lifted are boxed, points that did not solve are dotted verticals."""
    (key,) = result.keys
    metric = metric_of(result)
    both = set(metric.pair(result)) <= set(result.models)
    panels = [metric] + ([TIME] if metric is RADIUS else [])
    rows = len(panels) + both
    fig = Figure(figsize=(9, 2.9 * rows + 1.2), layout="constrained")
    axes = list(fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0])
    # the metric on top, its ratio below it, the objective T last
    ratio_ax = axes.pop(1) if both else None
    values = sorted({r[key] for r in result.rows}, key=lambda v: (str(type(v)), v))
    numeric = _numeric(values)
    position = (lambda v: v) if numeric else (lambda v: values.index(v))
    for ax, shown in zip(axes, panels):
        for index, model in enumerate(result.models):
            rows_ = _rows(result, model)
            ok = [r for r in rows_ if r["success"]]
            x = [position(r[key]) for r in ok]
            style = model_style(model, index, points=len(ok))
            style.update(marker="o" if index == 0 else "s", markevery=1, markersize=4)
            ax.plot(x, [r[shown.column] for r in ok],
                    label=f"{model_label(model)} {shown.short} (optimal)", **style)
            if shown.reference:
                ax.plot(x, [r[shown.reference] for r in ok], ":", color=style["color"],
                        linewidth=1, label=f"{model_label(model)} steady-state V²/a_y,max")
            lifted = [r for r in ok if r["limited_by"] == "wheel_lift"]
            if lifted:
                ax.plot([position(r[key]) for r in lifted], [r[shown.column] for r in lifted],
                        "s", markersize=9, markerfacecolor="none", markeredgecolor="k",
                        label=f"{model_label(model)}: wheel lift bounds the turn")
            split = [r for r in ok if r.get("optima", 1) > 1]
            if split:
                ax.plot([position(r[key]) for r in split], [r[shown.column] for r in split],
                        "o", markersize=12, markerfacecolor="none", markeredgecolor="r",
                        markeredgewidth=1.4, zorder=6,
                        label=f"{model_label(model)}: candidates disagreed (best kept)")
            failed = [r for r in rows_ if not r["success"]]
            for r in failed:
                ax.axvline(position(r[key]), color=style["color"], linestyle=":", linewidth=1)
            if failed:
                ax.plot([], [], ":", color=style["color"], label=f"{model_label(model)}: not solved")
        ax.set_ylabel(f"{shown.short} {shown.label}")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
        ax.grid(alpha=0.3)
    if both:
        ratio = _ratios(result, metric)
        x = [position(v) for v in ratio]
        ratio_ax.plot(x, list(ratio.values()), "o-", color="k", markersize=4)
        ratio_ax.axhline(1.0, color="0.5", linewidth=0.8)
        ratio_ax.set_ylabel(f"{metric.short} four-wheel / bicycle [-]")
        ratio_ax.grid(alpha=0.3)
    bottom = fig.axes[-1]
    bottom.set_xlabel(axis_label(key))
    if not numeric:
        bottom.set_xticks(range(len(values)), [str(v) for v in values])
    fig.suptitle(f"{metric.title} across the sweep")
    return fig


def _ratios(result: SweepResult, metric: Metric) -> dict:
    """{swept value (one axis) or tuple of values: the metric's four-wheel / bicycle ratio}
    where both solved, in walking order."""
    values = {r["point"]: tuple(r[k] for k in result.keys) for r in result.rows}
    return {(values[i][0] if len(result.keys) == 1 else values[i]): q
            for i, q in sorted(metric.ratios(result).items())}


def contour_figure(result: SweepResult) -> Figure:
    """Filled contours of the metric per model and of the four-wheel/bicycle ratio over a 2-D
    grid."""
    kx, ky = result.keys
    metric = metric_of(result)
    xs = sorted({r[kx] for r in result.rows})
    ys = sorted({r[ky] for r in result.rows})
    unit = metric.label.split()[-1]
    panels = [(m, f"{metric.short} {model_label(m)} {unit}") for m in result.models]
    if set(metric.pair(result)) <= set(result.models):
        panels.append(("ratio", f"{metric.short} four-wheel / bicycle [-]"))
    fig = Figure(figsize=(5 * len(panels), 4.5), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    ratio = _ratios(result, metric)
    for ax, (name, title) in zip(axes, panels):
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in result.rows:
            if name == "ratio":
                continue
            if r["model"] == name and r["success"]:
                Z[ys.index(r[ky]), xs.index(r[kx])] = r[metric.column]
        if name == "ratio":
            for (x, y), q in ratio.items():
                Z[ys.index(y), xs.index(x)] = q
        if np.isfinite(Z).sum() >= 4 and len(xs) > 1 and len(ys) > 1:
            filled = ax.contourf(xs, ys, np.ma.masked_invalid(Z), levels=12, cmap="viridis")
            fig.colorbar(filled, ax=ax)
        lifted = [r for r in result.rows if r["success"] and r["limited_by"] == "wheel_lift"
                  and (name == "ratio" or r["model"] == name)]
        if lifted:
            ax.plot([r[kx] for r in lifted], [r[ky] for r in lifted], "s", markersize=7,
                    markerfacecolor="none", markeredgecolor="w", label="wheel lift")
        failed = [r for r in result.rows if not r["success"]
                  and (name == "ratio" or r["model"] == name)]
        if failed:
            ax.plot([r[kx] for r in failed], [r[ky] for r in failed], "x", color="r",
                    label="not solved")
        if lifted or failed:
            ax.legend(loc="best", fontsize=8)
        ax.set_title(title)
        ax.set_xlabel(axis_label(kx))
        ax.set_ylabel(axis_label(ky))
    fig.suptitle(f"{metric.title} over the design grid")
    return fig


def write_all(result: SweepResult, out: str | Path) -> list[Path]:
    """The sweep's figure as PNG in ``out``: sweep_radius.png (one axis; sweep_time.png for a
    free-speed manoeuvre) or sweep_contours.png (two axes); more axes have no standard figure
    (returns [])."""
    out = Path(out)
    if len(result.keys) == 1:
        fig, name = line_figure(result), f"{metric_of(result).stem}.png"
    elif len(result.keys) == 2 and all(_numeric({r[k] for r in result.rows})
                                       for k in result.keys):
        fig, name = contour_figure(result), "sweep_contours.png"
    else:
        return []
    return [save(fig, out / name, dpi=120)]
