"""PNG figures of solved U-turns, one small function per figure.

Every figure function takes ``{model name: Result}`` and returns a
:class:`matplotlib.figure.Figure` built directly (no ``pyplot``, no global state, so any
backend, or none, is fine); :func:`write_all` saves them all as PNG. Only what a
:class:`~uturn_ocp.result.Result` holds is drawn, nothing is recomputed. A model without a
trajectory (its solve failed before sampling) is left out; one that did not converge is drawn
dashed and labelled with its status.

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
from ..models import WHEELS, registry
from .. import output

DPI = 150
"""Resolution of the written PNGs [dots per inch]."""

def model_colour(name: str, index: int = 0) -> str:
    """Colour of a model, the same in every figure (the registry's; Cn for others)."""
    return registry.info(name).colour if name in registry.names() else f"C{index + 2}"


def model_label(name: str) -> str:
    """How figures name a model (the registry's label)."""
    return registry.info(name).label if name in registry.names() else name

_WHEEL_STYLE = {"fl": dict(color="tab:blue", linestyle="-", linewidth=2.4),
                "fr": dict(color="tab:cyan", linestyle="--", linewidth=1.5),
                "rl": dict(color="tab:red", linestyle="-", linewidth=2.4),
                "rr": dict(color="tab:purple", linestyle="--", linewidth=1.5)}
"""Per-tyre line style: the axle sets the colour family; right tyres are thin and dashed so a
right tyre that coincides with its left one (the bicycle, equal slips) still shows both."""

_WHEEL_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}


# --- helpers ---------------------------------------------------------------------------------

def _drawable(results: dict[str, Result]) -> dict[str, Result]:
    """The results that have a trajectory to draw (failed-before-sampling ones are skipped)."""
    return {name: r for name, r in results.items()
            if r.trajectory and len(r.trajectory.get("t", ())) > 0}


def _style(name: str, result: Result, index: int) -> dict:
    """Line keywords of a model: its colour, dashed when the solver did not converge."""
    return {"color": model_colour(name, index), "linestyle": "-" if result.success else "--"}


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
                    **_WHEEL_STYLE[w])
        if reference is not None:
            ax.axhline(reference[0], color="k", linestyle=":", linewidth=1.2, label=reference[1])
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    if panels:  # the same tyres in every panel: one legend, on the top panel
        panels[0][0].legend(loc="best", fontsize="small", ncol=3, framealpha=0.9)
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

def trajectory_figure(results: dict[str, Result]) -> Figure:
    """Path y vs x of every model overlaid on equal axes; start (o) and end (x) marked."""
    fig = Figure(figsize=(8, 7), layout="constrained")
    ax = fig.subplots()
    drawable = _drawable(results)
    for i, (name, result) in enumerate(drawable.items()):
        x, y = result.trajectory["x"], result.trajectory["y"]
        style = _style(name, result, i)
        ax.plot(x, y, label=_label(name, result), **style)
        ax.plot(x[-1], y[-1], marker="x", markersize=9, color=style["color"], linestyle="none")
    if drawable:
        first = next(iter(drawable.values())).trajectory
        ax.plot(first["x"][0], first["y"][0], marker="o", markersize=8, color="k",
                linestyle="none", label="start", zorder=5)
        ax.plot([], [], marker="x", color="grey", linestyle="none", label="end")
        # below the axes: inside, any corner can hide part of some turn's path
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    return _finish(fig, "U-turn path of the CG")


def steering_figure(results: dict[str, Result]) -> Figure:
    """Road-wheel steer angle delta [deg] (top) and steer rate [rad/s] (bottom) vs time."""
    fig = Figure(figsize=(9, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    _per_time(results, top, lambda r: np.degrees(r.trajectory["delta"]))
    _per_time(results, bottom, lambda r: r.trajectory["delta_rate"])
    top.set_ylabel("road-wheel steer angle δ [deg]")
    bottom.set_ylabel("steer rate dδ/dt [rad/s]")
    bottom.set_xlabel("time t [s]")
    if _drawable(results):
        top.legend(loc="best")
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
        ax.legend(loc="best")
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
    if any(r.sensitivities is not None for r in results.values()):
        from .sensitivity_plots import tornado_figure
        extra = {"sensitivities.png": png(tornado_figure(results))}
    else:
        extra = {}
    if any(getattr(r, "manoeuvre", "uturn") != "uturn" for r in results.values()):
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
    """|Q_N - Q_extrapolated| against N (log-log) for T and R_eff (where the manoeuvre defines
    it) of each ``analysis.convergence.Study``, with reference slopes 1 and 2, and the IPOPT
    solve time against N."""
    from matplotlib.ticker import NullFormatter

    from ..analysis.convergence import QUANTITIES

    titles = {"final_time": ("|T(N) - T extrapolated|", "s"),
              "effective_radius": ("|R_eff(N) - R_eff extrapolated|", "m")}
    shown = [q for q in QUANTITIES if any(q in s.quantities for s in studies)]
    fig = Figure(figsize=(4.4 * (len(shown) + 1), 4), layout="constrained")
    axes = fig.subplots(1, len(shown) + 1)
    for i, s in enumerate(studies):
        colour = model_colour(s.model, i)
        N = np.array([level.intervals for level in s.levels], float)
        for ax, q in zip(axes[:-1], shown):
            values = np.array([getattr(level, q) for level in s.levels], float)
            limit = s.extrapolated[q] if math.isfinite(s.extrapolated[q]) else values[-1]
            err = np.abs(values - limit)
            keep = err > 0
            ax.loglog(N[keep], err[keep], "o-", color=colour, label=s.model)
        axes[-1].loglog(N, [level.solve_time for level in s.levels], "o-", color=colour,
                        label=s.model)
    if studies:
        N = np.array([studies[0].levels[0].intervals, studies[0].levels[-1].intervals], float)
        for ax in axes[:-1]:
            top = ax.get_ylim()[1]
            for p, style in ((1, ":"), (2, "--")):
                ax.loglog(N, top * (N / N[0]) ** -p, "k" + style, lw=0.8, label=f"slope -{p}")
    levels = sorted({level.intervals for s in studies for level in s.levels})
    for ax, (title, unit) in zip(axes, [titles[q] for q in shown] + [("IPOPT solve time", "s")]):
        ax.set_xticks(levels, [str(n) for n in levels])  # the levels, not log-minor labels
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(title)
        ax.set_xlabel("intervals N [-]")
        ax.set_ylabel(f"[{unit}]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"mesh convergence: {studies[0].problem}" if studies else "mesh convergence")
    return fig
