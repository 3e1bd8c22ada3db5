"""An opt-in cache of compiled NLP solvers on disk.

The NLP's functions and derivatives (what IPOPT evaluates: objective, constraints, gradient,
Jacobian, Hessian of the Lagrangian) are generated as C by CasADi, compiled once with the C
compiler into a shared library in the user's cache directory, and loaded by
``nlpsol(name, "ipopt", library, options)`` in milliseconds instead of the in-memory build's
0.3-0.5 s per model, and evaluated 10-14 % faster. The compiled code performs the same
floating-point operations as CasADi's in-memory evaluation, so a solve from it takes the same
iterations to the very same point (bitwise, measured).

Enabled by the environment variable ``UTURN_OCP_COMPILED=1`` (a setting of the machine, not
of a problem: a problem file is untrusted input and must not be able to start a compiler or
name a file). A solver missing from the cache is compiled on first use (one to two minutes,
once per NLP structure) if its mesh is no larger than :data:`AUTO_POINTS` collocation points
and its C no larger than :data:`AUTO_SOURCE_BYTES`; ``python -m uturn_ocp.solve.precompile``
compiles any of them ahead of time. Without a C
compiler, without the memory gcc needs, or when anything fails, the solve uses the in-memory
build and a :class:`CompiledCacheWarning` says why; it never fails because of the cache.

The cache holds IPOPT solvers only (the default backend): with another ``solver.backend``
(fatrop) the solver is built in memory and a :class:`CompiledCacheWarning` says so
(:func:`not_for`).

The file name is a digest of the NLP structure, its equations and bounds
(``Transcription.fingerprint``), the uturn_ocp and CasADi versions and the compiler flags, so
a change of any of them compiles anew. The library is only ever written by this module, into
:func:`cache_dir` (``$XDG_CACHE_HOME/uturn_ocp`` or ``~/.cache/uturn_ocp``).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import casadi as ca

from ..version import __version__

ENV = "UTURN_OCP_COMPILED"
"""Environment variable that enables the cache (1, yes, true or on)."""
COMPILER = "gcc"
"""The C compiler, looked up on PATH."""
CFLAGS = ("-O1",)
"""gcc -O1: a solve from the compiled library takes 0.84-1.03 of the in-memory time (U-turn)
and 0.85 (hairpin); compiling takes 4-6 s (U-turn models) and 35-37 s (hairpin models) at the
default mesh, once, since the derivatives are assembled per interval (50-125 s and 511-700 s
before). -O0, measured on the previous code, compiled faster but solved no faster than in
memory (docs/performance.md)."""
COMPILE_TIMEOUT = 1800.0
"""Longest a compilation may take [s]; then the in-memory build is used."""
GCC_MEMORY_PER_BYTE = 170.0
"""gcc's least peak memory per byte of generated C [bytes], for a first check before
compiling (measured 120-160 on the NVF models, and over 570 for a tabulated grip curve,
when the derivatives were a few huge straight-line functions, before they were assembled
per interval). The compiler also runs under an address-space limit of the same budget."""
AUTO_POINTS = 160
"""Largest mesh (intervals x degree) compiled on first use: the default mesh (40 x 4). The
C grows with the mesh (the NVF bicycle's 0.67, 2.3 and 4.4 MB at N = 40, 160 and 320), so a
convergence study or a refinement does not start a compilation per mesh unasked; a larger
mesh is compiled by the precompile command."""
AUTO_SOURCE_BYTES = 16e6
"""Largest generated C compiled on first use [bytes]: at the default mesh the bundled
problems make 0.67-1.04 MB (U-turn, the tabulated grip curve included) and 1.7-1.9 MB
(hairpin), so every one of them is compiled on first use; before the derivatives were
assembled per interval they made 8-28 MB and took gcc up to minutes."""
LOCK_STALE = 3600.0
"""A lock file older than this is left over from a killed compilation [s]."""


DERIVATIVES = "assembled per interval"
"""How the solver's derivative Functions are made (``transcription.derivatives``): part of the
library's key, so a library compiled from another form is not loaded."""


class CompiledCacheWarning(RuntimeWarning):
    """The compiled cache could not be used; the solve went on with the in-memory build."""


def enabled() -> bool:
    """Whether the environment enables the compiled cache (:data:`ENV`)."""
    return os.environ.get(ENV, "").strip().lower() in ("1", "yes", "true", "on")


def not_for(backend: str) -> None:
    """Warn that the cache does not hold solvers of ``backend`` (built in memory instead)."""
    _warn(f"it holds IPOPT solvers only, not {backend}'s")


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/uturn_ocp`` (an absolute XDG_CACHE_HOME), else
    ``~/.cache/uturn_ocp``."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        base = os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "uturn_ocp"


def library_path(structure, transcription) -> Path:
    """Where the compiled solver of this NLP lives (whether or not it exists yet)."""

    key = repr((structure, __version__, ca.__version__, "ipopt", COMPILER, CFLAGS,
                transcription.fingerprint(), DERIVATIVES))
    digest = hashlib.sha256(key.encode()).hexdigest()[:24]
    m = structure.method
    return cache_dir() / f"{structure.model}-{m.scheme}{m.degree}-N{m.intervals}-{digest}.so"


def _warn(message: str) -> None:
    warnings.warn(f"compiled solver cache: {message}; using the in-memory build",
                  CompiledCacheWarning, stacklevel=3)


def load(path: Path, name: str, options: dict) -> ca.Function | None:
    """The IPOPT solver from the compiled library ``path``, or None if there is none (or it
    cannot be loaded: then a warning, and the broken file is removed from the cache)."""
    if not path.is_file():
        return None
    try:
        return ca.nlpsol(name, "ipopt", str(path), options)
    except RuntimeError as exc:
        _warn(f"cannot load {path.name} ({str(exc).strip().splitlines()[-1]}); removed it, "
              "so it is compiled anew")
        path.unlink(missing_ok=True)
        return None


def compile_on_first_use(structure, solver: ca.Function, path: Path,
                         memory: float) -> str | None:
    """:func:`compile_solver` for a mesh of at most :data:`AUTO_POINTS` points; for a larger
    one the reason it is not compiled (and a warning)."""
    m = structure.method
    if m.intervals * m.degree > AUTO_POINTS:
        return _failed(f"the mesh of {m.intervals} x {m.degree} points is not compiled on "
                       f"first use (more than {AUTO_POINTS}); compile it with python -m "
                       f"uturn_ocp.solve.precompile --model {structure.model} --intervals "
                       f"{m.intervals} PROBLEM.yaml")
    return compile_solver(solver, path, memory, largest=AUTO_SOURCE_BYTES,
                          command=f"python -m uturn_ocp.solve.precompile --model "
                                  f"{structure.model} --intervals {m.intervals} PROBLEM.yaml")


def compile_solver(solver: ca.Function, path: Path, memory: float, announce: bool = True,
                   largest: float | None = None, command: str = "") -> str | None:
    """Compile the functions of the in-memory IPOPT ``solver`` into the library ``path``.

    Returns None on success, else the reason it was not compiled (and warns). ``memory``: the
    most memory gcc may take [bytes]; ``largest``: the most C it may compile [bytes] (None:
    any), else ``command`` is named as the way to compile it. The C file is written in a private temporary folder
    next to ``path``, and the library appears at ``path`` only complete (atomic rename).
    """
    compiler = shutil.which(COMPILER)
    if compiler is None:
        return _failed(f"no C compiler ({COMPILER!r}) on PATH")
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError as exc:
        return _failed(f"cannot create {folder}: {exc.strerror}")
    lock = path.with_suffix(".lock")
    if not _lock(lock):
        return _failed(f"{path.name} is being compiled by another process")
    try:
        return _compile(compiler, solver, path, memory, announce, largest, command)
    finally:
        lock.unlink(missing_ok=True)


def _failed(reason: str) -> str:
    _warn(reason)
    return reason


def _lock(lock: Path) -> bool:
    for _ in range(2):
        try:
            os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
            return True
        except FileExistsError:
            try:
                if time.time() - lock.stat().st_mtime < LOCK_STALE:
                    return False
                lock.unlink(missing_ok=True)
            except OSError:
                return False
        except OSError:
            return False
    return False


def _memory_limited(command: list, memory: float) -> list:
    """``command`` under an address-space limit of ``memory`` bytes (through ``sh``'s
    ``ulimit -v`` where there is a POSIX shell; else as it is): gcc's memory grows faster than
    the code, and a compilation that would need more fails (and the solve goes on in memory)
    instead of exhausting the machine."""
    shell = shutil.which("sh") if os.name == "posix" else None
    if shell is None:
        return command
    kib = str(max(int(memory) // 1024, 1 << 18))
    return [shell, "-c", 'ulimit -v "$0" 2>/dev/null; exec "$@"', kib, *command]


def _compile(compiler: str, solver: ca.Function, path: Path, memory: float,
             announce: bool, largest: float | None, command: str) -> str | None:
    began = time.perf_counter()
    generator = ca.CodeGenerator("uturn_nlp", {"with_header": False})
    generator.add(solver.oracle())
    for name in solver.get_function():
        generator.add(solver.get_function(name))
    source = generator.dump()
    if largest is not None and len(source) > largest:
        return _failed(f"{path.name} ({len(source) / 1e6:.0f} MB of C) is not compiled on "
                       f"first use (more than {largest / 1e6:.0f} MB); compile it with "
                       f"{command}")
    need = GCC_MEMORY_PER_BYTE * len(source)
    if need > memory:
        return _failed(f"compiling {path.name} would need an estimated {need / 1e9:.1f} GB, "
                       f"more than the {memory / 1e9:.1f} GB available")
    if announce:
        print(f"uturn_ocp: compiling the solver {path.name} into {path.parent} (once per NLP "
              f"structure; {len(source) / 1e6:.0f} MB of C)...", file=sys.stderr, flush=True)
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".build-") as tmp:
        c_file, library = Path(tmp) / "nlp.c", Path(tmp) / "nlp.so"
        c_file.write_text(source)
        try:
            command = [compiler, "-fPIC", "-shared", *CFLAGS, str(c_file), "-o", str(library)]
            run = subprocess.run(_memory_limited(command, memory), capture_output=True,
                                 text=True, timeout=COMPILE_TIMEOUT)
        except subprocess.TimeoutExpired:
            return _failed(f"{COMPILER} took more than {COMPILE_TIMEOUT:g} s")
        except OSError as exc:
            return _failed(f"cannot run {COMPILER}: {exc.strerror}")
        if run.returncode != 0 or not library.is_file():
            last = (run.stderr.strip().splitlines() or ["no message"])[-1]
            return _failed(f"{COMPILER} failed (exit {run.returncode}): {last}")
        os.replace(library, path)
    if announce:
        print(f"uturn_ocp: compiled {path.name} in {time.perf_counter() - began:.0f} s",
              file=sys.stderr, flush=True)
    return None
