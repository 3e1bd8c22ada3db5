"""Running a sweep: every point of the grid for every model, each the best optimum found,
in parallel, resumable; and its summary.

The grid (``grid``) is walked in serpentine order and cut into ``segments`` contiguous chains
per model. With the default strategy ``best`` every point is the best of (1) the default
strategy from cold (``strategies.solve_starts``: the circle and the exit start), (2) a warm
start from the previous point's best (a pass up the chain) and (3) a warm start from the next
point's best (a pass back down): so a branch of optima found anywhere spreads to where it is
best, and the curve has no jumps that a better neighbour could remove (docs/sweeps.md). A point
where the candidates reached different optima is reported (``optima`` > 1, and the summary's
``disagreements``). The strategy ``continuation`` is the former one-way warm chain: the chain's
first point cold, every other one warm from its predecessor (fast, but it can ride a branch
that stops being the best).

Chains run on an executor (``executors``), one point of a chain in flight at a time, so each
worker's cached NLP build serves every point it is sent. Nothing is lost: each point's state is
kept in ``warm/`` as it is solved, and its row is appended to ``sweep.csv`` when it is final
(``store``), so ``resume=True`` continues exactly where the sweep stopped.

A test hook makes an interruption happen at a known point: with the environment variable
``UTURN_OCP_SWEEP_INTERRUPT_AFTER=k`` (:data:`INTERRUPT_AFTER`) the sweep sends itself SIGINT
as soon as its k-th row is written, as if Ctrl-C came then, whatever the machine's speed
(tests/test_sweep.py). Unset, nothing happens.
"""
from __future__ import annotations

import math
import os
import signal
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Iterable, Sequence

from ..analysis.results import Result, result_of
from ..config.errors import ArgumentError
from ..config.schema import Problem
from ..models import PAIR, registry
from ..models.registry import FREE_PAIR
from ..output import OutputError, prepare_directory
from ..solve import interrupts, strategies
from ..transcription import Structure
from . import store
from .store import Step
from .executors import check_scheduler, check_workers, executor
from .grid import Axis, chains, points

STRATEGIES = ("best", "continuation")
"""How a sweep solves its points (the module docstring)."""

INTERRUPT_AFTER = "UTURN_OCP_SWEEP_INTERRUPT_AFTER"
"""Environment variable of the test hook: SIGINT to this process once this many rows are
written (the module docstring)."""


def _interrupt_after() -> int | None:
    """The test hook's row count (None: unset)."""
    value = os.environ.get(INTERRUPT_AFTER)
    if value is None:
        return None
    try:
        count = int(value)
    except ValueError:
        count = 0
    if count < 1:
        raise ArgumentError(INTERRUPT_AFTER, value, "must be an integer >= 1 (rows written)")
    return count


# --- solving one point (runs in a worker) -------------------------------------------------------

def _trim(solution) -> Result:
    return replace(result_of(solution), trajectory={}, mesh={}, fine={})


def up_step(problem: Problem, model: str, intervals: int | None, warm: dict | None,
            starts: int, strategy: str) -> Step:
    """A point on the way up a chain: the default strategy from cold (``best``, or the
    chain's first point) and a warm start from the previous point's best; the better kept."""
    best, source, candidates = None, "", {}
    if strategy == "best" or warm is None:
        cold = strategies.solve_starts(problem, model, starts, intervals)
        for run in cold.starts["runs"]:
            if run.get("success"):
                candidates[f"cold:{run['start']}"] = run["final_time"]
        best, source = cold, f"cold:{cold.starts['best']}"
    if warm is not None:
        up = strategies.solve_robust(problem, model, intervals, warm)
        if up.success:
            candidates["up"] = up.final_time
        if best is None or strategies.better(best, up) is up:
            best, source = up, "up"
    return Step(_trim(best), source, candidates)


def down_step(problem: Problem, model: str, intervals: int | None, warm: dict,
              incumbent: dict) -> Step:
    """A point on the way back down: a warm start from the next point's best, kept if it
    improves on the point's best so far (``incumbent``)."""
    down = strategies.solve_robust(problem, model, intervals, warm)
    candidates = {"down": down.final_time} if down.success else {}
    if strategies.improves(down, incumbent):
        return Step(_trim(down), "down", candidates)
    return Step(None, "", candidates)


