"""Mesh convergence: solve on a sequence of meshes (each graded like the problem's default),
each started from the previous solution interpolated onto the finer mesh, and estimate the observed order of convergence and
the Richardson-extrapolated limit of the final time and the effective radius.

For a quantity Q_N that behaves like Q + c h^p (h = T/N) on meshes refined by a constant
ratio q = N_{i+1}/N_i, three consecutive levels give

    p = log(|Q_{N/q} - Q_N| / |Q_N - Q_{qN}|) / log(q),
    Q_inf ~ Q_{qN} + (Q_{qN} - Q_N) / (q^p - 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import mesh, solver
from .problem import Problem, ProblemError

LEVELS = (20, 40, 80, 160, 320)
"""Default interval counts N (each twice the previous)."""

QUANTITIES = ("final_time", "effective_radius")


def check_levels(levels, source: str = "--intervals") -> tuple[int, ...]:
    """``levels`` as a tuple of ints if they are >= 2, strictly increasing, at least three and
    refined by one constant ratio; else a ProblemError."""
    try:
        out = tuple(int(n) for n in levels)
    except (TypeError, ValueError):
        raise ProblemError(source, levels, "must be a list of integers", "command line") from None
    if len(out) < 3 or any(n < 2 for n in out) or any(b <= a for a, b in zip(out, out[1:])):
        raise ProblemError(source, list(out), "must be at least three increasing integers >= 2",
                           "command line")
    ratios = [b / a for a, b in zip(out, out[1:])]
    if max(ratios) - min(ratios) > 1e-9 * max(ratios):
        raise ProblemError(source, list(out),
                           "must grow by one constant ratio (e.g. 20,40,80)", "command line")
    return out


def observed_order(coarse: float, medium: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order p from three levels refined by ``ratio``; nan if the differences vanish
    or do not shrink in one direction (no asymptotic behaviour to read)."""
    d1, d2 = medium - coarse, fine - medium
    if d1 == 0 or d2 == 0 or d1 * d2 < 0 or not (math.isfinite(d1) and math.isfinite(d2)):
        return math.nan
    return math.log(abs(d1 / d2)) / math.log(ratio)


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

    @property
    def success(self) -> bool:
        return all(level.success for level in self.levels)

    def as_dict(self) -> dict:
        def clean(v):
            if isinstance(v, float):
                return v if math.isfinite(v) else None
            if isinstance(v, list):
                return [clean(x) for x in v]
            return v
        return {"problem": self.problem, "model": self.model, "success": self.success,
                "levels": [{k: clean(v) for k, v in level.__dict__.items()}
                           for level in self.levels],
                "orders": {k: clean(v) for k, v in self.orders.items()},
                "extrapolated": {k: clean(v) for k, v in self.extrapolated.items()}}


def study(problem: Problem, model: str, levels=LEVELS, chained: bool = True) -> Study:
    """Solve ``model`` at every N of ``levels`` (graded like the problem's mesh), each from the
    previous solution interpolated onto the new mesh (the default guess for the first, or if the
    previous failed), and estimate orders and limits. A failed level is recorded, not raised.

    ``chained=False`` solves every level from the default guess instead: slower, but a chain
    can carry the solution onto another local optimum between levels (docs/validation.md §2).
    """
    levels = check_levels(levels, "levels")
    rows, previous = [], None
    for N in levels:
        initial = None
        if chained and previous is not None and previous.success:
            prev_tr = solver.transcription(problem, model, previous.intervals)
            initial = mesh.interpolator(mesh.Polynomial.of_result(prev_tr, previous))
        result = solver.solve_robust(problem, model, N, initial=initial)
        error = math.nan
        if result.success:
            tr = solver.transcription(problem, model, N)
            error = float(mesh.error_estimate(tr, result.warm["w"], result.warm["P"]).max())
        rows.append(Level(N, result.success, result.status, result.final_time,
                          result.effective_radius, result.iterations, result.solve_time,
                          result.build_time, error))
        previous = result
    out = Study(problem.name, model, rows)
    ratio = levels[1] / levels[0]
    for q in QUANTITIES:
        values = [getattr(level, q) if level.success else math.nan for level in rows]
        out.orders[q] = [observed_order(*values[i:i + 3], ratio) for i in range(len(values) - 2)]
        out.extrapolated[q] = richardson(values[-2], values[-1], out.orders[q][-1], ratio)
    return out


