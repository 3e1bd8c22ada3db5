"""Design sweeps: many problems from one, solved as warm-started continuations, in parallel.

A sweep is a base problem and one or more :class:`Axis` (a dotted key into the problem and
its values); several axes make a full grid. Every point is validated like a problem file
before anything is solved (:func:`points`).

Continuation: the grid is walked in serpentine order, so consecutive points are grid
neighbours, and cut into ``segments`` contiguous chains per model. Each chain starts cold and
warm-starts every later point from the last point of the chain that solved (primal, dual and
scales); a point that fails warm is retried cold and then with the fallback IPOPT options
(:func:`solver.solve_robust`). Chains run on an executor — in this process, a local process
pool or a Dask cluster — one point of a chain in flight at a time, so each worker's cached
NLP build serves every point it is sent.

Nothing is lost: each finished point is appended to ``DIR/sweep.csv`` and flushed at once, and
the warm state that ends each chain is kept in ``DIR/warm/`` so ``resume=True`` continues the
chains exactly where they stopped (a resumed sweep gives the same numbers as an uninterrupted
one). ``DIR/sweep.json`` holds the definition and, when the sweep ends, its summary.
"""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from . import loader, solver
from .problem import Problem, ProblemError
from .result import Result, prepare_directory

CSV_NAME, JSON_NAME, WARM_DIR = "sweep.csv", "sweep.json", "warm"
RESULT_COLUMNS = ("model", "success", "status", "message", "effective_radius", "width",
                  "final_time",
                  "steady_state_radius", "steady_state_limited_by", "max_lateral_acceleration",
                  "min_wheel_load",
                  "limited_by", "iterations", "attempts", "solve_time")
"""CSV columns after the point index and the swept values [SI: m, s, m/s^2, N]."""
WORKER_ERROR = "worker_error"
"""Status of a point whose worker raised or died; ``resume`` solves such points again."""
TIMING_COLUMNS = ("solve_time",)
"""Columns that measure this machine, not the design (they differ between identical runs)."""


# --- the definition ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Axis:
    """One swept quantity: a dotted key into the problem (e.g. ``vehicle.mass``) and values."""

    key: str
    values: tuple

    @classmethod
    def linspace(cls, key: str, start: float, stop: float, count: int) -> "Axis":
        return cls(key, tuple(float(v) for v in np.linspace(start, stop, count)))


def parse_range(text: str) -> Axis:
    """``'vehicle.mass=300:500:21'`` -> 21 values from 300 to 500 kg (both ends included)."""
    key, spec = _split(text, "--param", "KEY=START:STOP:COUNT")
    parts = spec.split(":")
    if len(parts) != 3:
        raise ProblemError(f"--param {key}", spec, "must be START:STOP:COUNT", "command line")
    try:
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
    except ValueError:
        raise ProblemError(f"--param {key}", spec, "START and STOP must be numbers and COUNT "
                           "an integer", "command line") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ProblemError(f"--param {key}", spec, "START and STOP must be finite",
                           "command line")
    if count < 1 or (count == 1 and start != stop):
        raise ProblemError(f"--param {key}", spec, "COUNT must be >= 2 (or 1 with START = "
                           "STOP)", "command line")
    return Axis.linspace(key, start, stop, count)


def parse_values(text: str) -> Axis:
    """``'tyre.grip.k_mu=0,-0.1,-0.2'`` -> those values (each read as YAML)."""
    key, spec = _split(text, "--values", "KEY=V1,V2,...")
    values = []
    for item in spec.split(","):
        try:
            values.append(loader.parse_assignment(f"{key}={item.strip()}")[1])
        except ProblemError:
            raise ProblemError(f"--values {key}", item, "is not a valid value",
                               "command line") from None
    if not item.strip() or any(v is None for v in values):
        raise ProblemError(f"--values {key}", spec, "needs a non-empty value between commas",
                           "command line")
    return Axis(key, tuple(values))


def _split(text: str, option: str, form: str) -> tuple[str, str]:
    key, sep, spec = text.partition("=")
    if not sep or not key.strip() or not spec.strip():
        raise ProblemError(option, text, f"must look like {form}", "command line")
    return key.strip(), spec.strip()


@dataclass(frozen=True)
class Point:
    """One design of the sweep: its index in walking order, swept values and the problem."""

    index: int
    values: tuple
    problem: Problem


