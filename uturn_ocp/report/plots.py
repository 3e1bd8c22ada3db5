"""PNG figures of solved U-turns, one small function per figure.

Every figure function takes ``{model name: Result}`` and returns a
:class:`matplotlib.figure.Figure` built directly (no ``pyplot``, no global state, so any
backend, or none, is fine); :func:`write_all` saves them all as PNG. Only what a
:class:`~uturn_ocp.result.Result` holds is drawn, nothing is recomputed. A model without a
trajectory (its solve failed before sampling) is left out; one that did not converge is drawn
dotted and labelled with its status (``styles.model_style``: the second model is dashed).

Figures
-------
trajectory.png
    Path y vs x of each model, equal axes, start and end marked, R_eff in the legend.
steering.png
    Road-wheel steer angle delta [deg] and steer rate delta_rate [rad/s] vs time.
course_angle.png
    Course angle chi = psi + beta [deg] vs time, with the target heading change.
wheel_loads.png
    Vertical load F_z of each tyre [N] vs time, one panel per model.
grip_utilisation.png
    |F_y| / D(F_z) of each tyre [-] vs time, one panel per model, with the 1.0 limit.
sensitivities.png
    With ``--sensitivities``: the tornado chart of the R_eff elasticities
    (``sensitivity_plots``).
load_transfer.png
    With a model that rolls: roll angle and each axle's lateral load transfer, its elastic
    part dotted (``roll_plots``).

Examples
--------
>>> import uturn_ocp as uo
>>> from uturn_ocp import plots
>>> from pathlib import Path
>>> paths = plots.write_all(uo.solve_models(uo.load_problem()), Path("out"))
"""
from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Callable

import numpy as np
from matplotlib.figure import Figure

from ..analysis.results import Result
from ..models import WHEELS
from .. import output
from .roll_plots import load_transfer_figure, rolls
from .styles import (WHEEL_STYLE, model_colour, model_label, model_style,  # noqa: F401
                     outside_legend, wheel_style)

DPI = 150
"""Resolution of the written PNGs [dots per inch]."""

_WHEEL_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}


# --- helpers ---------------------------------------------------------------------------------

def _drawable(results: dict[str, Result]) -> dict[str, Result]:
    """The results that have a trajectory to draw (failed-before-sampling ones are skipped)."""
    return {name: r for name, r in results.items()
            if r.trajectory and len(r.trajectory.get("t", ())) > 0}


def _style(name: str, result: Result, index: int) -> dict:
    return model_style(name, index, result.success, len(result.trajectory.get("t", ())))


def _label(name: str, result: Result) -> str:
    """Legend text of a model: name, R_eff, and the status when it did not converge."""
    text = name
    if math.isfinite(result.effective_radius):
        text += f" (R_eff = {result.effective_radius:.3f} m)"
    if not result.success:
        text += f" [not converged: {result.status}]"
    return text


def _finish(fig: Figure, title: str) -> Figure:
    fig.suptitle(title)
    return fig


def _per_model(results: dict[str, Result], title: str) -> tuple[Figure, list]:
    """A figure with one stacked panel per model (shared axes), each titled by its model."""
    drawable = _drawable(results)
    n = max(len(drawable), 1)
    fig = Figure(figsize=(9, 3.2 * n + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, sharey=True, squeeze=False)[:, 0])
    for ax, (name, result) in zip(axes, drawable.items()):
        ax.set_title(_label(name, result))
    if not drawable:
        axes[0].text(0.5, 0.5, "no trajectory to draw", ha="center", va="center",
                     transform=axes[0].transAxes)
    axes[-1].set_xlabel("time t [s]")
    _finish(fig, title)
    return fig, list(zip(axes, drawable.items()))


def _wheel_panels(results: dict[str, Result], per_wheel: Callable[[Result], dict],
                  ylabel: str, title: str, reference: tuple[float, str] | None = None) -> Figure:
    """One panel per model, one line per tyre of ``per_wheel(result)[wheel]`` vs time.

    ``reference`` = (value, label) adds a dotted horizontal line to every panel.
    """
    fig, panels = _per_model(results, title)
    for ax, (name, result) in panels:
        values = per_wheel(result)
        for w in WHEELS:
            ax.plot(result.trajectory["t"], values[w], label=f"{w} ({_WHEEL_NAMES[w]})",
                    **wheel_style(w, len(result.trajectory["t"])))
        if reference is not None:
            ax.axhline(reference[0], color="k", linestyle=":", linewidth=1.2, label=reference[1])
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    if panels:  # the same tyres in every panel: one legend, below them all
        outside_legend(fig, panels[0][0], ncol=5)
    return fig


