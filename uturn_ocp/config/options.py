"""An NLP solver's options a problem file may set: the typed, bounded :class:`Option` and
:func:`check`, which holds a ``solver.<backend>`` mapping to its allow-list (``config.ipopt``,
``config.fatrop``), one line per refusal naming the key, the value and what is allowed."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .errors import ProblemError


@dataclass(frozen=True)
class Option:
    """An allowed solver option: ``kind`` real/int/choice, its range or choices, and what it
    does."""

    kind: str
    low: float = -math.inf
    high: float = math.inf
    choices: tuple = ()
    doc: str = ""

    def allowed(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        kind = "an integer" if self.kind == "int" else "a number"
        return f"{kind} in [{self.low:g}, {self.high:g}]"

    def accepts(self, value: Any) -> bool:
        if self.kind == "choice":
            return isinstance(value, str) and value in self.choices
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.kind == "int" and not isinstance(value, int):
            return False
        return math.isfinite(value) and self.low <= value <= self.high


def real(low: float, high: float, doc: str) -> Option:
    return Option("real", low, high, doc=doc)


def integer(low: int, high: int, doc: str) -> Option:
    return Option("int", low, high, doc=doc)


def choice(doc: str, *choices: str) -> Option:
    return Option("choice", choices=choices, doc=doc)


YES_NO = ("yes", "no")


def check(options: dict, path: str, allowed: dict, refused: dict, solver: str) -> None:
    """A ProblemError naming ``path.<name>`` for the first option of ``options`` that is in
    ``refused`` (name -> what it does to the machine), not in ``allowed`` (name ->
    :class:`Option`: ``solver`` names the solver in the message) or out of its type or
    range."""
    for name, value in options.items():
        key = f"{path}.{name}"
        if name in refused:
            raise ProblemError(key, value, f"is not allowed in a problem file (it "
                               f"{refused[name]}); allowed options are listed in "
                               "docs/input.md")
        option = allowed.get(name)
        if option is None:
            raise ProblemError(key, value, f"is not an allowed {solver} option; allowed: "
                               + ", ".join(sorted(allowed)))
        if not option.accepts(value):
            hint = "; YAML reads an unquoted yes/no as true/false: quote it ('yes')" \
                if isinstance(value, bool) and option.kind == "choice" else ""
            raise ProblemError(key, value, f"must be {option.allowed()} ({option.doc}){hint}")
