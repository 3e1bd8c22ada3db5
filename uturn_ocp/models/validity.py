"""Whether a schema-valid problem describes a car the models can drive.

The schema (``config``) checks types and ranges key by key; what needs the models' physics is
checked here: a grip curve that is not positive, increasing and concave over the loads the car
can reach in its manoeuvre (0 < F_z <= ``max_wheel_load``, which the manoeuvre gives). Such an error
involves several keys (the car's mass and weight split set the loads, the grip keys the
curve): it names the one the user changed (an override) if any, says what that key must be
for the rest to hold, and lists the others with their values.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..config.errors import ProblemError
from ..config.schema import LinearLoadSensitivity, Problem, value_at
from .blocks import G
from .tyres import ConcaveTable, linear_load_sensitivity

LOAD_KEYS = ("vehicle.mass", "vehicle.weight_front")
"""The keys that set the largest wheel load."""


def check(problem: Problem, max_wheel_load: float, source: str = "<problem>",
          overrides: Mapping[str, Any] | None = None,
          override_source: str = "<override>") -> Problem:
    """``problem`` itself if its grip curve is usable up to ``max_wheel_load`` [N], the
    largest load a tyre reaches in its manoeuvre (``manoeuvre.max_wheel_load``); else a
    ProblemError naming the key to change (an overridden one first, from
    ``override_source``), the value and the bound, and the other keys involved."""
    changed = list(overrides or ())
    try:
        _check_combined(problem)
        _check_grip(problem, changed, max_wheel_load)
    except ProblemError as exc:
        blamed = exc.path in changed
        raise exc.with_source(override_source if blamed else source) from None
    return problem


def _check_combined(problem: Problem) -> None:
    """The combined-slip magic formula weights the magic formula's pure-slip forces."""
    tyre = problem.tyre
    if tyre.combined.type == "magic_formula" and tyre.law.type != "magic_formula":
        raise ProblemError("tyre.combined.type", tyre.combined.type,
                           f"needs tyre.law.type 'magic_formula' (got {tyre.law.type!r}); use "
                           "'ellipse' with this law")


def _context(problem: Problem, keys, skip: str) -> str:
    parts = [f"{k} = {value_at(problem, k):.6g}" for k in keys if k != skip]
    return ", ".join(parts)


def _check_grip(problem: Problem, changed: list[str], fz_max: float) -> None:
    grip = problem.tyre.grip
    if isinstance(grip, LinearLoadSensitivity):
        _check_linear(problem, grip, fz_max, changed)
        return
    reach = (f"up to {fz_max:.0f} N, the largest wheel load this car can reach "
             f"({_context(problem, LOAD_KEYS, '')})")
    fz, d_points = np.asarray(grip.fz), np.asarray(grip.fy_max)
    if fz.size != d_points.size:
        raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                           f"must have as many points as tyre.grip.fz ({fz.size})")
    if np.any(np.diff(fz) <= 0) or fz[0] < 0:
        raise ProblemError("tyre.grip.fz", grip.fz, "must be >= 0 and strictly increasing [N]")
    if np.any(np.diff(d_points) <= 0):
        raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                           "must increase strictly with load (a monotone grip curve)")
    table = ConcaveTable.fit(fz, d_points)
    if not table.is_concave():
        raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                           "must be concave in load (each slope no steeper than the one before)")
    loads = np.linspace(fz_max * 1e-3, fz_max, 400)
    if np.min(table.numeric(loads)) <= 0 or np.min(table.slope(loads)) <= 0:
        key = next((k for k in changed if k in LOAD_KEYS), "tyre.grip.fy_max")
        value = value_at(problem, key) if key in LOAD_KEYS else grip.fy_max
        raise ProblemError(key, value, f"must give a positive, increasing D(F_z) {reach} "
                           "from the grip table tyre.grip")


def _check_linear(problem: Problem, grip: LinearLoadSensitivity, fz_max: float,
                  changed: list[str]) -> None:
    """D(F) = F (mu + k (F - F_n)/F_n) > 0 on (0, F_max] iff mu + k (F_max - F_n)/F_n > 0
    (k <= 0 makes D/F non-increasing); each key's bound follows in closed form."""
    mu, k, Fn = grip.mu_nom, grip.k_mu, grip.fz_nom
    if linear_load_sensitivity(fz_max, mu, k, Fn) > 0:
        return
    keys = ("tyre.grip.k_mu", "tyre.grip.mu_nom", "tyre.grip.fz_nom") + LOAD_KEYS
    key = next((c for c in changed if c in keys), "tyre.grip.k_mu")
    F_zero = Fn * (1 - mu / k)  # D(F) > 0 below this load (k < 0 here)
    wf, mg = problem.vehicle.weight_front, problem.vehicle.mass * G
    share = F_zero / mg  # the largest share of m g one tyre may carry
    split = (f"between {1 - share:.4g} and {share:.4g}" if share > 0.5 else
             f"impossible to choose (a 50/50 split still puts {mg / 2:.0f} N on a tyre)")
    bounds = {
        "tyre.grip.k_mu": f"> {-mu * Fn / (fz_max - Fn):.4g}",
        "tyre.grip.mu_nom": f"> {-k * (fz_max - Fn) / Fn:.4g}",
        "tyre.grip.fz_nom": f"> {-k * fz_max / (mu - k):.4g} N",
        "vehicle.mass": f"< {F_zero / (max(wf, 1 - wf) * G):.4g} kg",
        "vehicle.weight_front": split,
    }
    raise ProblemError(key, value_at(problem, key),
                       f"must be {bounds[key]} so that the grip D(F_z) stays positive up to "
                       f"the largest wheel load, {fz_max:.0f} N (with {_context(problem, keys, key)})")
