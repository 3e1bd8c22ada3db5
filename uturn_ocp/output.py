"""Files written whole or not at all, and JSON that is valid (below every layer: it knows
nothing of the package but its error types).

``write_text``/``write_bytes`` write to a temporary name in the same directory, flush, fsync
and rename into place; :func:`write_all` does that for a set of files, renaming only once
every one of them is written, so a full disk leaves the old files or all the new ones, never
a part. Files get the modes the umask gives (0644 under umask 022), as ``open`` would.
:func:`write_run` writes a run's files into its output directory with a manifest of them and
removes what the previous run's manifest listed and this run did not write: a directory
holds one run, never the new result beside the old figures. A failed write is an :class:`OutputError` naming the file. :func:`jsonable` turns
numpy values into Python ones and non-finite floats into None, so every JSON the tool writes
is standard JSON.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .config.errors import ArgumentError


def prepare_directory(out: Path) -> Path:
    """Create the output directory ``out`` (and parents); an ArgumentError naming `out` if it
    cannot be created or written."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArgumentError("out", str(out),
                            f"cannot create the directory ({exc.strerror})") from None
    if not os.access(out, os.W_OK):
        raise ArgumentError("out", str(out), "directory is not writable")
    return out


class OutputError(OSError):
    """A file could not be written (a full disk, no permission): names the file and why."""


FILE_MODE = 0o666
"""The mode a new file gets before the umask (as ``open`` gives it)."""


def _umask() -> int:
    """This process's umask (read from /proc on Linux; elsewhere set and set back)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _partial(path: Path, data: bytes) -> Path:
    """``data`` written and synced to a temporary file beside ``path``; its path."""
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(exc.errno, f"cannot write {path}: {exc.strerror}") from None
    try:
        os.fchmod(fd, FILE_MODE & ~_umask())  # mkstemp's 0600 is for the temporary name only
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException as exc:
        Path(name).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise OutputError(exc.errno, f"cannot write {path}: {exc.strerror}") from None
        raise
    return Path(name)


def write_all(files: dict) -> list[Path]:
    """Every ``{path: bytes}`` written whole, or none of them: each goes to a temporary file
    first, and they are renamed into place only when all are written."""
    done: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            done.append((_partial(Path(path), data), Path(path)))
    except BaseException:
        for partial, _ in done:
            partial.unlink(missing_ok=True)
        raise
    for partial, path in done:
        os.replace(partial, path)
    return [path for _, path in done]


MANIFEST = "manifest.json"
"""The list of files a run wrote into its output directory (``write_run``)."""


def write_run(out: Path, files: dict, command: str) -> list[Path]:
    """Every ``{path in out: bytes}`` and a manifest of them written whole, or none of them
    (:func:`write_all`); then the files the previous run's manifest listed that this run did
    not write are removed. Only plain file names from a manifest are removed, only in
    ``out``: a file the tool did not write is never touched. Returns the paths written."""
    out = Path(out)
    names = sorted(Path(path).name for path in files)
    old = _manifest(out)
    manifest = {"written_by": f"uturn_ocp {command}", "files": names}
    written = write_all({**files, out / MANIFEST: (dumps(manifest) + "\n").encode()})
    for name in sorted(old - set(names) - {MANIFEST}):
        (out / name).unlink(missing_ok=True)
    return written


def _manifest(out: Path) -> set:
    """The plain file names the manifest in ``out`` lists (none if there is none or it is not
    one this tool wrote)."""
    try:
        names = json.loads((out / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return set()
    if not isinstance(names, list):
        return set()
    return {n for n in names if isinstance(n, str) and n == Path(n).name and n not in ("", ".", "..")}


def write_bytes(path: Path, data: bytes) -> None:
    """``data`` at ``path``, atomically: a reader sees the old file or the whole new one."""
    write_all({Path(path): data})


def write_text(path: Path, text: str) -> None:
    write_bytes(path, text.encode())


def jsonable(value: Any) -> Any:
    """``value`` with numpy scalars and arrays as Python values and non-finite floats as None
    (recursively through dicts, lists and tuples)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def dumps(value: Any) -> str:
    """Indented standard JSON of ``value`` (see :func:`jsonable`)."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False)


def write_json(path: Path, value: Any) -> None:
    write_text(path, dumps(value) + "\n")