def serpentine(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Grid indices in boustrophedon order: every step changes one index by one."""
    if len(shape) == 1:
        return [(i,) for i in range(shape[0])]
    out = []
    for i in range(shape[0]):
        inner = serpentine(shape[1:])
        out += [(i, *rest) for rest in (inner if i % 2 == 0 else inner[::-1])]
    return out


def points(base: Problem, axes: Sequence[Axis], source: str = "<sweep>") -> list[Point]:
    """Every grid point as a validated problem, in walking order; the first invalid point
    raises a ProblemError naming the point."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise ProblemError("--param", keys, "each key may be swept once", "command line")
    out = []
    for n, grid_index in enumerate(serpentine([len(a.values) for a in axes])):
        values = tuple(a.values[i] for a, i in zip(axes, grid_index))
        at = ", ".join(f"{k}={v!r}" for k, v in zip(keys, values))
        problem = loader.override(base, dict(zip(keys, values)), f"{source} (sweep point {at})")
        out.append(Point(n, values, problem))
    return out


def chains(count: int, segments: int) -> list[range]:
    """``count`` walking-order indices cut into ``segments`` contiguous, near-equal chains."""
    segments = max(1, min(segments, count))
    edges = np.linspace(0, count, segments + 1).round().astype(int)
    return [range(a, b) for a, b in zip(edges[:-1], edges[1:])]


# --- solving one point (runs in a worker) -------------------------------------------------------

def solve_point(problem: Problem, model: str, intervals: int | None,
                warm_start: Result | None, starts: int = 1) -> Result:
    """The robust solve of one point, trimmed for the trip back from a worker: metrics and the
    warm state (primal, dual, parameters), no trajectory.

    ``starts`` > 1 also solves the point from that many start points (``starts.solve_starts``)
    and keeps whichever of those and the continuation has the lower objective: continuation
    follows one branch of optima, which need not stay the best one (docs/sweeps.md).
    """
    result = replace(solver.solve_robust(problem, model, intervals, warm_start),
                     starts=None)
    if starts > 1:
        from . import starts as multistart
        guarded = multistart.solve_starts(problem, model, starts, intervals)
        tr = solver.transcription(problem, model, intervals)
        J = [multistart.objective(tr, r.warm["w"], r.warm["P"]) if r.success else math.inf
             for r in (result, guarded)]
        if J[1] < J[0] - 1e-9 * abs(J[0]):
            result = replace(guarded, attempts=guarded.attempts + ("starts",))
    return replace(result, trajectory={}, mesh={})


# --- executors ----------------------------------------------------------------------------------

class InProcess:
    """Runs each task at submit time in this process (one worker, no pickling)."""

    workers = 1

    def submit(self, lane: int, fn: Callable, *args) -> Future:
        future: Future = Future()
        with solver.watch_interrupt() as interrupted:
            try:
                future.set_result(fn(*args))
            except Exception as exc:  # noqa: BLE001 - handed to the caller via the future
                future.set_exception(exc)
        if interrupted():  # Ctrl-C that CasADi swallowed: the point is not finished
            raise KeyboardInterrupt
        return future

    @staticmethod
    def wait(pending):
        return wait(pending, return_when=FIRST_COMPLETED)

    def close(self) -> None:
        pass


class ProcessPool(InProcess):
    """Local worker processes (spawned: no forked threads or CasADi state), one lane each:
    the tasks of a lane (a continuation chain) always go to the same process, so that
    process builds only the NLPs of its own chains."""

    def __init__(self, workers: int):
        self.workers = workers
        self._lanes = [self._process() for _ in range(workers)]

    @staticmethod
    def _process():
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        return ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_sigint)

    def submit(self, lane: int, fn: Callable, *args) -> Future:
        from concurrent.futures.process import BrokenProcessPool
        k = lane % self.workers
        try:
            return self._lanes[k].submit(fn, *args)
        except BrokenProcessPool:  # its last task killed the process: the lane starts afresh
            self._lanes[k] = self._process()
            return self._lanes[k].submit(fn, *args)

    def close(self) -> None:
        for pool in self._lanes:
            pool.shutdown(wait=False, cancel_futures=True)


