"""The human-readable tables: models side by side for ``solve``, the multistart and
refinement lines, and the ``convergence`` levels."""
from __future__ import annotations

import math
from typing import Callable

from ..models import PAIR, G
from ..analysis.results import ratios
from ..models.registry import FREE_PAIR

NO_VALUE = "—"
"""The cell of a value that does not exist (None or nan): no braking, a failed level."""


def number(value, spec: str = ".4f") -> str:
    """``value`` formatted by ``spec``; :data:`NO_VALUE` for None or nan; a value that rounds
    to zero without its sign (``0.0``, not ``-0.0``)."""
    try:
        if value is None or math.isnan(value):
            return NO_VALUE
    except TypeError:  # not a number: formatted as it is
        pass
    text = format(value, spec)
    if text.startswith("-") and float(text) == 0:
        text = text[1:]
    return text


PEAK_ROW = ("peak lateral accel.", "g", lambda r: number(r.max_lateral_acceleration / G))
TAIL_ROWS = (
    ("min wheel load", "N", lambda r: number(r.min_wheel_load, ".1f")),
    ("limited by", "", lambda r: r.limited_by),
    ("iterations", "", lambda r: str(r.iterations)),
    ("build time", "s", lambda r: number(r.build_time, ".3f")),
    ("solve time", "s", lambda r: number(r.solve_time, ".3f")),
)
"""The last rows of both tables (U-turn and free speed): the limit and the solver's costs."""

ROWS = (
    ("status", "", lambda r: r.status),
    ("effective radius R_eff", "m", lambda r: number(r.effective_radius)),
    ("steady-state radius", "m", lambda r: number(r.steady_state_radius)),
    ("CG path width 2 R_eff", "m", lambda r: number(r.width)),
    ("final time", "s", lambda r: number(r.final_time)),
    PEAK_ROW,
    ("steady-state lat. accel.", "g", lambda r: number(r.steady_state_lateral_acceleration / G)),
    *TAIL_ROWS,
)
"""One row per metric of a constant-speed U-turn ``Result``: label, unit, cell text."""


def _extra(key: str, scale: float = 1.0, digits: int = 4) -> Callable:
    def cell(r) -> str:
        value = r.extra.get(key, math.nan)
        return number(None if value is None else value * scale, f".{digits}f")
    return cell


FREE_ROWS = (
    ("status", "", lambda r: r.status),
    ("final time", "s", lambda r: number(r.final_time)),
    ("entry speed", "m/s", _extra("entry_speed", digits=3)),
    ("min speed", "m/s", _extra("min_speed", digits=3)),
    ("  at distance", "m", _extra("distance_of_min_speed", digits=2)),
    ("exit speed", "m/s", _extra("exit_speed", digits=3)),
    ("braking starts at", "m", _extra("braking_start", digits=2)),
    ("  (arc starts at)", "m", _extra("arc_start", digits=2)),
    ("trail-braking overlap", "s", _extra("trail_braking_time", digits=3)),
    ("peak combined grip use", "-", _extra("peak_grip_use", digits=4)),
    PEAK_ROW,
    *TAIL_ROWS,
)
"""The rows of a free-speed ``Result`` (hairpin, skidpad, acceleration); ``extra`` holds the
manoeuvre's own metrics (``ocp.free_speed.FreeSpeed.metrics``)."""


def rows_of(results: dict) -> tuple:
    """The rows for these results: free-speed rows if any is a free-speed manoeuvre."""
    return FREE_ROWS if any(r.free_speed for r in results.values()) else ROWS