def _per_time(results: dict[str, Result], ax, values: Callable[[Result], np.ndarray]) -> None:
    """One line per model of ``values(result)`` vs time t on ``ax``."""
    for i, (name, result) in enumerate(_drawable(results).items()):
        ax.plot(result.trajectory["t"], values(result), label=_label(name, result),
                **_style(name, result, i))
    ax.grid(True, alpha=0.3)


def target_heading(results: dict[str, Result]) -> float | None:
    """The heading change the turn had to reach [rad] (None for no results)."""
    for result in results.values():
        return result.heading_change
    return None


# --- figures ---------------------------------------------------------------------------------

MARK_EVERY = 0.5
"""Time between the marks along a U-turn path [s]."""
OUTLINES = 5
"""Car outlines drawn along a U-turn path (at equal times, start and end included)."""


def wheel_positions(result: Result) -> dict:
    """{wheel: (x, y)} of every tyre centre at the samples [m] (empty without the car's
    geometry, ``Result.vehicle``)."""
    v, t = result.vehicle, result.trajectory
    if not v:
        return {}
    c, s = np.cos(t["psi"]), np.sin(t["psi"])
    out = {}
    for w in WHEELS:
        along = v["a"] if w[0] == "f" else -v["b"]
        half = (v["track_front"] if w[0] == "f" else v["track_rear"]) / 2
        side = half if w[1] == "l" else -half
        out[w] = (t["x"] + along * c - side * s, t["y"] + along * s + side * c)
    return out


def _outline(ax, result: Result, t_at: float, colour: str) -> None:
    """The car's footprint (axles and track) at time ``t_at``, heading ``psi``."""
    v, t = result.vehicle, result.trajectory
    x, y, psi = (np.interp(t_at, t["t"], t[k]) for k in ("x", "y", "psi"))
    half = max(v["track_front"], v["track_rear"]) / 2
    corners = np.array([[v["a"], half], [v["a"], -half], [-v["b"], -half], [-v["b"], half],
                        [v["a"], half]])
    c, s = np.cos(psi), np.sin(psi)
    ax.plot(x + corners[:, 0] * c - corners[:, 1] * s, y + corners[:, 0] * s + corners[:, 1] * c,
            color=colour, linewidth=0.9, alpha=0.8, zorder=1)
    ax.plot([x + v["a"] * c, x + (v["a"] + 0.35) * c], [y + v["a"] * s, y + (v["a"] + 0.35) * s],
            color=colour, linewidth=0.9, alpha=0.8, zorder=1)  # the nose: which way it faces


def trajectory_figure(results: dict[str, Result]) -> Figure:
    """The path of the CG of every model on equal axes, with marks every MARK_EVERY s, the
    car's outline at a few instants, the outer front wheel's track and the road the turn
    needs (the band between the outermost tyre centres, dashed); start (o) and end (x)."""
    fig = Figure(figsize=(8, 7.5), layout="constrained")
    ax = fig.subplots()
    drawable = _drawable(results)
    y_lo, y_hi = [], []
    for i, (name, result) in enumerate(drawable.items()):
        traj = result.trajectory
        x, y, t = traj["x"], traj["y"], traj["t"]
        style = _style(name, result, i)
        ax.plot(x, y, label=_label(name, result), **style)
        ax.plot(x[-1], y[-1], marker="x", markersize=9, color=style["color"], linestyle="none")
        marks = np.arange(MARK_EVERY, t[-1], MARK_EVERY)
        ax.plot(np.interp(marks, t, x), np.interp(marks, t, y), "|" if i else "_",
                color=style["color"], markersize=10, markeredgewidth=1.5, linestyle="none")
        if i == len(drawable) - 1:
            for m in marks[1::2]:  # every second mark numbered, on the last model only
                ax.annotate(f"{m:g} s", (np.interp(m, t, x), np.interp(m, t, y)),
                            textcoords="offset points", xytext=(6, 4), fontsize=7,
                            color=style["color"])
        wheels = wheel_positions(result)
        if wheels:
            left_turn = result.heading_change >= 0
            outer = wheels["fr" if left_turn else "fl"]
            ax.plot(*outer, color=style["color"], linewidth=0.9, linestyle="-.", alpha=0.9,
                    label=f"{model_label(name)}: outer front wheel")
            for t_at in np.linspace(0.0, t[-1], OUTLINES):
                _outline(ax, result, t_at, style["color"])
            all_y = np.concatenate([wy for _, wy in wheels.values()])
            y_lo.append(all_y.min())
            y_hi.append(all_y.max())
    if drawable:
        first = next(iter(drawable.values())).trajectory
        ax.plot(first["x"][0], first["y"][0], marker="o", markersize=8, color="k",
                linestyle="none", label="start", zorder=5)
        ax.plot([], [], marker="x", color="grey", linestyle="none", label="end")
        ax.plot([], [], marker="_", color="grey", linestyle="none", markersize=10,
                label=f"every {MARK_EVERY:g} s")
        if y_lo:
            for edge in (min(y_lo), max(y_hi)):
                ax.axhline(edge, color="0.3", linestyle="--", linewidth=1.0)
            ax.plot([], [], color="0.3", linestyle="--",
                    label=f"band of the tyre centres: {max(y_hi) - min(y_lo):.2f} m")
        # outside the axes: inside, any corner can hide part of some turn's path
        outside_legend(fig, ax, ncol=2)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    speed = next((math.sqrt(r.steady_state_radius * r.steady_state_lateral_acceleration)
                  for r in drawable.values() if math.isfinite(r.steady_state_radius)), None)
    return _finish(fig, "U-turn path of the CG, the car's outline and its outer front wheel"
                   + (f"\n(constant speed V = {speed:.3g} m/s)" if speed is not None else ""))