def optima(candidates: dict) -> int:
    """How many distinct optima the candidates of a point reached."""
    return strategies.distinct([t for t in candidates.values() if t is not None])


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


def run(base: Problem, axes: Sequence[Axis], models: Iterable[str] = PAIR,
        out: str | Path | None = None, workers: int = 1, scheduler: str | None = None,
        resume: bool = False, intervals: int | None = None, segments: int | None = None,
        starts: int = strategies.DEFAULT_STARTS, progress: bool | None = None,
        source: str = "<sweep>", strategy: str = "best") -> SweepResult:
    """Solve every point of the grid for every model.

    Parameters
    ----------
    base : the problem the axes modify.
    axes : swept keys and values; two or more make a full grid.
    models : registered model names (``models.registry``).
    out : directory for sweep.csv, sweep.json and warm/ (None: keep rows in memory only).
    workers : local processes (1: this process). ``scheduler``: a Dask address instead.
    resume : skip the points already in ``out/sweep.csv`` and continue their chains.
    segments : continuation chains per model (default: enough to keep the workers busy,
        ``ceil(workers / len(models))``, for a Dask cluster the workers it has when the sweep
        starts); it is part of the sweep definition, since each chain starts cold, and
        ``resume`` takes it from sweep.json.
    starts : start points of the default strategy at each point (the first K of
        ``strategies.STARTS``).
    strategy : ``best`` (cold and both directions, the default) or ``continuation`` (a
        one-way warm chain), see the module docstring.
    progress : a tqdm bar on stderr (default: only when stderr is a terminal).
    """
    models = tuple(models)
    for m in models:
        registry.info(m)
    strategies.check_starts(starts)
    if strategy not in STRATEGIES:
        raise ArgumentError("strategy", strategy, f"must be one of {STRATEGIES}")
    keys = tuple(a.key for a in axes)
    grid = points(base, axes, source)  # every point validated before anything is solved
    workers_at_once = check_scheduler(scheduler) if scheduler else check_workers(workers)
    out = None if out is None else Path(out)
    if out is not None:  # refused here, before the directory or warm/ is made
        store.check_out(out, resume)
    lanes = _Lanes(workers, scheduler)
    start = time.perf_counter()
    result = SweepResult(keys, models, out=out)
    csv_file = None
    try:
        if segments is None and not workers_at_once:  # a running cluster: ask it
            workers_at_once = lanes.open(None).workers
        segments = segments or max(1, math.ceil(workers_at_once / len(models)))
        if not resume:  # every chain has work: workers that cannot start stop it here,
            lanes.open(len(models) * len(chains(len(grid), segments)))  # before any file
        if out is not None:
            prepare_directory(out)
            definition = store.definition(base, axes, models, intervals, starts, source,
                                          segments, out / store.JSON_NAME if resume else None,
                                          strategy)
            (out / store.WARM_DIR).mkdir(exist_ok=True)
            segments = definition["segments"]
            csv_file = store.SweepCSV(out / store.CSV_NAME, keys, resume)
            result.rows.extend(csv_file.done.values())
            store.write_definition(out, definition, None)
        done = set(csv_file.done) if csv_file else set()
        _walk(grid, keys, models, intervals, starts, strategy, chains(len(grid), segments),
              done, lanes, csv_file, result, out, progress)
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        lanes.close()
        if csv_file is not None:
            csv_file.close()
        result.wall_time = time.perf_counter() - start
        # grid order, whatever order the walk finished them in (sweep.csv keeps that order)
        order = {m: n for n, m in enumerate(models)}
        result.rows.sort(key=lambda r: (r["point"], order.get(r["model"], len(order))))
        if out is not None and csv_file is not None:
            try:
                store.write_definition(out, definition, summary(result, len(grid)))
            except OutputError:
                if sys.exc_info()[0] is None:  # nothing else went wrong: this is the error
                    raise
    return result


class _Lanes:
    """The executor, started only when there is work, with no more local workers than chains
    that have work (``executors.executor``)."""

    def __init__(self, workers: int, scheduler: str | None):
        self.workers, self.scheduler, self.pool = workers, scheduler, None

    def open(self, chains: int | None):
        if self.pool is None:
            self.pool = executor(self.workers, self.scheduler, chains)
        return self.pool

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()