class DaskCluster(InProcess):
    """Points sent to a Dask distributed cluster: ``tcp://HOST:PORT`` or ``local:N`` (a
    LocalCluster of N single-threaded worker processes on loopback). A lane prefers one
    worker (so its NLP build is reused) but may run on any."""

    def __init__(self, address: str):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ProblemError("--scheduler", address, "needs dask.distributed: pip install "
                               "'uturn_ocp[distributed]'", "command line") from None
        self._cluster = None
        n = check_scheduler(address)
        if n:
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         host="127.0.0.1", dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(address, timeout=10)
            except OSError as exc:
                raise ProblemError("--scheduler", address, f"cannot reach the scheduler ({exc})",
                                   "command line") from None
        self._addresses = sorted(self._client.scheduler_info().get("workers", {}))
        self.workers = max(1, len(self._addresses))

    def submit(self, lane: int, fn: Callable, *args) -> Future:
        where = [self._addresses[lane % len(self._addresses)]] if self._addresses else None
        return self._client.submit(fn, *args, pure=False, workers=where,
                                   allow_other_workers=True)

    @staticmethod
    def wait(pending):
        from distributed import wait as dask_wait
        return dask_wait(list(pending), return_when="FIRST_COMPLETED")

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def check_scheduler(address: str) -> int:
    """The worker count of ``local:N`` (0 for ``tcp://HOST:PORT``); else a ProblemError."""
    if address.startswith("local:"):
        return _positive_int(address[len("local:"):], "--scheduler", address)
    if address.startswith("tcp://") and len(address) > len("tcp://"):
        return 0
    raise ProblemError("--scheduler", address, "must be tcp://HOST:PORT or local:N",
                       "command line")


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops the sweep and keeps what finished
    (a worker killed by it would otherwise record its point as failed)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _positive_int(text: str, option: str, value: Any) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ProblemError(option, value, "needs a positive integer worker count",
                           "command line")
    return n


def executor(workers: int = 1, scheduler: str | None = None):
    """The executor for ``workers`` local processes or a Dask ``scheduler`` address."""
    if scheduler:
        return DaskCluster(scheduler)
    return InProcess() if workers <= 1 else ProcessPool(workers)


# --- the output directory -----------------------------------------------------------------------

def row_of(point: Point, keys: Sequence[str], result: Result) -> dict:
    row = {"point": point.index, **dict(zip(keys, point.values))}
    for column in RESULT_COLUMNS:
        value = getattr(result, column) if column != "model" else result.model
        row[column] = "+".join(value) if column == "attempts" else value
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
    """``sweep.csv``: one row a point and model, appended, flushed and synced as it arrives."""

    def __init__(self, path: Path, keys: Sequence[str], resume: bool):
        self.path, self.header = path, ["point", *keys, *RESULT_COLUMNS]
        self.done: dict[tuple[str, int], dict] = {}
        if path.exists() and path.stat().st_size > 0:
            if not resume:
                raise ProblemError("--out", str(path.parent), f"{CSV_NAME} exists there; pass "
                                   "--resume to continue it or choose another --out",
                                   "command line")
            self.done = self._read()
            self._fh = open(path, "a", newline="")
        else:
            self._fh = open(path, "w", newline="")
            self._fh.write(",".join(self.header) + "\n")
            self._flush()
        self._writer = csv.writer(self._fh)

    def _read(self) -> dict:
        with open(self.path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, [])
            if header != self.header:
                raise ProblemError("--resume", str(self.path), f"its columns {header} are not "
                                   f"this sweep's {self.header}", "command line")
            rows = {}
            for line in reader:
                if len(line) != len(self.header):
                    continue  # a row cut short by a crash: solve that point again
                row = {k: _typed(v) for k, v in zip(self.header, line)}
                for column in ("model", "status", "message"):
                    row[column] = str(row[column])
                if row["status"] == WORKER_ERROR:
                    continue  # the worker died, not the design: solve that point again
                rows[(row["model"], row["point"])] = row
        return rows

    def append(self, row: dict) -> None:
        self._writer.writerow(_cell(row[c]) for c in self.header)
        self._flush()

    def _flush(self) -> None:
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()


def _save_warm(folder: Path, model: str, chain: int, point: int, result: Result) -> None:
    """The chain's latest solved state, replaced atomically."""
    final = folder / f"{model}_chain{chain}.npz"
    partial = final.with_suffix(".tmp.npz")
    np.savez(partial, point=point, success=result.success, **result.warm)
    os.replace(partial, final)


def _load_warm(folder: Path, model: str, chain: int, problem: Problem) -> Result | None:
    path = folder / f"{model}_chain{chain}.npz"
    if not path.exists():
        return None
    with np.load(path) as data:
        warm = {k: data[k] for k in ("w", "lam_x", "lam_g", "P")}
    return replace(_template(problem, model), warm=warm)


# --- running a sweep ----------------------------------------------------------------------------

