"""The ``Result`` of one solve: metrics, sampled trajectories, JSON and CSV export."""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .problem import ProblemError
from .vehicles import WHEELS

METRICS = ("success", "status", "message", "final_time", "effective_radius", "width",
           "steady_state_radius", "steady_state_lateral_acceleration", "steady_state_limited_by",
           "max_lateral_acceleration", "min_wheel_load", "limited_by", "iterations",
           "intervals", "build_time", "solve_time", "heading_change", "attempts")
"""Keys of ``Result.metrics()`` (units: s, m, m/s^2, N)."""

CSV_COLUMNS = ("t", "x", "y", "psi", "beta", "r", "delta", "delta_rate", "ay", "alpha_f",
               "alpha_r") + tuple(f"Fz_{w}" for w in WHEELS) + tuple(f"Fy_{w}" for w in WHEELS) \
    + tuple(f"D_{w}" for w in WHEELS)
"""Trajectory columns [SI]; D_* is the grip D(F_z) of each tyre, so |Fy|/D is its utilisation."""


@dataclass
class Result:
    """One model's optimal U-turn. Angles in rad, lengths in m, times in s, forces in N."""

    problem: str
    model: str
    success: bool
    status: str
    message: str
    final_time: float
    effective_radius: float            # (max y - min y) / 2
    width: float                       # max y - min y: the road the turn needs
    steady_state_radius: float         # V^2 / a_y,max of the model's own steady state
    steady_state_lateral_acceleration: float
    steady_state_limited_by: str
    max_lateral_acceleration: float
    min_wheel_load: float
    limited_by: str                    # grip | wheel_lift | steer_limit
    iterations: int
    intervals: int
    build_time: float
    solve_time: float
    heading_change: float              # the course-angle change the turn had to reach [rad]
    attempts: tuple = ("cold",)        # IPOPT option sets tried, in order (solver.OPTION_SETS)
    trajectory: dict = field(default_factory=dict, repr=False)
    mesh: dict = field(default_factory=dict, repr=False)  # t (N+1,) [s], delta_rate (N,) [rad/s]
    warm: dict = field(default_factory=dict, repr=False)  # primal/dual for warm starts
    refinement: dict | None = None     # mesh.refine history (JSON-ready); None: uniform mesh
    starts: dict | None = None         # starts.solve_starts spread (JSON-ready); None: one start

    @classmethod
    def failure(cls, problem: str, model: str, status: str, message: str,
                heading_change: float, **known) -> "Result":
        """A Result with no solution: every solution metric nan (``known`` fills the rest)."""
        nan = float("nan")
        values = dict(final_time=nan, effective_radius=nan, width=nan, steady_state_radius=nan,
                      steady_state_lateral_acceleration=nan, steady_state_limited_by="unknown",
                      max_lateral_acceleration=nan, min_wheel_load=nan, limited_by="unknown",
                      iterations=-1, intervals=0, build_time=nan, solve_time=nan,
                      attempts=())
        values.update(known)
        return cls(problem=problem, model=model, success=False, status=status, message=message,
                   heading_change=heading_change, **values)

    def metrics(self) -> dict:
        """JSON-ready metrics (non-finite floats become None)."""
        out = {}
        for key in METRICS:
            value = getattr(self, key)
            if isinstance(value, (float, np.floating)):
                value = float(value) if math.isfinite(value) else None
            elif isinstance(value, np.integer):
                value = int(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[key] = value
        for key in ("refinement", "starts"):  # only when that option was used
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        return out

    @property
    def course_angle(self) -> np.ndarray:
        """chi = psi + beta [rad], the paper's angular position."""
        return self.trajectory["psi"] + self.trajectory["beta"]

    def grip_utilisation(self) -> dict:
        """|F_y| / D(F_z) per tyre [-] (a lifted tyre, D = 0, reads 0)."""
        out = {}
        for w in WHEELS:
            D = self.trajectory[f"D_{w}"]
            Fy = np.abs(self.trajectory[f"Fy_{w}"])
            out[w] = np.divide(Fy, D, out=np.zeros_like(Fy), where=D > 1e-9)
        return out

    def write_csv(self, path: str | Path) -> None:
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_COLUMNS)
            columns = [self.trajectory[c] for c in CSV_COLUMNS]
            for row in zip(*columns):
                writer.writerow(f"{v:.10g}" for v in row)


def prepare_directory(out: Path) -> None:
    """Create the output directory ``out`` (and parents); a ProblemError for ``--out`` if it
    cannot be created or written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ProblemError("--out", str(out), f"cannot create the directory ({exc.strerror})",
                           "command line") from None
    if not os.access(out, os.W_OK):
        raise ProblemError("--out", str(out), "directory is not writable", "command line")


def radius_ratio(results: dict) -> float | None:
    """R_eff(four_wheel) / R_eff(bicycle) when both solved, else None."""
    b, f = results.get("bicycle"), results.get("four_wheel")
    if b is None or f is None or not (b.success and f.success):
        return None
    return f.effective_radius / b.effective_radius


def report(problem_name: str, results: dict, verifications: dict | None = None) -> dict:
    """The one JSON object the CLI prints and writes.

    ``verifications``: {model: verify.Verification}; each one is added to its model's
    metrics as ``"verification"`` (``Verification.as_dict()``).
    """
    out = {name: r.metrics() for name, r in results.items()}
    for name, v in (verifications or {}).items():
        out[name]["verification"] = v.as_dict()
    return {"problem": problem_name, "results": out, "radius_ratio": radius_ratio(results)}
