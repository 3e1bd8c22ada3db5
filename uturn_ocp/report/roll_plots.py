"""The figure of a U-turn solved by a model with roll (``four_wheel_roll``), beside the models
without it: ``load_transfer.png``.

Top: the roll angle phi [deg] of each model that rolls. Below, one panel per axle: the lateral
load transfer per tyre, (F_z,outer - F_z,inner) / 2 [N], of every model that transfers load
(the quasi-static model's follows a_y at once), and, dotted, the roll model's elastic part
(through the springs, bars and dampers; the rest acts at once through the roll centre and
the unsprung mass). Bottom: each wheel's camber to the road, of the models that give it.
Only what the Results hold is drawn.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis.results import Result
from ..models import WHEELS
from .styles import model_label, model_style, outside_legend, wheel_style


def _transfer(result: Result, axle: str) -> np.ndarray:
    """Load transfer per tyre of ``axle`` (front/rear) [N]: the outer (right in a left turn)
    tyre's gain, the declared column if the model has one, else from the loads."""
    t = result.trajectory
    if f"dFz_{axle}" in t:
        return np.asarray(t[f"dFz_{axle}"], float)
    left, right = ("fl", "fr") if axle == "front" else ("rl", "rr")
    return 0.5 * (np.asarray(t[f"Fz_{right}"], float) - np.asarray(t[f"Fz_{left}"], float))


def rolls(results: dict[str, Result]) -> bool:
    """Whether any result is of a model with a roll angle (the figure is drawn then)."""
    return any("phi" in (r.trajectory or {}) for r in results.values())


def load_transfer_figure(results: dict[str, Result]) -> Figure:
    """Roll angle and each axle's lateral load transfer vs time (see the module)."""
    fig = Figure(figsize=(9, 11), layout="constrained")
    roll_ax, front_ax, rear_ax, camber_ax = fig.subplots(4, 1, sharex=True)
    drawable = {n: r for n, r in results.items() if r.trajectory and len(r.trajectory["t"])}
    for i, (name, r) in enumerate(drawable.items()):
        t = np.asarray(r.trajectory["t"], float)
        style = model_style(name, i, r.success, t.size)
        label = model_label(name) + ("" if r.success else f" ({r.status})")
        if "phi" in r.trajectory:
            roll_ax.plot(t, np.degrees(r.trajectory["phi"]), label=label, **style)
        for w in WHEELS:
            if f"gamma_{w}" in r.trajectory:
                camber_ax.plot(t, np.degrees(r.trajectory[f"gamma_{w}"]),
                               label=f"{model_label(name)}: {w}", **wheel_style(w, t.size))
        for ax, axle in ((front_ax, "front"), (rear_ax, "rear")):
            transfer = _transfer(r, axle)
            if not np.any(transfer):
                continue  # a model without lateral transfer (the bicycle)
            ax.plot(t, transfer, label=label, **style)
            if f"dFz_elastic_{axle}" in r.trajectory:
                ax.plot(t, r.trajectory[f"dFz_elastic_{axle}"], color=style["color"],
                        linestyle=":", linewidth=1.4, label=f"{model_label(name)}: elastic part")
    roll_ax.set_ylabel("roll angle φ [deg]")
    front_ax.set_ylabel("front transfer per tyre [N]")
    rear_ax.set_ylabel("rear transfer per tyre [N]")
    camber_ax.set_ylabel("camber to the road γ [deg]\n(> 0: top to the left)")
    camber_ax.set_xlabel("time t [s]")
    for ax in (roll_ax, front_ax, rear_ax, camber_ax):
        ax.grid(True, alpha=0.3)
    outside_legend(fig, roll_ax, front_ax, rear_ax, camber_ax, ncol=4)
    fig.suptitle("Roll and lateral load transfer (outer tyre's gain, inner tyre's loss)")
    return fig
