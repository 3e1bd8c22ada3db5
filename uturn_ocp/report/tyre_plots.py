"""The figure of ``python -m uturn_ocp tyre FILE.tir --plot OUT.png``: the curves a user checks
first of a Magic Formula tyre, all from ``models/tyres/mf61.py`` at the file's INFLPRES, in
the file's axes (ISO-W for a TNO file: F_y < 0 at a positive slip angle).

Panels: F_y0 against slip angle at four loads; F_x0 against slip ratio at the same loads;
the combined-slip envelope (the outer boundary of (F_x, F_y) over slip angle and slip ratio,
with the ellipse of the two peak factors dotted); the peak friction mu_y and
mu_x against load; camber's effect on F_y0 at the nominal load; the peak slip angle and slip
ratio against load.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..config.tir import TirFile
from ..models.tyres import mf61
from .plots import save
from .tyres import loads

CAMBERS_DEG = (-3.0, 0.0, 3.0)


def _envelope(Fz: float, p: dict, bins: int = 180):
    """The outer boundary of the combined forces (F_x, F_y) [N] at load ``Fz``: over slip
    angles -25..25 deg and slip ratios -0.5..0.5 at zero camber, the farthest point in each
    of ``bins`` directions (the force set is star-shaped about the origin)."""
    u = np.linspace(-1.0, 1.0, 241) ** 3  # dense near zero slip, where the force turns fast
    a, k = np.meshgrid(np.radians(25.0) * u, 0.5 * u)
    Fx, Fy = (np.asarray(f, float).ravel() for f in mf61.combined(a, k, Fz, 0.0, p))
    angle = np.arctan2(Fy, Fx)
    radius = np.hypot(Fx, Fy)
    which = np.minimum(((angle + math.pi) / (2 * math.pi) * bins).astype(int), bins - 1)
    best = np.full(bins, -1)
    for i in np.argsort(radius):  # the largest radius of each bin is written last
        best[which[i]] = i
    best = best[best >= 0]
    best = np.append(best, best[0])
    return Fx[best], Fy[best]


def tyre_figure(tir: TirFile) -> Figure:
    """The six panels of the module docstring."""
    p = tir.coefficients()
    Fz0 = p["FNOMIN"]
    fzs = loads(p)
    fig = Figure(figsize=(13.0, 7.5))
    ax = fig.subplots(2, 3)
    alpha = np.radians(np.linspace(-20.0, 20.0, 401))
    kappa = np.linspace(-0.3, 0.3, 401)
    colours = [f"C{i}" for i in range(len(fzs))]

    for Fz, c in zip(fzs, colours):
        ax[0, 0].plot(np.degrees(alpha), mf61.lateral_pure(alpha, Fz, 0.0, p), color=c,
                      label=f"F_z = {Fz:.0f} N")
        ax[0, 1].plot(kappa, mf61.longitudinal_pure(kappa, Fz, 0.0, p), color=c,
                      label=f"F_z = {Fz:.0f} N")
    ax[0, 0].set(xlabel="slip angle alpha [deg]", ylabel="F_y0 [N]",
                 title="pure lateral force (zero camber)")
    ax[0, 1].set(xlabel="slip ratio kappa [-]", ylabel="F_x0 [N]",
                 title="pure longitudinal force (zero camber)")

    for Fz, c in zip(fzs[[0, 1, 3]], colours[:2] + colours[3:]):
        Fx, Fy = _envelope(Fz, p)
        ax[0, 2].plot(Fx, Fy, color=c, label=f"F_z = {Fz:.0f} N")
        Dx = float(mf61.longitudinal_terms(0.0, Fz, 0.0, p)["D"])
        Dy = float(mf61.grip(Fz, p))
        t = np.linspace(0.0, 2 * math.pi, 200)
        ax[0, 2].plot(Dx * np.cos(t), Dy * np.sin(t), color=c, linestyle=":", linewidth=0.8)
    ax[0, 2].set(xlabel="F_x [N]", ylabel="F_y [N]",
                 title="combined-slip envelope\n(dotted: D_x, D_y ellipse)")
    ax[0, 2].set_aspect("equal", adjustable="datalim")

    fz_range = np.linspace(0.2 * Fz0, 2.5 * Fz0, 200)
    ax[1, 0].plot(fz_range, mf61.grip(fz_range, p) / fz_range, label="mu_y = D_y / F_z")
    ax[1, 0].plot(fz_range, mf61.longitudinal_terms(0.0, fz_range, 0.0, p)["mu"],
                  linestyle="--", label="mu_x = D_x / F_z")
    ax[1, 0].axvline(Fz0, color="grey", linewidth=0.8)
    ax[1, 0].set(xlabel="F_z [N]", ylabel="peak friction [-]",
                 title="peak friction against load (zero camber)")

    for g, style in zip(CAMBERS_DEG, (":", "-", "--")):
        ax[1, 1].plot(np.degrees(alpha), mf61.lateral_pure(alpha, Fz0, math.radians(g), p),
                      linestyle=style, color="C0", label=f"gamma = {g:+.0f} deg")
    ax[1, 1].set(xlabel="slip angle alpha [deg]", ylabel="F_y0 [N]",
                 title=f"camber at F_z = {Fz0:.0f} N")

    ax[1, 2].plot(fz_range, np.degrees(mf61.peak_slip_angle(fz_range, p)),
                  label="alpha_peak [deg]")
    ax[1, 2].plot(fz_range, 100 * mf61.peak_slip_ratio(fz_range, p), linestyle="--",
                  label="100 kappa_peak [-]")
    ax[1, 2].set(xlabel="F_z [N]", ylabel="peak slip", title="slip of the peak force")

    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(f"{Path(tir.source).name}: {tir.model} at {p['INFLPRES'] / 1e3:.1f} kPa")
    fig.tight_layout()
    return fig


def write_tyre_figure(tir: TirFile, path: Path) -> Path:
    """:func:`tyre_figure` as a PNG at ``path``, written whole."""
    return save(tyre_figure(tir), Path(path))