def table(studies: list[Study]) -> str:
    """Levels, orders and extrapolated limits of each study as a text table."""
    lines = []
    for s in studies:
        lines.append(f"problem: {s.problem}  model: {s.model}")
        lines.append(f"{'N':>6} {'status':>16} {'R_eff [m]':>12} {'T [s]':>12} {'iter':>6} "
                     f"{'solve [s]':>10} {'max defect':>11}")
        for level in s.levels:
            lines.append(f"{level.intervals:>6} {level.status[:16]:>16} "
                         f"{level.effective_radius:>12.6f} {level.final_time:>12.6f} "
                         f"{level.iterations:>6} {level.solve_time:>10.3f} {level.max_error:>11.2e}")
        for q, label, unit in (("effective_radius", "R_eff", "m"), ("final_time", "T", "s")):
            orders = ", ".join(f"{p:.2f}" for p in s.orders[q])
            lines.append(f"  {label}: observed orders {orders}; extrapolated "
                         f"{s.extrapolated[q]:.6f} {unit}")
        if not all(math.isfinite(p) and p > 0 for p in s.orders["final_time"]):
            lines.append("  note: the orders of T are not all positive: the levels may sit on "
                         "different local optima (docs/validation.md); compare with --cold")
        lines.append("")
    return "\n".join(lines).rstrip()


def plot(studies: list[Study], path) -> None:
    """PNG at ``path``: |Q_N - Q_extrapolated| against N (log-log) for T and R_eff of each
    study, with reference slopes 1 and 2, and the IPOPT solve time against N."""
    from matplotlib.figure import Figure  # matplotlib only when asked for; no pyplot state
    from matplotlib.ticker import NullFormatter

    from .plots import MODEL_COLOURS

    fig = Figure(figsize=(13, 4), layout="constrained")
    axes = fig.subplots(1, 3)
    for s in studies:
        colour = MODEL_COLOURS.get(s.model)
        N = np.array([level.intervals for level in s.levels], float)
        for ax, q in zip(axes[:2], QUANTITIES):
            values = np.array([getattr(level, q) for level in s.levels], float)
            limit = s.extrapolated[q] if math.isfinite(s.extrapolated[q]) else values[-1]
            err = np.abs(values - limit)
            keep = err > 0
            ax.loglog(N[keep], err[keep], "o-", color=colour, label=s.model)
        axes[2].loglog(N, [level.solve_time for level in s.levels], "o-", color=colour,
                       label=s.model)
    if studies:
        N = np.array([studies[0].levels[0].intervals, studies[0].levels[-1].intervals], float)
        for ax in axes[:2]:
            top = ax.get_ylim()[1]
            for p, style in ((1, ":"), (2, "--")):
                ax.loglog(N, top * (N / N[0]) ** -p, "k" + style, lw=0.8, label=f"slope -{p}")
    levels = sorted({level.intervals for s in studies for level in s.levels})
    for ax, title, unit in zip(axes, ("|T(N) - T extrapolated|", "|R_eff(N) - R_eff extrapolated|",
                                      "IPOPT solve time"), ("s", "m", "s")):
        ax.set_xticks(levels, [str(n) for n in levels])  # the levels, not log-minor labels
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(title)
        ax.set_xlabel("intervals N [-]")
        ax.set_ylabel(f"[{unit}]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"mesh convergence: {studies[0].problem}" if studies else "mesh convergence")
    fig.savefig(path, dpi=90, format="png")
