"""Ctrl-C around solves: noticed even where CasADi swallows it, or held until a write is whole.

CasADi catches a KeyboardInterrupt raised inside IPOPT (or a rootfinder) and returns a failure
status instead, which would read as a failed solve, be retried and be recorded.
:func:`watch` records the signal so the caller can tell and raise KeyboardInterrupt itself;
:func:`deferred` holds it until the end of a block that must not be cut (a row and its chain
state written together). Both work in the main thread only (pool workers ignore SIGINT; Dask
runs tasks in threads): elsewhere they do nothing.

:func:`terminate_as_interrupt` makes SIGTERM (``kill PID``) take the same road as Ctrl-C, so
what is finished is kept; :func:`terminated` then tells the two apart for the exit code.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

_SEEN: list = []
_TERMINATED: list = []


_REQUESTS: list = []
"""Every stop request (Ctrl-C or SIGTERM) this process has seen, never cleared: a loop asks
:func:`since` whether one came after its :func:`mark`, so a request whose KeyboardInterrupt
was lost (raised where Python ignores it, in a finaliser, say) still stops it."""


def _raise(signum, frame):
    _SEEN.append(signum)
    _REQUESTS.append(signum)
    raise KeyboardInterrupt


def _hold(signum, frame):
    _SEEN.append(signum)
    _REQUESTS.append(signum)


def mark() -> int:
    """A token for :func:`since`: the stop requests seen so far."""
    return len(_REQUESTS)


def since(token: int) -> bool:
    """Whether Ctrl-C or SIGTERM came after ``token`` (:func:`mark`), in a block that
    records it (:func:`watch`, :func:`deferred`, :func:`terminate_as_interrupt`)."""
    return len(_REQUESTS) > token


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def watch():
    """Yields ``interrupted()``: whether Ctrl-C came during the block (or an enclosing one)."""
    handler = signal.getsignal(signal.SIGINT) if _in_main_thread() else None
    if handler is _raise:  # nested in another watch: share its record
        yield lambda: bool(_SEEN)
        return
    if handler is not signal.default_int_handler:  # not ours to take over
        yield lambda: False
        return
    _SEEN.clear()
    signal.signal(signal.SIGINT, _raise)
    try:
        yield lambda: bool(_SEEN)
    finally:
        signal.signal(signal.SIGINT, handler)


@contextmanager
def deferred():
    """Ctrl-C inside the block is held until its end, then raised (main thread only)."""
    if not _in_main_thread():
        yield
        return
    before = len(_SEEN)
    previous = signal.signal(signal.SIGINT, _hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if len(_SEEN) > before:
        raise KeyboardInterrupt


def _terminate(signum, frame):
    _TERMINATED.append(signum)
    _REQUESTS.append(signum)
    signal.raise_signal(signal.SIGINT)  # whatever Ctrl-C does here now: raise, record or hold


@contextmanager
def terminate_as_interrupt():
    """SIGTERM inside the block is handled as Ctrl-C is (main thread only)."""
    if not _in_main_thread():
        yield
        return
    _TERMINATED.clear()
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def terminated() -> bool:
    """Whether the last interrupt in a :func:`terminate_as_interrupt` block was SIGTERM."""
    return bool(_TERMINATED)
