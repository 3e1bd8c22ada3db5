"""Mesh convergence: solve on a sequence of meshes (each graded like the problem's default),
each started from the previous solution interpolated onto the finer mesh, and estimate the
observed order of convergence and the Richardson-extrapolated limit of the final time and the
effective radius.

For a quantity Q_N that behaves like Q + c h^p (h = T/N) on meshes refined by a constant
ratio q = N_{i+1}/N_i, three consecutive levels give

    p = log(|Q_{N/q} - Q_N| / |Q_N - Q_{qN}|) / log(q),
    Q_inf ~ Q_{qN} + (Q_{qN} - Q_N) / (q^p - 1).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from ..config.errors import ArgumentError, ProblemError
from ..config.loader import override
from ..config.schema import Problem
from ..solve.nlp import check_resources
from ..solve.strategies import DEFAULT_STARTS, solve_starts
from ..transcription import Structure, error_estimate

LEVELS = (20, 40, 80, 160, 320)
"""Default interval counts N (each twice the previous)."""

QUANTITIES = ("final_time", "effective_radius")
MESH_INDEPENDENT = 1e-8
"""A quantity whose levels all agree to this relative difference does not depend on the mesh
(its differences are the solver's tolerance, 4e-9 on the skidpad: no order to observe) [-]."""


def check_levels(levels, problem: Problem | None = None, models=()) -> tuple[int, ...]:
    """``levels`` as a tuple of ints if they are >= 2, strictly increasing, at least three and
    refined by one constant ratio; else an ArgumentError. With a ``problem``, every level
    must also be an interval count ``solve -N`` accepts for it (the schema's bound on
    ``transcription.intervals``, and the finest mesh of every model must fit in memory and
    build within ``solver.max_wall_time``: ``solve.nlp.check_resources``), so a study that
    could not finish is refused before its first solve."""
    try:
        out = tuple(int(n) for n in levels)
    except (TypeError, ValueError):
        raise ArgumentError("levels", levels, "must be a list of integers") from None
    if len(out) < 3 or any(n < 2 for n in out) or any(b <= a for a, b in zip(out, out[1:])):
        raise ArgumentError("levels", list(out), "must be at least three increasing integers >= 2")
    ratios = [b / a for a, b in zip(out, out[1:])]
    if max(ratios) - min(ratios) > 1e-9 * max(ratios):
        raise ArgumentError("levels", list(out), "must grow by one constant ratio (e.g. 20,40,80)")
    if problem is not None:
        try:
            override(problem, {"transcription.intervals": out[-1]}, "levels")
            for model in models:
                check_resources(Structure.of(problem, model, out[-1]),
                                problem.solver.max_wall_time)
        except ProblemError as exc:
            raise ArgumentError("levels", out[-1], exc.allowed) from None
    return out


def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order p from three levels refined by ``ratio``; nan if the differences vanish
    or do not shrink in one direction (no asymptotic behaviour to read)."""
    d1, d2 = medium - coarse, fine - medium
    if d1 == 0 or d2 == 0 or d1 * d2 < 0 or not (math.isfinite(d1) and math.isfinite(d2)):
        return math.nan
    return math.log(abs(d1 / d2)) / math.log(ratio)


def why_no_order(coarse: float, medium: float, fine: float) -> str:
    """Why three levels give no usable order (:func:`observed_order` nan or <= 0), in words;
    '' when they give one."""
    d1, d2 = medium - coarse, fine - medium
    if not all(math.isfinite(v) for v in (coarse, medium, fine)):
        return "a level did not solve"
    if d1 == 0 or d2 == 0:
        return "two levels are equal"
    if d1 * d2 < 0:
        return (f"the differences change sign ({d1:+.2e}, {d2:+.2e}): not monotone, e.g. a "
                "branch change between local optima")
    if abs(d2) >= abs(d1):
        return f"the differences grow ({d1:+.2e}, {d2:+.2e}): not yet asymptotic"
    return ""


def richardson(medium: float, fine: float, order: float, ratio: float = 2.0) -> float:
    """Richardson-extrapolated limit from the two finest levels and the order p; nan without
    a usable order (p <= 0 or nan)."""
    if not (math.isfinite(order) and order > 0):
        return math.nan
    return fine + (fine - medium) / (ratio ** order - 1)


@dataclass(frozen=True)
class Level:
    """One mesh of the study: N, whether it solved, T [s], R_eff [m], IPOPT iterations,
    solve and build time [s], and the largest error estimate (``mesh.error_estimate``) [-]."""

    intervals: int
    success: bool
    status: str
    final_time: float
    effective_radius: float
    iterations: int
    solve_time: float
    build_time: float
    max_error: float


@dataclass
class Study:
    """A convergence study of one model: the levels, the observed orders of each quantity
    (one per three consecutive levels) and the extrapolated limits (from the last order)."""

    problem: str
    model: str
    levels: list[Level]
    orders: dict = field(default_factory=dict)          # quantity -> [p, ...]
    extrapolated: dict = field(default_factory=dict)    # quantity -> Q_inf
    no_order: dict = field(default_factory=dict)        # quantity -> [reason or '', ...]
    """Why each triple of levels gives no usable order (:func:`why_no_order`; '' where it
    does), one entry per order."""
    mesh_independent: tuple = ()
    """Quantities equal on every level to MESH_INDEPENDENT (no order to observe; the limit is
    the finest value): the skidpad's steady circle is a polynomial of every degree."""

    @property
    def success(self) -> bool:
        return all(level.success for level in self.levels)

    @property
    def quantities(self) -> tuple:
        """The QUANTITIES this study's manoeuvre defines (a free-speed run has no R_eff)."""
        return tuple(q for q in QUANTITIES
                     if any(math.isfinite(getattr(level, q)) for level in self.levels))

    def as_dict(self) -> dict:
        """Plain values (nan stays nan: ``report.exports`` writes JSON)."""
        return {"problem": self.problem, "model": self.model, "success": self.success,
                "levels": [asdict(level) for level in self.levels],
                "orders": dict(self.orders), "extrapolated": dict(self.extrapolated),
                "no_order": dict(self.no_order),
                "mesh_independent": list(self.mesh_independent)}


def study(problem: Problem, model: str, levels=LEVELS, chained: bool = True) -> Study:
    """Solve ``model`` at every N of ``levels`` (graded like the problem's mesh) with the
    default strategy (``solve_starts``: the circle and the exit start) and, chained, also from
    the previous level's solution interpolated onto the new mesh, keeping the better: so every
    level is on the best branch found, and the orders compare like with like. A failed level
    is recorded, not raised. ``chained=False`` solves every level with the default strategy
    alone.
    """
    levels = check_levels(levels)
    rows, previous = [], None
    for N in levels:
        moved = previous.polynomial().start() if chained and previous is not None \
            and previous.success else None
        result = solve_starts(problem, model, DEFAULT_STARTS, N, previous=moved)
        error, radius = math.nan, math.nan
        if result.success:
            error = float(error_estimate(result.transcription, result.w, result.P).max())
        if result.has_point:
            radius = result.metrics().get("effective_radius", math.nan)
        rows.append(Level(N, result.success, result.status, result.final_time, radius,
                          result.iterations, result.solve_time, result.build_time, error))
        previous = result
    out = Study(problem.name, model, rows)
    ratio = levels[1] / levels[0]
    for q in QUANTITIES:
        values = [getattr(level, q) if level.success else math.nan for level in rows]
        out.orders[q] = [observed_order(*values[i:i + 3], ratio) for i in range(len(values) - 2)]
        out.no_order[q] = [why_no_order(*values[i:i + 3]) for i in range(len(values) - 2)]
        out.extrapolated[q] = richardson(values[-2], values[-1], out.orders[q][-1], ratio)
        if all(math.isfinite(v) for v in values) and \
                max(values) - min(values) <= MESH_INDEPENDENT * max(abs(v) for v in values):
            out.mesh_independent += (q,)
            out.extrapolated[q] = values[-1]
    return out
