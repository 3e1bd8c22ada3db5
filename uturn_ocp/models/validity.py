"""Whether a schema-valid problem describes a car the models can drive.

The schema (``config``) checks types and ranges key by key; what needs the models' physics is
checked here: a combined-slip model with a lateral law it cannot weight, a suspension that
does not hold the car up (``suspension.check``), and a grip curve
that is not positive, increasing and concave over the loads the car can reach in its
manoeuvre (0 < F_z <= ``max_wheel_load``, which the manoeuvre gives; each curve checks
itself, ``GripCurve.check``). Such an error involves several keys (the car's mass and weight
split set the loads, the grip keys the curve): it names the one the user changed (an
override) if any, says what that key must be for the rest to hold, and lists the others with
their values.
"""
from __future__ import annotations

from typing import Any, Mapping

from ..config.errors import ProblemError
from ..config.schema import Problem
from . import suspension
from .tyres import COMBINED, TyreModel, check_parts, relaxation


def check(problem: Problem, max_wheel_load: float, source: str = "<problem>",
          overrides: Mapping[str, Any] | None = None,
          override_source: str = "<override>") -> Problem:
    """``problem`` itself if its grip curve is usable up to ``max_wheel_load`` [N], the
    largest load a tyre reaches in its manoeuvre (``manoeuvre.max_wheel_load``); else a
    ProblemError naming the key to change (an overridden one first, from
    ``override_source``), the value and the bound, and the other keys involved."""
    changed = list(overrides or ())
    try:
        check_parts(problem)
        relaxation.check(problem)
        _check_combined(problem)
        suspension.check(problem, changed)
        TyreModel.of(problem.tyre).grip_curve.check(problem, max_wheel_load, changed)
    except ProblemError as exc:
        blamed = exc.path in changed
        raise exc.with_source(override_source if blamed else source) from None
    return problem


def _check_combined(problem: Problem) -> None:
    """The combined-slip model takes the lateral force law (``CombinedModel.lateral_laws``:
    the combined-slip magic formula weights the magic formula's pure-slip forces)."""
    tyre = problem.tyre
    combined = COMBINED[tyre.combined.type]
    if combined.takes(tyre.law.type):
        return
    laws = " or ".join(repr(law) for law in combined.lateral_laws)
    others = " or ".join(repr(name) for name, c in COMBINED.items() if c.takes(tyre.law.type))
    raise ProblemError("tyre.combined.type", tyre.combined.type,
                       f"needs tyre.law.type {laws} (got {tyre.law.type!r}); use {others} "
                       "with this law")
