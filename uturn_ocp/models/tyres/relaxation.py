"""Lateral relaxation: each tyre's slip angle follows the kinematic one through a first-order
lag (``tyre.relaxation_length``).

A tyre builds its side force over a rolled distance, not at once: the contact patch has to
deflect before it carries the force. The single-contact-point model (Pacejka, *Tyre and
Vehicle Dynamics*, 3rd ed., §7.2.1; MF-Swift's first-order approximation) writes this as

    sigma_y d(alpha')/dt = u (alpha - alpha')

with alpha the kinematic slip angle of the tyre's axle, alpha' the transient slip angle the
force law is given, u the wheel's forward speed and sigma_y the lateral relaxation length.
u is the body-longitudinal speed at the wheel, V cos(beta) - r y_w (y_w = +-t/2, + on the
left), the steer's cos(delta) on the front wheels left out (at delta = 0.3 rad it changes
u by 4 %, and so the lag's time constant sigma / u, some 20 ms at 10 m/s). In a steady turn
alpha' = alpha: every steady state is the model's without the lag.

sigma_y is one length for every tyre (a number), or the ``.tir`` file's at each tyre's load
(``'tir'``): sigma_y = |K_ya(F_z)| / C_y(F_z), the cornering stiffness over the lateral
carcass stiffness (MF-Swift 6.1; ``mf61.relaxation_lengths``), which grows with the load as
K_ya does (0.12 m at 500 N, 0.20 m at 1000 N, 0.23 m at 2000 N for the bundled tyre).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...config.errors import ProblemError
from ...config.schema import RELAXATION_FROM_FILE as FROM_FILE
from ...config.tir import cached_tir
from ..blocks import SIDES, WHEELS
from ..layout import Entry, Layout
from . import mf61
from .mf61_law import FILE_ENTRIES, coefficients, file_values, pressure

STATES = Layout.of(*(Entry(f"alpha_t_{w}", "rad", f"transient slip angle of the {w} tyre, the "
                           "slip its lateral force follows (relaxation)", nominal=0.05)
                     for w in WHEELS))
"""The lag's states, after the model's own (each 0 where a run starts, running straight; free
where a straight exit ends: what a tyre still deflected there does decays within sigma / u,
docs/tyres.md)."""

CARCASS = ("LATERAL_STIFFNESS", "PCFY1", "PCFY2", "PCFY3")
"""The ``[STRUCTURAL]`` keys of the lateral carcass stiffness C_y (PCFY* default 0)."""


def _carcass_entries() -> tuple[Entry, ...]:
    def entry(name):
        return Entry(f"tir_{name}", "N/m" if name == "LATERAL_STIFFNESS" else "-",
                     f"MF-Swift 6.1 carcass coefficient {name} (tyre.tir)", source="tyre.tir",
                     derive=lambda problem, name=name:
                     cached_tir(problem.tyre.tir).coefficients().get(name, 0.0))
    return tuple(entry(name) for name in CARCASS)


@dataclass(frozen=True)
class Relaxation:
    """The lag's structure: one length for every tyre (``sigma_y``, a parameter) or the file's
    at each tyre's load."""

    from_file: bool

    @classmethod
    def of(cls, tyre) -> "Relaxation | None":
        """The structure of a validated ``tyre`` section (None: no lag)."""
        given = tyre.relaxation_length
        return None if given is None else cls(from_file=given == FROM_FILE)

    @property
    def params(self) -> tuple[Entry, ...]:
        if self.from_file:
            return FILE_ENTRIES + _carcass_entries()
        return (Entry("sigma_y", "m", "lateral relaxation length of every tyre",
                      source="tyre.relaxation_length"),)

    def length(self, Fz, q: dict):
        """sigma_y [m] of a tyre at load ``Fz`` [N]."""
        if not self.from_file:
            return q["sigma_y"]
        return mf61.lateral_relaxation_length(Fz, file_values(q), q["tir_pressure"])

    def rates(self, alpha, alpha_t, V, beta, r, Fz, q: dict) -> dict:
        """d(alpha')/dt [rad/s] of each tyre: u (alpha - alpha') / sigma_y, with ``alpha``
        (4,) each tyre's kinematic slip angle, ``alpha_t`` (4,) its transient one, u the
        wheel's forward speed from the CG's speed ``V`` [m/s], sideslip ``beta`` and yaw rate
        ``r`` [rad/s], and sigma_y at its load ``Fz`` (4,) [N]."""
        track = (q["tf"], q["tf"], q["tr"], q["tr"])
        return {f"alpha_t_{w}": (V * ca.cos(beta) - SIDES[i] * r * track[i] / 2)
                * (alpha[i] - alpha_t[i]) / self.length(Fz[i], q)
                for i, w in enumerate(WHEELS)}


CHECKED_LOADS = 4.0
"""``'tir'``: the lengths are checked positive and finite up to this many times FNOMIN [-]."""


def check(problem) -> None:
    """``'tir'`` needs the file, and in it the lateral carcass stiffness; the lengths then
    positive and finite from 1 % to ``CHECKED_LOADS`` times the nominal load."""
    tyre = problem.tyre
    if tyre.relaxation_length != FROM_FILE:
        return
    if tyre.tir is None:
        raise ProblemError("tyre.relaxation_length", FROM_FILE,
                           "needs tyre.tir, the file whose carcass stiffness it reads (or "
                           "give a length in metres)")
    if cached_tir(tyre.tir).coefficients().get("LATERAL_STIFFNESS", 0.0) <= 0:
        raise ProblemError("tyre.relaxation_length", FROM_FILE,
                           f"needs a positive [STRUCTURAL] LATERAL_STIFFNESS in {tyre.tir}, "
                           "the lateral carcass stiffness C_y [N/m] (or give a length in "
                           "metres)")
    p = coefficients(problem)
    Fz = np.linspace(0.01, CHECKED_LOADS, 200) * p["FNOMIN"] * p["LFZO"]
    sigma = np.asarray(mf61.lateral_relaxation_length(Fz, p, pressure(problem)), float)
    bad = ~(np.isfinite(sigma) & (sigma > 0))
    if bad.any():
        raise ProblemError("tyre.relaxation_length", FROM_FILE,
                           f"needs a positive lateral carcass stiffness C_y at every load; "
                           f"{tyre.tir}'s LATERAL_STIFFNESS and PCFY1-3 give none at "
                           f"{Fz[bad.argmax()]:.0f} N (or give a length in metres)")
