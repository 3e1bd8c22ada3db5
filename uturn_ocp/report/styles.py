"""How every figure draws a model and a tyre, and where its legend goes (one owner for the
report's figures: ``plots``, ``free_plots``, ``sweep_plots``); it imports no matplotlib."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..models import registry

if TYPE_CHECKING:  # matplotlib is imported by the figure modules only
    from matplotlib.figure import Figure


def model_colour(name: str, index: int = 0) -> str:
    """Colour of a model, the same in every figure (the registry's; Cn for others)."""
    return registry.info(name).colour if name in registry.names() else f"C{index + 2}"


def model_label(name: str) -> str:
    """How figures name a model (the registry's label)."""
    return registry.info(name).label if name in registry.names() else name


WHEEL_STYLE = {"fl": dict(color="tab:blue", linestyle="-", linewidth=2.8, zorder=2),
               "fr": dict(color="tab:cyan", linestyle="--", linewidth=1.4, marker="o",
                          markersize=3.5, zorder=3),
               "rl": dict(color="tab:red", linestyle="-", linewidth=2.8, zorder=2),
               "rr": dict(color="tab:purple", linestyle="--", linewidth=1.4, marker="s",
                          markersize=3.5, zorder=3)}
"""Per-tyre line style: the axle sets the colour family; right tyres are thin, dashed and
marked over their left ones, so a right tyre that coincides with its left one (the bicycle:
equal loads and slips) still shows both."""


def wheel_style(wheel: str, points: int) -> dict:
    """:data:`WHEEL_STYLE` with about 15 markers over ``points`` samples."""
    style = dict(WHEEL_STYLE[wheel])
    if "marker" in style:
        style["markevery"] = max(1, points // 15)
    return style


MODEL_LINES = ({"linestyle": "-", "linewidth": 2.6},
               {"linestyle": "--", "linewidth": 1.6, "marker": "o", "markersize": 3.5},
               {"linestyle": "-.", "linewidth": 1.0, "marker": "s", "markersize": 2.5})
"""How the first, second and third model of a figure are drawn: a thick solid line under a
thinner dashed one with round markers, under a thin dash-dotted one with small squares, so
models whose lines coincide all stay visible."""


def model_style(name: str, index: int, success: bool = True, points: int = 0) -> dict:
    """Line keywords of a model in any figure: its colour, its place's line (MODEL_LINES;
    ``points`` samples get about 15 markers), dotted when the solver did not converge."""
    style = {"color": model_colour(name, index), "zorder": 2 + index,
             **MODEL_LINES[min(index, len(MODEL_LINES) - 1)]}
    if "marker" in style:
        style["markevery"] = max(1, points // 15)
    if not success:
        style["linestyle"] = ":"
    return style


def outside_legend(fig: Figure, *axes, ncol: int = 3, **kwargs) -> None:
    """One legend of the labelled lines of ``axes`` below the panels, outside every data
    area."""
    entries = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)  # a model drawn in two panels: listed once
    labels, handles = list(entries), list(entries.values())
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize="small",
                   **kwargs)