@dataclass
class _Chain:
    """One model's contiguous run of points in walking order, and how far it has got."""

    model: str
    indices: list
    ups: dict = field(default_factory=dict)       # point -> Step: its best so far
    final: set = field(default_factory=set)       # points whose row is written

    def next_task(self, strategy: str):
        """('up', i, previous point) or ('down', i, next point) or None when complete.

        A point whose row is written (``final``) is not solved again. The previous or next
        point is None where there is no state to start from: the chain's ends, and a
        neighbour that was final when a resumed sweep began (its state went with its chain's
        end): such a point starts cold, as a chain's first point does."""
        for n, i in enumerate(self.indices):
            if i not in self.ups and i not in self.final:
                previous = self.indices[n - 1] if n else None
                return "up", i, previous if previous in self.ups else None
        if strategy == "best":
            for n in range(len(self.indices) - 2, -1, -1):
                i = self.indices[n]
                if i not in self.final:
                    following = self.indices[n + 1]
                    return "down", i, following if following in self.ups else None
        return None

    def remaining(self, strategy: str) -> int:
        """The steps :meth:`next_task` has still to hand out (for the progress bar)."""
        ups = sum(i not in self.ups and i not in self.final for i in self.indices)
        downs = sum(i not in self.final for i in self.indices[:-1]) if strategy == "best" else 0
        return ups + downs


def _walk(grid, keys, models, intervals, starts, strategy, chain_ranges, done, lanes, csv_file,
          result, out, progress) -> None:
    """Keep one point of every chain in flight; on each completion keep its state, write its
    row when it is final, and send the chain's next step. Chains whose rows are all written
    are left out, and the executor (``lanes``) starts only if a chain has work."""
    layouts = {m: Structure.of(grid[0].problem, m, intervals).parameter_layout()
               for m in models}
    folder = out / store.WARM_DIR if out is not None else None
    interrupt_after = _interrupt_after()
    todo = []
    for m in models:
        for rng in chain_ranges:
            chain = _Chain(m, list(rng), final={i for i in rng if (m, i) in done})
            if folder is not None:
                chain.ups = store.load_points(folder, m, chain.indices, layouts[m])
            if chain.next_task(strategy) is not None:
                todo.append(chain)
    if not todo:
        return
    pool = lanes.open(len(todo))
    bar = _bar(sum(c.remaining(strategy) for c in todo), progress)
    pending: dict = {}
    lane = {id(chain): k for k, chain in enumerate(todo)}

    def send(chain):
        while True:
            task = chain.next_task(strategy)
            if task is None:
                if folder is not None:
                    store.drop_points(folder, chain.model, chain.indices)
                return
            kind, i, other = task
            if kind == "up":
                warm = chain.ups[other].result.warm or None if other is not None else None
                future = pool.submit(lane[id(chain)], up_step, grid[i].problem, chain.model,
                                     intervals, warm, starts, strategy)
            elif other is not None and chain.ups[i].result.success \
                    and chain.ups[other].result.success:
                future = pool.submit(lane[id(chain)], down_step, grid[i].problem,
                                     chain.model, intervals, chain.ups[other].result.warm,
                                     chain.ups[i].result.warm)
            else:  # nothing to start from, or nothing to improve on: the point is final
                with interrupts.deferred():
                    finish(chain, i)
                bar.update(1)
                continue
            pending[future] = (chain, kind, i)
            return

    def finish(chain, i):
        if i in chain.final:  # its row is already in the CSV (a resumed sweep)
            return
        step = chain.ups[i]
        row = store.row_of(grid[i].index, keys, grid[i].values, step.result, step.source,
                           optima(step.candidates), step.candidates)
        result.rows.append(row)
        if csv_file is not None:
            csv_file.append(row)
        chain.final.add(i)
        written = len(result.rows) - len(done)
        if written == interrupt_after:  # the test hook: Ctrl-C now (held until the row is whole)
            os.kill(os.getpid(), signal.SIGINT)

    asked = interrupts.mark()
    try:
        for chain in todo:
            send(chain)
        while pending:
            completed, _ = pool.wait(pending)
            if interrupts.since(asked):  # a stop whose KeyboardInterrupt did not reach here
                raise KeyboardInterrupt
            for future in completed:
                chain, kind, i = pending.pop(future)
                step = _outcome(future, grid[i].problem, chain.model)
                with interrupts.deferred():  # a point's state and its row land together
                    if kind == "up":
                        chain.ups[i] = step
                    else:  # a better optimum replaces the point's best; a failure does not
                        old = chain.ups[i]
                        found = step.result is not None and step.result.success
                        chain.ups[i] = Step(step.result if found else old.result,
                                            step.source if found else old.source,
                                            {**old.candidates, **step.candidates})
                    if folder is not None and chain.ups[i].result.success:
                        store.save_point(folder, chain.model, i, chain.ups[i], layouts[chain.model])
                    last = i == chain.indices[-1]
                    if kind == "down" or last or strategy == "continuation":
                        finish(chain, i)
                bar.set_postfix_str(f"{chain.model} point {i} {kind}: "
                                    f"{chain.ups[i].result.status}", refresh=False)
                bar.update(1)
                send(chain)
    finally:
        for future in pending:
            future.cancel()
        bar.close()


