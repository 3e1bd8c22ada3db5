"""What a sweep keeps in its directory, and how it is read back to resume exactly.

``sweep.csv``: one row a point and model, appended, flushed and synced as it arrives (a row cut
short by a crash is solved again on resume). ``warm/<model>_chain<c>.npz``: the latest solved
state of each continuation chain (primal, dual and the NLP parameters by name), replaced
atomically. ``sweep.json``: the definition, and when the sweep ends its summary.
"""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..analysis.results import Result
from ..config.errors import ArgumentError
from ..config.schema import unit_of
from ..models.layout import Layout
from ..output import OutputError, jsonable, write_bytes, write_json

CSV_NAME, JSON_NAME, WARM_DIR = "sweep.csv", "sweep.json", "warm"
RESULT_UNITS = {"model": "-", "success": "-", "status": "-", "message": "-",
                "effective_radius": "m", "width": "m", "final_time": "s",
                "steady_state_radius": "m", "steady_state_limited_by": "-",
                "max_lateral_acceleration": "m/s^2", "min_wheel_load": "N", "limited_by": "-",
                "iterations": "-", "attempts": "-", "solve_time": "s", "source": "-",
                "optima": "-", "candidates": "s"}
"""The CSV columns after the point index and the swept values, with their SI units (written
into sweep.json beside the CSV)."""
RESULT_COLUMNS = tuple(RESULT_UNITS)
WORKER_ERROR = "worker_error"
"""Status of a point whose worker raised or died; ``resume`` solves such points again."""
TIMING_COLUMNS = ("solve_time",)
"""Columns that measure this machine, not the design (they differ between identical runs)."""


def row_of(index: int, keys: Sequence[str], values: Sequence, result, source: str,
           optima: int, candidates: dict) -> dict:
    """The CSV row of point ``index`` (swept ``values`` of ``keys``): its best Result, where
    that came from (``source``: cold:<start>, up, down), how many distinct optima the
    candidates reached and each candidate's final time [s] (``label=T;...``)."""
    row = {"point": index, **dict(zip(keys, values))}
    for column in RESULT_COLUMNS[:RESULT_COLUMNS.index("source")]:
        value = getattr(result, column)
        row[column] = "+".join(value) if column == "attempts" else value
    row.update(source=source, optima=optima,
               candidates=";".join(f"{k}={v!r}" for k, v in candidates.items()))
    return row


def _typed(text: str):
    """A CSV cell back to the value ``_cell`` wrote (bool, int, float or str)."""
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # round-trips exactly
    return str(value)


