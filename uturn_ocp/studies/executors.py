"""Where sweep points run: in this process, a local process pool or a Dask cluster.

Every executor has ``workers``, ``submit(lane, fn, *args) -> Future``, ``wait(pending)`` and
``close()``. A lane (a continuation chain) keeps to one worker, so that worker's cached NLP
build serves every point of the chain.

Local workers end with their parent, always: ``close()`` kills them (also after Ctrl-C or
SIGTERM), and a worker whose parent is gone (killed with SIGKILL, say) is killed by the kernel
(Linux: ``prctl(PR_SET_PDEATHSIG)``) or, elsewhere, ends itself within a second (a thread
that watches the parent's pid).
"""
from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, wait
from typing import Any, Callable

from ..config.errors import ArgumentError
from ..solve import interrupts


class InProcess:
    """Runs each task at submit time in this process (one worker, no pickling)."""

    workers = 1

    def submit(self, lane: int, fn: Callable, *args) -> Future:
        future: Future = Future()
        with interrupts.watch() as interrupted:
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
    the tasks of a lane always go to the same process, so that process builds only the NLPs
    of its own chains."""

    def __init__(self, workers: int):
        self.workers = workers
        self._lanes = []
        try:
            self._lanes.extend(self._process() for _ in range(workers))
            probe(self._lanes[k].submit(_alive) for k in range(workers))
        except BaseException:
            self.close()
            raise

    @staticmethod
    def _process():
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        # workers ignore SIGINT and SIGTERM (a terminal's Ctrl-C or a `kill` of the process
        # group): the parent decides, keeps what is finished and kills them in close()
        return ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=worker_init,
                                   initargs=(os.getpid(), (signal.SIGINT, signal.SIGTERM)))

    def submit(self, lane: int, fn: Callable, *args) -> Future:
        from concurrent.futures.process import BrokenProcessPool
        k = lane % self.workers
        try:
            return self._lanes[k].submit(fn, *args)
        except BrokenProcessPool:  # its last task killed the process: the lane starts afresh
            self._lanes[k] = self._process()
            return self._lanes[k].submit(fn, *args)

    def close(self) -> None:
        """Cancel what has not started and kill the worker processes (a running solve is not
        waited for: its point is not finished and a resume solves it again)."""
        processes = [p for pool in self._lanes for p in (pool._processes or {}).values()]
        for p in processes:
            p.kill()
        for pool in self._lanes:
            pool.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            p.join(5)


class DaskCluster(InProcess):
    """Points sent to a Dask distributed cluster: ``tcp://HOST:PORT`` or ``local:N`` (a
    LocalCluster of N single-threaded worker processes on loopback). A lane prefers one
    worker (so its NLP build is reused) but may run on any."""

    def __init__(self, address: str):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ArgumentError("scheduler", address, "needs dask.distributed: pip install "
                                "'uturn_ocp[distributed]'") from None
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
                raise ArgumentError("scheduler", address,
                                    f"cannot reach the scheduler ({exc})") from None
        self._addresses = sorted(self._client.scheduler_info().get("workers", {}))
        self.workers = max(1, len(self._addresses))
        probe(self._client.submit(_alive, pure=False, workers=[a], allow_other_workers=False)
              for a in self._addresses or [None])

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


PROBE_TIMEOUT = 120.0
"""How long a worker may take to start and import uturn_ocp [s]."""


def _alive() -> int:
    """A worker's first task: proof that it started and imported uturn_ocp."""
    import os
    return os.getpid()


def probe(futures) -> None:
    """Wait for every worker's first task; an ArgumentError naming `workers` if one could not
    start, with the usual cause: a script that starts a sweep from its top level is imported
    again by every spawned worker."""
    for future in list(futures):
        try:
            future.result(timeout=PROBE_TIMEOUT)
        except Exception as exc:  # noqa: BLE001 - whatever stopped the worker, said in one line
            text = str(exc).strip().splitlines()
            raise ArgumentError(
                "workers", type(exc).__name__ + (f": {text[0][:120]}" if text else ""),
                "worker processes could not start; a script that runs a sweep with `workers` "
                "> 1 must do so under `if __name__ == '__main__':` (each worker imports the "
                "script again), and uturn_ocp must be installed where the workers run"
            ) from None


def check_scheduler(address: str) -> int:
    """The worker count of ``local:N`` (0 for ``tcp://HOST:PORT``); else an ArgumentError."""
    if address.startswith("local:"):
        return _positive_int(address[len("local:"):], address)
    if address.startswith("tcp://") and len(address) > len("tcp://"):
        return 0
    raise ArgumentError("scheduler", address, "must be tcp://HOST:PORT or local:N")