def steering_figure(results: dict[str, Result]) -> Figure:
    """Road-wheel steer angle delta [deg] (top) and steer rate [rad/s] (bottom) vs time."""
    fig = Figure(figsize=(9, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    _per_time(results, top, lambda r: np.degrees(r.trajectory["delta"]))
    _per_time(results, bottom, lambda r: r.trajectory["delta_rate"])
    top.set_ylabel("road-wheel steer angle δ [deg]")
    bottom.set_ylabel("steer rate dδ/dt [rad/s]")
    bottom.set_xlabel("time t [s]")
    limits = next((r.vehicle for r in _drawable(results).values() if r.vehicle), None)
    if limits:
        for sign in (1, -1):
            top.axhline(sign * math.degrees(limits["max_steer"]), color="k", linestyle=":",
                        linewidth=1.2, label="steer limit" if sign > 0 else None)
            bottom.axhline(sign * limits["max_steer_rate"], color="k", linestyle=":",
                           linewidth=1.2, label="steer-rate limit" if sign > 0 else None)
    if _drawable(results):
        outside_legend(fig, top, bottom, ncol=4)
    return _finish(fig, "Steering")


def course_angle_figure(results: dict[str, Result], heading_change: float | None = None) -> Figure:
    """Course angle chi = psi + beta [deg] vs time, with the target heading change dashed.

    ``heading_change`` [rad] defaults to the results' own (:func:`target_heading`).
    """
    fig = Figure(figsize=(9, 5.5), layout="constrained")
    ax = fig.subplots()
    _per_time(results, ax, lambda r: np.degrees(r.course_angle))
    target = target_heading(results) if heading_change is None else heading_change
    if target is not None:
        ax.axhline(math.degrees(target), color="k", linestyle="--", linewidth=1.2,
                   label=f"target heading change {math.degrees(target):.1f} deg")
    if _drawable(results):
        outside_legend(fig, ax, ncol=3)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("course angle χ = ψ + β [deg]")
    return _finish(fig, "Course angle (direction of the CG velocity)")


def wheel_loads_figure(results: dict[str, Result]) -> Figure:
    """Vertical load F_z of each tyre [N] vs time, one panel per model; 0 N is wheel lift."""
    return _wheel_panels(results, lambda r: {w: r.trajectory[f"Fz_{w}"] for w in WHEELS},
                         "vertical load F_z [N]", "Tyre vertical loads",
                         reference=(0.0, "wheel lift (0 N)"))


def grip_utilisation_figure(results: dict[str, Result]) -> Figure:
    """|F_y| / D(F_z) of each tyre [-] vs time, one panel per model, with the 1.0 limit."""
    return _wheel_panels(results, lambda r: r.grip_utilisation(),
                         "grip utilisation |F_y| / D(F_z) [-]", "Tyre grip utilisation",
                         reference=(1.0, "grip limit 1.0"))


FIGURES: dict[str, Callable[[dict[str, Result]], Figure]] = {
    "trajectory.png": trajectory_figure,
    "steering.png": steering_figure,
    "course_angle.png": course_angle_figure,
    "wheel_loads.png": wheel_loads_figure,
    "grip_utilisation.png": grip_utilisation_figure,
}
"""File name -> figure function, in the order :func:`write_all` writes them."""


def pngs(results: dict[str, Result]) -> dict[str, bytes]:
    """Every figure of :data:`FIGURES` as PNG bytes, by file name ({} when no result has a
    trajectory)."""
    extra = {}
    if any(r.sensitivities is not None for r in results.values()):
        from .sensitivity_plots import tornado_figure
        extra["sensitivities.png"] = png(tornado_figure(results))
    if rolls(results):
        extra["load_transfer.png"] = png(load_transfer_figure(results))
    if any(r.free_speed for r in results.values()):
        from .free_plots import FIGURES as FREE_FIGURES  # the free-speed runs' own figures
        drawable = {n: r for n, r in results.items() if r.trajectory}
        return {**{name: png(figure(drawable)) for name, figure in FREE_FIGURES.items()},
                **extra} if drawable else {}
    if not _drawable(results):
        return {}
    return {**{filename: png(figure(results)) for filename, figure in FIGURES.items()}, **extra}


def write_all(results: dict[str, Result], out: Path) -> list[Path]:
    """Write every figure of :data:`FIGURES` as PNG into ``out``, all or none; return the
    paths written. Nothing is written (and ``[]`` returned) when no result has a trajectory.
    """
    figures = pngs(results)
    if not figures:
        return []
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return output.write_all({out / name: data for name, data in figures.items()})


def png(fig: Figure, dpi: int = DPI) -> bytes:
    """``fig`` as PNG bytes (the figure is cleared: a bare Figure is not in pyplot's
    registry, dropping it frees it)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=dpi, format="png")
    fig.clear()
    return buffer.getvalue()


def save(fig: Figure, path: Path, dpi: int = DPI) -> Path:
    """``fig`` as a PNG at ``path``, written whole; returns the path."""
    output.write_bytes(path, png(fig, dpi))
    return path


def convergence_figure(studies: list) -> Figure:
    """|Q_N - Q_ref| against N (log-log) for T and R_eff (where the manoeuvre defines it) of
    each ``analysis.convergence.Study``, with reference slopes 1 and 2, and the IPOPT solve
    time against N. Q_ref is the Richardson-extrapolated limit where there is one, else the
    finest level (the legend says which: a quantity without a usable order has no
    extrapolation)."""
    from matplotlib.ticker import NullFormatter

    from ..analysis.convergence import QUANTITIES

    titles = {"final_time": ("final time T: |T(N) - T_ref|", "s"),
              "effective_radius": ("effective radius: |R_eff(N) - R_eff,ref|", "m")}
    shown = [q for q in QUANTITIES if any(q in s.quantities for s in studies)]
    panels = len(shown) + 1
    cols = 2 if panels > 1 else 1
    rows = math.ceil(panels / cols)
    fig = Figure(figsize=(6.2 * cols, 4.6 * rows + 0.6), layout="constrained")
    grid = np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel())
    axes = list(grid[:panels])
    for extra in grid[panels:]:
        extra.remove()
    for i, s in enumerate(studies):
        colour = model_colour(s.model, i)
        N = np.array([level.intervals for level in s.levels], float)
        for ax, q in zip(axes[:-1], shown):
            values = np.array([getattr(level, q) for level in s.levels], float)
            if math.isfinite(s.extrapolated.get(q, math.nan)):
                limit, against = s.extrapolated[q], "extrapolated limit"
            else:
                limit, against = values[-1], f"finest level N = {int(N[-1])} (no order)"
            err = np.abs(values - limit)
            keep = err > 0
            ax.loglog(N[keep], err[keep], "o-", color=colour, markersize=6, linewidth=1.8,
                      label=f"{model_label(s.model)} vs {against}")
        axes[-1].loglog(N, [level.solve_time for level in s.levels], "o-", color=colour,
                        markersize=6, linewidth=1.8, label=model_label(s.model))
    if studies:
        N = np.array([studies[0].levels[0].intervals, studies[0].levels[-1].intervals], float)
        for ax in axes[:-1]:
            if not ax.get_lines():
                continue
            top = ax.get_ylim()[1]
            for p, style in ((1, ":"), (2, "--")):
                ax.loglog(N, top * (N / N[0]) ** -p, "k" + style, lw=1.0, label=f"slope -{p}")
    levels = sorted({level.intervals for s in studies for level in s.levels})
    for ax, (title, unit) in zip(axes, [titles[q] for q in shown] + [("IPOPT solve time", "s")]):
        ax.set_xticks(levels, [str(n) for n in levels])  # the levels, not log-minor labels
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(title, fontsize=12)
        ax.set_xlabel("intervals N [-]", fontsize=11)
        ax.set_ylabel(f"[{unit}]", fontsize=11)
        ax.tick_params(labelsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=9)
    fig.suptitle(f"mesh convergence: {studies[0].problem}" if studies else "mesh convergence",
                 fontsize=13)
    return fig
