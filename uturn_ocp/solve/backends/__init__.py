"""The NLP solvers behind one seam: :data:`BACKENDS` maps each ``solver.backend`` name to its
:class:`~.base.Backend` (its options per kind of attempt, how it builds its solver from a
transcription, how its status and point come back). ``solve.nlp`` caches and calls them and
knows none by name."""
from __future__ import annotations

from ...config.errors import ArgumentError
from .base import KINDS, Backend, Outcome
from .fatrop import FATROP
from .ipopt import IPOPT

BACKENDS = {"ipopt": IPOPT, "fatrop": FATROP}
"""``solver.backend`` -> its backend (the schema's literals are these names)."""


def backend(name: str) -> Backend:
    """The backend called ``name``; an ArgumentError naming the choices."""
    if name not in BACKENDS:
        raise ArgumentError("backend", name, f"must be one of {tuple(BACKENDS)}")
    return BACKENDS[name]


__all__ = ["BACKENDS", "KINDS", "Backend", "Outcome", "backend"]