VERIFY_HEAD = (
    ("verification", "", lambda v: v.status),
    ("re-int. max position dev.", "m", lambda v: number(v.max_position_deviation, ".3e")),
    ("re-int. max heading dev.", "rad", lambda v: number(v.max_heading_deviation, ".3e")),
)
"""The first verification rows of both tables."""
VERIFY_ROWS = (
    *VERIFY_HEAD,
    ("re-int. final course err.", "rad", lambda v: number(v.final_course_angle_error, ".3e")),
    ("slip excess between nodes", "rad", lambda v: number(v.violation('slip'), ".2e")),
    ("load excess between nodes", "N", lambda v: number(v.violation('wheel_load'), ".2e")),
)
"""Rows added by ``solve --verify`` (``analysis.verify.Verification``; nan: not measured)."""
FREE_VERIFY_ROWS = (
    *VERIFY_HEAD,
    ("re-int. max time dev.", "s", lambda v: f"{v.max_time_deviation:.3e}"),
    ("slip excess between nodes", "rad", lambda v: f"{v.violation('slip'):.2e}"),
    ("ellipse excess between nodes", "-", lambda v: f"{v.violation('ellipse'):.2e}"),
    ("load excess between nodes", "N", lambda v: f"{v.violation('wheel_load'):.2e}"),
)
"""The verification rows of a free-speed run (heading relative to the road, time a state)."""


def solve_table(name: str, results: dict, ratio: float | None,
                verifications: dict | None = None, overrides: dict | None = None) -> str:
    """Models side by side, one metric a row (then the verification rows, if any), then the
    four-wheel/bicycle radius ratio; the header says which values were overridden."""
    names = list(results)
    rows_here = rows_of(results)
    verify_rows = FREE_VERIFY_ROWS if rows_here is FREE_ROWS else VERIFY_ROWS
    label_w = max(len(f"{label} [{unit}]") for label, unit, _ in rows_here + verify_rows)
    col_w = max(14, *(len(n) for n in names))
    title = f"problem: {name}"
    if overrides:
        changed = ", ".join(f"{k}={v!r}" for k, v in overrides.items())
        title += f" (+{len(overrides)} override{'s' * (len(overrides) > 1)}: {changed})"
    lines = [title, f"{'':<{label_w}}" + "".join(f"  {n:>{col_w}}" for n in names)]
    sections = [(rows_here, results)] + ([(verify_rows, verifications)] if verifications
                                         else [])
    for rows, source in sections:
        for label, unit, cell in rows:
            text = f"{label} [{unit}]" if unit else label
            lines.append(f"{text:<{label_w}}" + "".join(
                f"  {cell(source[n]) if n in source else '-':>{col_w}}" for n in names))
    if ratio is not None:
        lines.append(f"\nfour-wheel / bicycle radius ratio: {ratio:.4f}")
    b, f = (results.get(n) for n in FREE_PAIR)
    if b is not None and f is not None and b.success and f.success:
        lines.append(f"\nfour-wheel / bicycle time ratio: {f.final_time / b.final_time:.4f} "
                     f"(the four-wheel model is {f.final_time - b.final_time:+.3f} s)")
    for model, entry in ratios(results).items():
        parts = [f"{what} {entry[f'{what}_to_{to}']:.4f} to the {to.replace('_', '-')}"
                 for what in ("radius", "time") for to in ("bicycle", "four_wheel")
                 if entry[f"{what}_to_{to}"] is not None]
        if parts:
            lines.append(f"{model}: " + ", ".join(parts))
    return "\n".join(lines)


def mesh_steps(refinement: dict) -> str:
    """The meshes of a refinement or placement, step after step: ``40 -> 56 -> 56 held``."""
    return " -> ".join(f"{st['intervals']}" + (" held" if st["how"] == "hold" else "")
                       for st in refinement["steps"])


