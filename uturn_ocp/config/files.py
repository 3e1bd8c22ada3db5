"""What the readers of a problem's files share (the YAML loader, the ``.tir`` reader)."""
from __future__ import annotations

import stat


def kind(mode: int) -> str:
    """What a file that is not a regular file is, in words (``os.stat(...).st_mode``)."""
    for test, name in ((stat.S_ISDIR, "directory"), (stat.S_ISFIFO, "FIFO"),
                       (stat.S_ISSOCK, "socket"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device")):
        if test(mode):
            return name
    return "special file"