@dataclass
class SweepResult:
    """What a sweep produced: its rows (one a point and model) and where it wrote them."""

    keys: tuple
    models: tuple
    rows: list = field(default_factory=list)
    out: Path | None = None
    interrupted: bool = False
    wall_time: float = 0.0

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if not r["success"]]


def run(base: Problem, axes: Sequence[Axis], models: Iterable[str] = solver.MODELS,
        out: str | Path | None = None, workers: int = 1, scheduler: str | None = None,
        resume: bool = False, intervals: int | None = None, segments: int | None = None,
        starts: int = 1,
        progress: bool | None = None, source: str = "<sweep>") -> SweepResult:
    """Solve every point of the grid for every model.

    Parameters
    ----------
    base : the problem the axes modify.
    axes : swept keys and values; two or more make a full grid.
    models : 'bicycle' and/or 'four_wheel'.
    out : directory for sweep.csv, sweep.json and warm/ (None: keep rows in memory only).
    workers : local processes (1: this process). ``scheduler``: a Dask address instead.
    resume : skip the points already in ``out/sweep.csv`` and continue their chains.
    segments : continuation chains per model (default: enough to keep the workers busy,
        ``ceil(workers / len(models))``, for a Dask cluster the workers it has when the sweep
        starts); it is part of the sweep definition, since each chain starts cold, and
        ``resume`` takes it from sweep.json.
    starts : start points per point besides the continuation (1: continuation only); the
        lower objective is kept, see :func:`solve_point`.
    progress : a tqdm bar on stderr (default: only when stderr is a terminal).
    """
    models = tuple(models)
    for m in models:
        if m not in solver.MODELS:
            raise ProblemError("--model", m, f"must be one of {solver.MODELS}", "command line")
    keys = tuple(a.key for a in axes)
    grid = points(base, axes, source)  # every point validated before anything is solved
    if scheduler:
        check_scheduler(scheduler)
    out = None if out is None else Path(out)
    pool = None
    start = time.perf_counter()
    result = SweepResult(keys, models, out=out)
    csv_file = None
    try:
        pool = executor(workers, scheduler)
        segments = segments or max(1, math.ceil(pool.workers / len(models)))
        if out is not None:
            prepare_directory(out)
            (out / WARM_DIR).mkdir(exist_ok=True)
            definition = _definition(base, axes, models, intervals, starts, source, segments,
                                     out / JSON_NAME if resume else None)
            segments = definition["segments"]
            csv_file = SweepCSV(out / CSV_NAME, keys, resume)
            result.rows.extend(csv_file.done.values())
            _write_json(out, definition, None)
        done = set(csv_file.done) if csv_file else set()
        _walk(grid, keys, models, intervals, starts, chains(len(grid), segments), done, pool,
              csv_file, result, out, progress)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        if pool is not None:
            pool.close()
        if csv_file is not None:
            csv_file.close()
        result.wall_time = time.perf_counter() - start
        if out is not None and csv_file is not None:
            _write_json(out, definition, summary(result, len(grid)))
    return result


def _walk(grid, keys, models, intervals, starts, chain_ranges, done, pool, csv_file, result,
          out, progress) -> None:
    """Keep one point of every chain in flight; on each completion record it and send the
    chain's next point, warm-started from the chain's last solved point."""
    todo = {(m, c): [i for i in rng if (m, i) not in done]
            for m in models for c, rng in enumerate(chain_ranges)}
    warm = {}
    if out is not None:
        for (m, c) in todo:
            warm[m, c] = _load_warm(out / WARM_DIR, m, c, grid[0].problem)
    total = sum(len(v) for v in todo.values())
    bar = _bar(total, progress)
    pending: dict = {}

    lanes = {chain: lane for lane, chain in enumerate(todo)}

    def send(m, c):
        if todo[m, c]:
            i = todo[m, c].pop(0)
            future = pool.submit(lanes[m, c], solve_point, grid[i].problem, m, intervals,
                                 warm.get((m, c)), starts)
            pending[future] = (m, c, i)

    try:
        for m, c in todo:
            send(m, c)
        while pending:
            finished, _ = pool.wait(pending)
            for future in finished:
                m, c, i = pending.pop(future)
                r = _outcome(future, grid[i].problem, m)
                row = row_of(grid[i], keys, r)
                with _ctrl_c_deferred():  # the row and the chain state land together
                    result.rows.append(row)
                    if csv_file is not None:
                        csv_file.append(row)
                    if r.success:
                        warm[m, c] = r
                        if out is not None:
                            _save_warm(out / WARM_DIR, m, c, i, r)
                bar.set_postfix_str(f"{m} point {i}: {r.status}", refresh=False)
                bar.update(1)
                send(m, c)
    finally:
        for future in pending:
            future.cancel()
        bar.close()