def side_by_side(fn: Callable, tasks: list[tuple], jobs: int,
                 lost: Callable[[tuple, str], Any] | None = None) -> list:
    """``[fn(*task) for task in tasks]``, in this process when ``jobs`` <= 1 or there is one
    task (or the platform cannot fork), else each task in its own forked process, up to
    ``jobs`` at once: a fork starts with this process's imports and loaded problem, so it
    costs milliseconds where a spawned worker imports again (the sweep's workers are spawned
    because they live long and build many NLPs; these run one task each and carry no cache
    back). Results come in task order; an exception in a task is raised here; Ctrl-C stops
    every process. A process that dies without answering (killed: the out-of-memory killer,
    ``kill -9``) costs its task only: its value is ``lost(task, why)``, or, without ``lost``,
    a RuntimeError saying so; the other tasks run on."""
    import multiprocessing
    from multiprocessing.connection import wait
    if jobs <= 1 or len(tasks) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [fn(*task) for task in tasks]
    context = multiprocessing.get_context("fork")
    outcomes: dict[int, tuple[bool, Any]] = {}
    running: dict[Any, tuple[int, Any]] = {}  # receiving end -> (task index, process)
    queue = list(enumerate(tasks))
    try:
        while queue or running:
            while queue and len(running) < jobs:
                i, task = queue.pop(0)
                receiver, sender = context.Pipe(duplex=False)
                process = context.Process(target=_one_task,
                                          args=(sender, fn, task, os.getpid()), daemon=True)
                process.start()
                sender.close()  # the child's end only: its death is an end of file here
                running[receiver] = (i, process)
            for receiver in wait(list(running)):  # an answer, or the end of a dead child
                i, process = running.pop(receiver)
                outcomes[i] = _answer(process, receiver, tasks[i], lost)
    finally:  # Ctrl-C or an error here: no process outlives the call
        for _, process in running.values():
            process.terminate()
            process.join()
    for i in range(len(tasks)):
        ok, value = outcomes[i]
        if not ok:
            raise value
    return [outcomes[i][1] for i in range(len(tasks))]


def _one_task(sender, fn: Callable, task: tuple, parent: int) -> None:
    """A side-by-side process: :func:`worker_init`, the task, its outcome sent back."""
    worker_init(parent)
    sender.send(_guarded(fn, task))
    sender.close()


def _answer(process, receiver, task: tuple, lost: Callable | None) -> tuple[bool, Any]:
    """The outcome a finished side-by-side process sent, or, if it died without one, what
    ``lost`` makes of it (a RuntimeError without ``lost``)."""
    try:
        outcome = receiver.recv()
    except (EOFError, OSError):
        outcome = None
    receiver.close()
    process.join()
    if outcome is not None:
        return outcome
    code = process.exitcode
    why = (f"its process was killed by signal {-code}"
           + (" (SIGKILL: e.g. the out-of-memory killer)" if code == -signal.SIGKILL else "")
           if code is not None and code < 0 else f"its process ended with exit code {code}")
    if lost is None:
        return False, RuntimeError(f"a side-by-side task died: {why}")
    return True, lost(task, why)


def _guarded(fn: Callable, task: tuple) -> tuple[bool, Any]:
    """(True, fn(*task)), or (False, the exception), made picklable if it is not: an
    exception that cannot be rebuilt in the caller would leave a process pool waiting for
    ever."""
    import pickle
    try:
        return True, fn(*task)
    except Exception as exc:  # noqa: BLE001 - handed to the caller, who raises it
        try:
            pickle.loads(pickle.dumps(exc))
            return False, exc
        except Exception:  # noqa: BLE001 - any failure to round-trip: send its text
            return False, RuntimeError(f"{type(exc).__name__}: {exc}")


PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal the kernel sends this process when its parent thread ends."""
WATCH_PERIOD = 1.0
"""How often a worker checks that its parent still lives, where the kernel cannot tell [s]."""


def worker_init(parent: int, ignored: tuple = (signal.SIGINT,)) -> None:
    """A worker's first act: leave the ``ignored`` signals to the parent (Ctrl-C stops the
    sweep there, which keeps what finished; a worker killed by it would record its point as
    failed), and end when the parent ``parent`` ends, however it ends. Every other signal the
    parent handles in Python takes its default action again: a forked worker inherits the
    command line's SIGTERM handler (``interrupts.terminate_as_interrupt``), which would turn
    the pool's own SIGTERM into an ignored SIGINT and leave the pool waiting for ever."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for signum in ignored:
        signal.signal(signum, signal.SIG_IGN)
    if not _die_with_parent():
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                         name="uturn_ocp-parent-watch").start()
    if os.getppid() != parent:  # the parent died before the kernel was asked to tell
        os._exit(1)


def _die_with_parent() -> bool:
    """Ask the kernel for SIGKILL when the parent ends (Linux); whether it was granted."""
    import ctypes
    import ctypes.util
    import sys
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(WATCH_PERIOD)
    os._exit(1)


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


WORKERS_PER_CORE = 2
"""Local sweep workers allowed per usable CPU core: more only share the cores (and each
worker holds its own NLP builds, some 60 MB), so they cost memory and time."""


def max_workers() -> int:
    """The most local worker processes a sweep may ask for: WORKERS_PER_CORE per core."""
    return WORKERS_PER_CORE * usable_cores()


def check_workers(workers: int) -> int:
    """``workers`` if it is 1 ... :func:`max_workers`; else an ArgumentError naming it."""
    cap = max_workers()
    if not (isinstance(workers, int) and 1 <= workers <= cap):
        raise ArgumentError("workers", workers, f"must be an integer from 1 to {cap} "
                            f"({WORKERS_PER_CORE} per CPU core this process may use, "
                            f"{usable_cores()})")
    return workers


def _positive_int(text: str, value: Any) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise ArgumentError("scheduler", value, "needs a positive integer worker count")
    return n


def executor(workers: int = 1, scheduler: str | None = None, tasks: int | None = None):
    """The executor for ``workers`` local processes (:func:`check_workers`; never more than
    ``tasks``, the tasks that can run at once) or a Dask ``scheduler`` address."""
    if scheduler:
        return DaskCluster(scheduler)
    workers = check_workers(workers) if tasks is None else min(check_workers(workers), tasks)
    return InProcess() if workers <= 1 else ProcessPool(workers)
