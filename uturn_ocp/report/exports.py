"""What a solve writes: the one JSON object of ``solve --json`` and ``result.json``, the
trajectory CSVs and the figures, each file written whole (``output``)."""
from __future__ import annotations

import csv
import io
from pathlib import Path

from ..analysis.results import radius_ratio, ratios
from ..output import dumps, write_run


def report(problem_name: str, results: dict, verifications: dict | None = None,
           overrides: dict | None = None) -> dict:
    """The one JSON object the command line prints and writes: ``{"problem": NAME,
    "overrides": {key: value}, "results": {model: metrics}, "radius_ratio": R,
    "ratios": {model: ...}, "trajectory_columns": {model: {column: unit}}}`` (``radius_ratio``
    the four-wheel over the bicycle R_eff; ``ratios`` each further model's R_eff and T over
    the bicycle's and the four-wheel model's, ``analysis.results.ratios``; the columns of the
    trajectory CSVs).

    ``verifications``: {model: analysis.verify.Verification}; each one is added to its
    model's metrics as ``"verification"``. ``overrides``: the values changed from the file.
    """
    out = {name: r.metrics() for name, r in results.items()}
    for name, v in (verifications or {}).items():
        out[name]["verification"] = v.as_dict()
    return {"problem": problem_name, "overrides": dict(overrides or {}), "results": out,
            "radius_ratio": radius_ratio(results), "ratios": ratios(results),
            "trajectory_columns": {name: r.units for name, r in results.items() if r.units}}


def trajectory_csv(result) -> str:
    """The trajectory of ``result`` as CSV text: a column per named series, in the model's
    layout order (t, states, controls, algebraics, outputs) [SI]; D_* is the grip D(F_z) of
    each tyre, so |Fy|/D is its utilisation."""
    columns = list(result.trajectory)
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer)
    writer.writerow(columns)
    for row in zip(*(result.trajectory[c] for c in columns)):
        writer.writerow(f"{v:.10g}" for v in row)
    return buffer.getvalue()


def write_solve(out: Path, summary: dict, results: dict, plot: bool) -> list[Path]:
    """``result.json``, ``trajectory_<model>.csv`` per solved model and (``plot``) the
    figures into the existing directory ``out``, all of them or none, with the manifest that
    replaces the previous run's files (``output.write_run``); returns the paths written."""
    files = {out / "result.json": (dumps(summary) + "\n").encode()}
    for name, result in results.items():
        if result.trajectory:
            files[out / f"trajectory_{name}.csv"] = trajectory_csv(result).encode()
    if plot:
        from . import plots  # matplotlib only when asked for
        files.update({out / name: png for name, png in plots.pngs(results).items()})
    return write_run(out, files, "solve")


def write_convergence(out: Path, summary: dict, studies: list, plot: bool) -> list[Path]:
    """``convergence.json`` and (``plot``) ``convergence.png`` into ``out``, both or none
    (``output.write_run``)."""
    files = {out / "convergence.json": (dumps(summary) + "\n").encode()}
    if plot:
        from . import plots
        files[out / "convergence.png"] = plots.png(plots.convergence_figure(studies), dpi=110)
    return write_run(out, files, "convergence")