@contextmanager
def _ctrl_c_deferred():
    """Ctrl-C inside the block is held until its end (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    seen = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: seen.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if seen:
        raise KeyboardInterrupt


def _outcome(future, problem: Problem, model: str) -> Result:
    """The future's Result; a task that raised (a worker died, say) is a failed point."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - recorded as the point's status, the sweep goes on
        text = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        return Result.failure(problem.name, model, WORKER_ERROR, text,
                              problem.manoeuvre.heading_change)


def _template(problem: Problem, model: str) -> Result:
    """A carrier for a warm state read back from warm/ (only solved states are saved)."""
    return replace(Result.failure(problem.name, model, "resumed", "warm state from a previous "
                                  "run", problem.manoeuvre.heading_change), success=True)


def _bar(total: int, progress: bool | None):
    from tqdm import tqdm
    enabled = sys.stderr.isatty() if progress is None else progress
    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="solve",
                desc="sweep", dynamic_ncols=True)


def _definition(base, axes, models, intervals, starts, source, segments,
                previous: Path | None) -> dict:
    """The sweep's definition; on resume it must match the one in sweep.json (whose chain
    count it keeps)."""
    definition = {"problem": base.name, "source": source,
                  "base_problem": base.model_dump(mode="json"),
                  "axes": [{"key": a.key, "values": list(a.values)} for a in axes],
                  "models": list(models), "intervals": intervals, "starts": starts,
                  "segments": segments}
    if previous is not None and previous.exists():
        try:
            old = json.loads(previous.read_text())["definition"]
        except (ValueError, KeyError):
            raise ProblemError("--resume", str(previous), "is not a sweep.json this tool wrote",
                               "command line") from None
        mine = {k: v for k, v in definition.items() if k not in ("segments", "source")}
        theirs = {k: old.get(k) for k in mine}
        if mine != theirs:
            changed = [k for k in mine if mine[k] != theirs[k]]
            raise ProblemError("--resume", str(previous), f"defines another sweep ({', '.join(changed)} "
                               "differ); use the same problem, --set, --param/--values, --model and --starts",
                               "command line")
        definition["segments"] = old["segments"]
    return definition


def summary(result: SweepResult, n_points: int) -> dict:
    """Counts, failed points, and the range of R_eff per model and of the radius ratio."""
    out = {"points": n_points, "solves_expected": n_points * len(result.models),
           "solves_recorded": len(result.rows), "failed": len(result.failed),
           "failed_points": [{k: r[k] for k in ("point", "model", "status", *result.keys)}
                             for r in result.failed],
           "interrupted": result.interrupted, "wall_time": result.wall_time, "models": {}}
    radii = table(result)
    for m in result.models:
        values = [v for v in radii.get(m, {}).values() if math.isfinite(v)]
        out["models"][m] = {"effective_radius_min": min(values, default=None),
                            "effective_radius_max": max(values, default=None)}
    ratios = radius_ratios(result)
    finite = [v for v in ratios.values() if math.isfinite(v)]
    out["radius_ratio_min"] = min(finite, default=None)
    out["radius_ratio_max"] = max(finite, default=None)
    return out


def table(result: SweepResult, column: str = "effective_radius") -> dict:
    """{model: {point index: value}} of a numeric column for the points that solved."""
    out: dict = {}
    for r in result.rows:
        if r["success"]:
            out.setdefault(r["model"], {})[r["point"]] = float(r[column])
    return out


def radius_ratios(result: SweepResult) -> dict:
    """{point index: R_eff four-wheel / R_eff bicycle} where both solved."""
    radii = table(result)
    b, f = radii.get("bicycle", {}), radii.get("four_wheel", {})
    return {i: f[i] / b[i] for i in sorted(set(b) & set(f))}


def _write_json(out: Path, definition: dict, summary_: dict | None) -> None:
    path = out / JSON_NAME
    partial = path.with_suffix(".tmp")
    partial.write_text(json.dumps({"definition": definition, "summary": summary_}, indent=2,
                                  default=_json_default) + "\n")
    os.replace(partial, path)


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(type(value).__name__)


def read_csv(path: str | Path) -> list[dict]:
    """The rows of a sweep.csv, typed (bool, int, float, str)."""
    with open(path, newline="") as fh:
        return [{k: _typed(v) for k, v in row.items()} for row in csv.DictReader(fh)]