def _outcome(future, problem: Problem, model: str) -> Step:
    """The future's Step; a task that raised (a worker died, say) is a failed point."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - recorded as the point's status, the sweep goes on
        text = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        return Step(Result.failure(problem.name, model, store.WORKER_ERROR, text,
                                   getattr(problem.manoeuvre, "heading_change", math.nan)),
                    "", {})


def _bar(total: int, progress: bool | None):
    from tqdm import tqdm
    enabled = sys.stderr.isatty() if progress is None else progress
    return tqdm(total=total, disable=not enabled, file=sys.stderr, unit="solve",
                desc="sweep", dynamic_ncols=True)


# --- reading the rows ---------------------------------------------------------------------------

def summary(result: SweepResult, n_points: int) -> dict:
    """Counts, failed points, and the range of R_eff and T per model and of the four-wheel /
    bicycle ratios of R_eff (``models.PAIR``) and of T (:func:`time_pair`); None where a
    manoeuvre does not define one (a free-speed R_eff)."""
    out = {"points": n_points, "solves_expected": n_points * len(result.models),
           "solves_recorded": len(result.rows), "failed": len(result.failed),
           "failed_points": [{k: r[k] for k in ("point", "model", "status", *result.keys)}
                             for r in result.failed],
           "interrupted": result.interrupted, "wall_time": result.wall_time, "models": {},
           "disagreements": [{k: r[k] for k in ("point", "model", *result.keys, "source",
                                                 "candidates")}
                             for r in result.rows if r.get("optima", 1) > 1]}
    columns = {c: table(result, c) for c in ("effective_radius", "final_time")}
    for m in result.models:
        out["models"][m] = {}
        for column, values in columns.items():
            finite = [v for v in values.get(m, {}).values() if math.isfinite(v)]
            out["models"][m][f"{column}_min"] = min(finite, default=None)
            out["models"][m][f"{column}_max"] = max(finite, default=None)
    for name, q in (("radius_ratio", radius_ratios(result)), ("time_ratio", time_ratios(result))):
        finite = [v for v in q.values() if math.isfinite(v)]
        out[f"{name}_min"] = min(finite, default=None)
        out[f"{name}_max"] = max(finite, default=None)
    return out


def table(result: SweepResult, column: str = "effective_radius") -> dict:
    """{model: {point index: value}} of a numeric column for the points that solved."""
    out: dict = {}
    for r in result.rows:
        if r["success"]:
            out.setdefault(r["model"], {})[r["point"]] = float(r[column])
    return out


def ratios(result: SweepResult, column: str, pair: tuple) -> dict:
    """{point index: the second model's ``column`` over the first's} where both solved."""
    values = table(result, column)
    reference, other = (values.get(m, {}) for m in pair)
    return {i: other[i] / reference[i] for i in sorted(set(reference) & set(other))}


def radius_ratios(result: SweepResult) -> dict:
    """{point index: R_eff four-wheel / R_eff bicycle} where both solved (``models.PAIR``)."""
    return ratios(result, "effective_radius", PAIR)


def time_pair(result: SweepResult) -> tuple:
    """The bicycle/four-wheel pair whose times the sweep compares: the free-speed pair when the
    sweep ran it, else ``models.PAIR``."""
    return FREE_PAIR if set(FREE_PAIR) <= set(result.models) else PAIR


def time_ratios(result: SweepResult) -> dict:
    """{point index: T four-wheel / T bicycle} where both solved (:func:`time_pair`)."""
    return ratios(result, "final_time", time_pair(result))
