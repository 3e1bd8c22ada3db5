"""The two kinds of bad input, each one line naming where, what was given and what is allowed.

:class:`ProblemError` is about a problem's content: the source (a file, or "command line"),
the dotted key path, the value and what is allowed. :class:`ArgumentError` is about an argument
of a library call: it names the argument, and marks argument names inside its text with
backquotes (scipy style, "`workers` must be ...") so the command line can name its own flags
instead (``cli.py``). Library code raises these; only the command line turns them into exit
codes.
"""
from __future__ import annotations

import re
from typing import Any, Callable

NO_VALUE = object()
"""The ``value`` of an error about something absent (a missing key or file)."""


def _clip(text: str, width: int = 120) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


class ProblemError(ValueError):
    """Bad input: names the source, the dotted key path, the value given and what is allowed."""

    def __init__(self, path: str, value: Any, allowed: str, source: str = "<problem>"):
        self.path, self.value, self.allowed, self.source = path, value, allowed, source
        super().__init__(self._text())

    def _text(self) -> str:
        where = f"{self.path}: " if self.path else ""
        got = "" if self.value is NO_VALUE else f", got {_clip(repr(self.value))}"
        return f"{self.source}: {where}{self.allowed}{got}".replace("\n", " ")  # one line

    def with_source(self, source: str) -> "ProblemError":
        return ProblemError(self.path, self.value, self.allowed, source)

    def __reduce__(self):
        """Pickled by its fields, so the error of a task in another process arrives whole
        (the default would call ``ProblemError(text)``, which fails, and a process pool then
        never returns)."""
        return type(self), (self.path, self.value, self.allowed, self.source)

    def __str__(self) -> str:
        return self._text()


class ArgumentError(ProblemError):
    """A bad argument of a library call (``argument`` is its name, e.g. ``workers``)."""

    def __init__(self, argument: str, value: Any, allowed: str, caller: str = "argument"):
        super().__init__(f"`{argument}`", value, allowed, caller)
        self.argument = argument

    def __reduce__(self):
        return type(self), (self.argument, self.value, self.allowed, self.source)

    def renamed(self, name: Callable[[str], str], source: str) -> ProblemError:
        """The same error with every `argument` name replaced by ``name(argument)`` (the
        command line's flags), as a ProblemError from ``source``."""
        def sub(text: str) -> str:
            return re.sub(r"`([A-Za-z_][A-Za-z_0-9]*)`", lambda m: name(m.group(1)), text)
        return ProblemError(name(self.argument), self.value, sub(self.allowed), source)