def extras_table(results: dict) -> str:
    """Lines for the multi-start spread and the refinement history, when they were run
    (empty otherwise)."""
    lines = []
    for name, r in results.items():
        if r.starts is not None and r.starts["count"] > 1:
            s = r.starts
            lines.append(f"{name}: {s['successes']}/{s['count']} starts solved, best "
                         f"'{s['best']}', {s['distinct_optima']} distinct optima")
            if s["final_time"] is not None:
                R = s["effective_radius"]
                size = "" if math.isnan(R[0]) else f", R_eff {R[0]:.4f} .. {R[1]:.4f} m"
                lines.append(f"  final time {s['final_time'][0]:.4f} .. "
                             f"{s['final_time'][1]:.4f} s{size}")
        if r.refinement is not None:
            f = r.refinement
            steps = mesh_steps(f)
            last = f["steps"][-1]
            iterations = " + ".join(f"{st['iterations']}" for st in f["steps"])
            if f.get("kind", "").startswith("placement"):
                dynamics = f["tolerance"] is not None  # the re-integration drifted
                head = (f"{name}: mesh placed on the path limits"
                        + (f" and, as the re-integration drifted, on the defect (tol "
                           f"{f['tolerance']:.0e})" if dynamics else "")
                        + f" ({'kept' if f['converged'] else 'NOT kept'} between the points "
                        f"to {f['limit_tolerance']:.0e}): ")
                defect = f"max defect {last['max_error']:.2e}, " if dynamics else ""
            else:
                head = (f"{name}: refinement {'converged' if f['converged'] else 'NOT converged'}"
                        f" (tol {f['tolerance']:.1e}, limits {f['limit_tolerance']:.0e}): ")
                defect = f"max defect {last['max_error']:.2e}, "
            held = f.get("held")
            hold = (f" (the limits tightened at the points by up to {held['max_backoff']:.1e} "
                    f"in {held['intervals']} intervals)" if held else "")
            lines.append(f"{head}intervals {steps}{hold}, {defect}largest limit excess between "
                         f"the points {last['max_limit_excess']:.2e}; iterations {iterations}; "
                         f"{f['total_solve_time']:.1f} s of solving over the steps"
                         + (f"; stopped before {f['stopped']}" if f.get("stopped") else ""))
    return "".join(f"{line}\n" for line in ([""] + lines if lines else []))


def warnings(results: dict) -> list[str]:
    """One line per result that used data outside its range (a grip table left by the
    loads)."""
    lines = []
    for name, r in results.items():
        if r.grip_table is not None and r.grip_table["left"]:
            lo, hi = r.grip_table["range"]
            where = ", ".join(f"{w} {v['min_load']:.0f}..{v['max_load']:.0f} N "
                              f"({v['seconds_outside']:.2f} s outside)"
                              for w, v in r.grip_table["wheels"].items()
                              if v["min_load"] < lo or v["max_load"] > hi)
            lines.append(f"{name}: warning: the wheel loads leave the grip table "
                         f"[{lo:.0f}, {hi:.0f}] N: {where}; D(F_z) is extrapolated there")
    return lines


def disagreements(results: dict) -> list[str]:
    """One line per result whose start points reached different optima: what each found
    and which was kept (printed, never hidden); why that is expected is said once, on the
    first line."""
    lines = []
    for name, r in results.items():
        s = r.starts
        if s is None or s["agreed"] or s["successes"] < 2:
            continue
        found = ", ".join(f"{run['start']} {run['final_time']:.4f} s"
                          for run in s["runs"] if run.get("success"))
        lines.append(f"{name}: the start points reached {s['distinct_optima']} distinct "
                     f"optima ({found}); kept the fastest, '{s['best']}'"
                     + ("" if lines else " (this is why several starts are solved: a "
                        "minimum-time turn has local optima, docs/validation.md §4)"))
    return lines


def convergence_table(studies: list) -> str:
    """Levels, orders and extrapolated limits of each ``analysis.convergence.Study``."""
    lines = []
    for s in studies:
        lines.append(f"problem: {s.problem}  model: {s.model}")
        lines.append(f"{'N':>6} {'status':>16} {'R_eff [m]':>12} {'T [s]':>12} {'iter':>6} "
                     f"{'solve [s]':>10} {'max defect':>11}")
        for level in s.levels:
            radius = number(level.effective_radius if "effective_radius" in s.quantities
                            else None, ".6f")
            lines.append(f"{level.intervals:>6} {level.status[:16]:>16} "
                         f"{radius:>12} {number(level.final_time, '.6f'):>12} "
                         f"{level.iterations:>6} {number(level.solve_time, '.3f'):>10} "
                         f"{number(level.max_error, '.2e'):>11}")
        for q, label, unit in (("effective_radius", "R_eff", "m"), ("final_time", "T", "s")):
            if q not in s.quantities:
                continue
            if q in s.mesh_independent:
                lines.append(f"  {label}: the same on every mesh ({s.extrapolated[q]:.6f} {unit}, "
                             "to the solver's tolerance): no order to observe")
                continue
            orders = ", ".join(number(p, ".2f") for p in s.orders[q])
            levels = [level.intervals for level in s.levels]
            why = [f"N = {levels[i]}, {levels[i + 1]}, {levels[i + 2]}: {reason}"
                   for i, reason in enumerate(s.no_order.get(q, [])) if reason]
            extrapolated = number(s.extrapolated[q], ".6f")
            lines.append(f"  {label}: observed orders {orders}; extrapolated "
                         + (f"{extrapolated} {unit}" if extrapolated != NO_VALUE else
                            f"{NO_VALUE} (no usable order from the finest levels)"))
            lines.extend(f"    no order at {line}" for line in why)
        if "final_time" not in s.mesh_independent and \
                not all(math.isfinite(p) and p > 0 for p in s.orders["final_time"]):
            lines.append("  note: the orders of T are not all positive: the levels may sit on "
                         "different local optima (docs/validation.md); compare with --cold")
        lines.append("")
    return "\n".join(lines).rstrip()


