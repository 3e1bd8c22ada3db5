"""What the readers of a problem's files share (the YAML loader, the ``.tir`` reader): what a
file that is not a regular file is, and the bounded read of one that is."""
from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import NO_VALUE, ProblemError


def kind(mode: int) -> str:
    """What a file that is not a regular file is, in words (``os.stat(...).st_mode``)."""
    for test, name in ((stat.S_ISDIR, "directory"), (stat.S_ISFIFO, "FIFO"),
                       (stat.S_ISSOCK, "socket"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device")):
        if test(mode):
            return name
    return "special file"


def read_bounded(path: str | Path, limit: int, what: str) -> bytes:
    """The bytes of the regular file ``path`` of at most ``limit`` bytes; anything else is a
    ProblemError naming the file: a missing or unreadable file, a FIFO, a device or a socket
    (opened without blocking, so a FIFO never waits for a writer), or a file over the limit
    ("the limit for ``what``", read no further than ``limit`` + 1 bytes)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            mode = os.fstat(fh.fileno()).st_mode
            if not stat.S_ISREG(mode):
                raise ProblemError("", NO_VALUE, f"is not a regular file (a {kind(mode)}); "
                                   "only regular files are read", str(path))
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise ProblemError("", NO_VALUE, "file not found", str(path)) from None
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ProblemError("", NO_VALUE, f"cannot read the file ({reason})", str(path)) from None
    if len(data) > limit:
        raise ProblemError("", NO_VALUE, f"file is larger than {limit} bytes, the limit for "
                           f"{what}", str(path))
    return data