class SweepCSV:
    """``sweep.csv``: one row a point and model, appended, flushed and synced as it arrives.

    On resume a torn last line (a crash or a full disk mid-write) is cut off, so its point is
    solved again and the next row starts on a line of its own.
    """

    def __init__(self, path: Path, keys: Sequence[str], resume: bool):
        self.path, self.header = path, ["point", *keys, *RESULT_COLUMNS]
        self.done: dict[tuple[str, int], dict] = {}
        self.repaired = False
        exists = check_out(path.parent, resume)
        try:
            if exists:
                self.repaired = _cut_torn_line(path)
                self.done = self._read()
                self._fh = open(path, "a", newline="")
            else:
                self._fh = open(path, "w", newline="")
                self._fh.write(",".join(self.header) + "\n")
                self._flush()
        except OSError as exc:
            raise OutputError(exc.errno, f"cannot write {path}: {exc.strerror}") from None
        self._writer = csv.writer(self._fh)

    def _read(self) -> dict:
        with open(self.path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, [])
            if header != self.header:
                raise ArgumentError("resume", str(self.path), f"its columns {header} are not "
                                    f"this sweep's {self.header}")
            rows = {}
            for line in reader:
                if len(line) != len(self.header):
                    continue  # a row cut short by a crash: solve that point again
                row = {k: _typed(v) for k, v in zip(self.header, line)}
                for column in ("model", "status", "message", "source", "candidates"):
                    row[column] = str(row[column])
                if row["status"] == WORKER_ERROR:
                    continue  # the worker died, not the design: solve that point again
                rows[(row["model"], row["point"])] = row
        return rows

    def append(self, row: dict) -> None:
        try:
            self._writer.writerow(_cell(row[c]) for c in self.header)
            self._flush()
        except OSError as exc:
            raise OutputError(exc.errno, f"cannot write {self.path}: {exc.strerror}") from None

    def _flush(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        try:
            self._fh.close()
        except OSError:
            pass  # the failed write was reported where it happened


def check_out(out: Path, resume: bool) -> bool:
    """Whether ``out`` holds a sweep.csv; an ArgumentError if that contradicts ``resume`` (to
    resume there must be one, a new sweep must not overwrite one). Reads only: it is called
    before anything is written."""
    path = Path(out) / CSV_NAME
    exists = path.is_file() and path.stat().st_size > 0
    if resume and not exists:
        raise ArgumentError("resume", str(out), f"there is no {CSV_NAME} to resume there; "
                            "start the sweep without `resume`")
    if exists and not resume:
        raise ArgumentError("out", str(out), f"{CSV_NAME} exists there; pass `resume` to "
                            "continue it or choose another `out`")
    return exists


def _cut_torn_line(path: Path) -> bool:
    """Truncate ``path`` after its last newline if the last line is incomplete; whether it
    was."""
    with open(path, "rb+") as fh:
        data = fh.read()
        if data.endswith(b"\n"):
            return False
        fh.truncate(data.rfind(b"\n") + 1)
        fh.flush()
        os.fsync(fh.fileno())
    return True


def read_csv(path: str | Path) -> list[dict]:
    """The rows of a sweep.csv, typed (bool, int, float, str)."""
    with open(path, newline="") as fh:
        return [{k: _typed(v) for k, v in row.items()} for row in csv.DictReader(fh)]


# --- point states ----------------------------------------------------------------------------

@dataclass
class Step:
    """A point's state in a sweep: its best Result so far (trimmed: metrics and the warm
    state, no trajectory; None when a down step found nothing better), where it came from
    ('cold:<start>', 'up', 'down') and the final time each candidate reached [s]."""

    result: Result | None
    source: str
    candidates: dict


def _point_path(folder: Path, model: str, point: int) -> Path:
    return folder / f"{model}_point{point}.npz"


NOT_SAVED = ("trajectory", "mesh", "warm", "road", "fine")
"""Result fields a point's state leaves out: the arrays (the warm start is saved as arrays of
its own) and the free-speed road, which follows from the problem."""


def save_point(folder: Path, model: str, point: int, step, layout: Layout) -> None:
    """A point's best so far (a ``run.Step``): primal, dual, the NLP parameters by name (the
    ``layout`` of P) and its metrics, replaced atomically."""
    warm = step.result.warm
    named = {f"P.{k}": v for k, v in layout.unpack(warm["P"]).items()}
    meta = json.dumps(jsonable({"source": step.source, "candidates": step.candidates,
                                "result": {k: v for k, v in vars(step.result).items()
                                           if k not in NOT_SAVED}}))
    buffer = io.BytesIO()
    np.savez(buffer, w=warm["w"], lam_x=warm["lam_x"], lam_g=warm["lam_g"], meta=meta,
             **named)
    write_bytes(_point_path(folder, model, point), buffer.getvalue())


def load_points(folder: Path, model: str, points, layout: Layout) -> dict:
    """{point: Step} of the saved states of ``points`` (those there are); an ArgumentError for
    `resume` if one holds another NLP's parameters."""
    out = {}
    for point in points:
        path = _point_path(folder, model, point)
        if not path.exists():
            continue
        with np.load(path) as data:
            names = {k[2:] for k in data.files if k.startswith("P.")}
            if names != set(layout.names):
                raise ArgumentError("resume", str(path), "holds the state of another NLP (its "
                                    f"parameters differ: {sorted(names ^ set(layout.names))})")
            P = layout.pack({name: data[f"P.{name}"] for name in layout.names})
            meta = json.loads(str(data["meta"]))
            warm = {"w": data["w"], "lam_x": data["lam_x"], "lam_g": data["lam_g"], "P": P}
        floats = {f.name for f in dataclasses.fields(Result) if f.type == "float"}
        values = {k: (math.nan if v is None and k in floats else
                      tuple(v) if k == "attempts" else v) for k, v in meta["result"].items()}
        out[point] = Step(Result(**values, warm=warm), meta["source"], meta["candidates"])
    return out


def drop_points(folder: Path, model: str, points) -> None:
    """Remove the states of a finished chain's points."""
    for point in points:
        _point_path(folder, model, point).unlink(missing_ok=True)


# --- the definition -------------------------------------------------------------------------

def definition(base, axes, models, intervals, starts, source, segments,
               previous: Path | None, strategy: str = "best") -> dict:
    """The sweep's definition; on resume it must match the one in ``previous`` (sweep.json),
    whose chain count it keeps."""
    out = {"problem": base.name, "source": source,
           "base_problem": base.model_dump(mode="json"),
           "axes": [{"key": a.key, "values": list(a.values)} for a in axes],
           "models": list(models), "intervals": intervals, "starts": starts,
           "strategy": strategy, "segments": segments,
           "columns": {"point": "-", **{a.key: unit_of(a.key) or "-" for a in axes},
                       **RESULT_UNITS}}
    if previous is not None and previous.exists():
        try:
            old = json.loads(previous.read_text())["definition"]
        except (ValueError, KeyError):
            raise ArgumentError("resume", str(previous),
                                "is not a sweep.json this tool wrote") from None
        mine = {k: v for k, v in out.items() if k not in ("segments", "source", "columns")}
        theirs = {k: old.get(k) for k in mine}
        if mine != theirs:
            changed = [k for k in mine if mine[k] != theirs[k]]
            raise ArgumentError("resume", str(previous), f"defines another sweep ("
                                f"{', '.join(changed)} differ); use the same problem, `set`, "
                                "`param`/`values`, `model` and `starts`")
        out["segments"] = old["segments"]
    return out


def write_definition(out: Path, definition_: dict, summary: dict | None) -> None:
    write_json(out / JSON_NAME, {"definition": definition_, "summary": summary})