SENSITIVITY_ROWS = 12
"""Rows of the sensitivity table per model (the JSON has every value)."""
PAPER_KEYS = ("vehicle.cg_height", "vehicle.track_front", "vehicle.track_rear",
              "vehicle.load_transfer_front", "tyre.grip.k_mu")
"""The values behind the paper's effect: their four-wheel minus bicycle radius derivative."""


def _num(v, fmt: str = "{:+.4e}") -> str:
    return "-" if v is None else fmt.format(v)


def sensitivity_table(results: dict) -> str:
    """Per model with ``Result.sensitivities``: the values with the largest elasticity of
    R_eff (of T where there is no R_eff), their derivatives and elasticities, the checks; then
    the four-wheel minus bicycle radius derivatives of :data:`PAPER_KEYS` (empty without
    sensitivities)."""
    lines = []
    for name, r in results.items():
        s = r.sensitivities
        if s is None:
            continue
        outputs = s.outputs
        lead = "effective_radius" if "effective_radius" in outputs else "final_time"
        ranked = s.ranked(lead)
        shown = ranked[:SENSITIVITY_ROWS] + [d for d in ranked[SENSITIVITY_ROWS:] if d.note]
        labels = {"final_time": "T", "effective_radius": "R_eff", "width": "W"}
        heads = [o for o in outputs if o != "width"]
        lines.append(f"\n{name}: sensitivities, by |elasticity of {labels[lead]}| "
                     f"({len(shown)} of {len(ranked)} values; all in --json)")
        lines.append(f"  {'key':<30} {'value':>10} {'unit':<8}" + "".join(
            f" {'d' + labels[o] + '/dp':>12}" for o in heads) + "".join(
            f" {'e(' + labels[o] + ')':>9}" for o in heads))
        for d in shown:
            lines.append(f"  {d.key:<30} {d.value:>10.4g} {d.unit:<8}" + "".join(
                f" {_num(d.derivatives[o]):>12}" for o in heads) + "".join(
                f" {_num(d.elasticities[o], '{:+.4f}'):>9}" for o in heads)
                + (f"  ({d.note})" if d.note else ""))
        c = s.checks
        lines.append(f"  checks: envelope dJ/dp {c['envelope_residual']:.1e}, KKT residual "
                     f"{c['kkt_residual']:.1e}, {c['weakly_active']} weakly active rows; "
                     f"{c['time']:.2f} s")
        if s.note:
            lines.append(f"  note: {s.note}")
    b, f = (results.get(n) for n in PAIR)
    if b is not None and f is not None and b.sensitivities and f.sensitivities:
        lines.append("\nfour-wheel minus bicycle, d(R_eff)/dp (the paper's effect):")
        for key in PAPER_KEYS:
            db, df = (x.sensitivities.entries.get(key) for x in (b, f))
            if db is None or df is None:
                continue
            rb, rf = db.derivatives["effective_radius"], df.derivatives["effective_radius"]
            diff = None if rb is None or rf is None else rf - rb
            lines.append(f"  {key:<30} {_num(diff)} {'m/' + df.unit}")
    return "".join(f"{line}\n" for line in lines)
