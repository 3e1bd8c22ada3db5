"""What an NLP backend provides (:class:`Backend`) and what a solve of it gives back
(:class:`Outcome`), in the transcription's own order of w and g."""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

KINDS = ("cold", "warm", "hold", "guided", "fallback")
"""The kinds of attempt the strategies ask for (``solve.strategies``); every backend has an
option set for each, which may be another kind's where it has nothing better (it says so).
'warm' starts from a converged neighbour's primal-dual point, 'hold' from the same NLP's own
solution with its path limits tightened (``solve.refinement``'s hold)."""


@dataclass(frozen=True)
class Outcome:
    """One solve's result: the backend's status, whether it is a solution, a message, the
    iterations, and the primal-dual point (w, lam_x, lam_g) in the transcription's order."""

    status: str
    success: bool
    message: str
    iterations: int
    w: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)


class Backend:
    """One NLP solver behind the seam. ``name`` is its ``solver.backend`` value;
    ``compiled``: whether the compiled cache (``solve.compiled``) can hold its solvers;
    ``option_sets``: its options per kind of attempt (:data:`KINDS`)."""

    name: str = ""
    compiled: bool = False
    option_sets: dict = {}

    def options(self, settings, kind: str, speed: str) -> dict:
        """CasADi nlpsol options: the problem's ``solver`` settings, the option set ``kind``
        (and what a free-speed model, ``speed`` free, adds) and the problem's own options
        for this backend, which win over all. Hashable values only (they key the cache)."""
        raise NotImplementedError

    def prepare(self, transcription):
        """What every option set of one NLP structure shares (derivative Functions, a
        layout), built once per structure by ``solve.nlp``."""
        raise NotImplementedError

    def solver(self, name: str, prepared, options: dict) -> ca.Function:
        """The nlpsol Function of the prepared NLP with the nlpsol ``options``."""
        raise NotImplementedError

    def arguments(self, prepared, args: dict) -> dict:
        """The solver's inputs from ``args`` (x0, lam_x0, lam_g0, p, lbx, ubx, lbg, ubg in the
        transcription's order)."""
        raise NotImplementedError

    def outcome(self, prepared, solution: dict, stats: dict, options: dict) -> Outcome:
        """The :class:`Outcome` of a solve: the solver's output and ``stats()``, and the
        options it ran with."""
        raise NotImplementedError

    def derivative_functions(self, prepared) -> dict:
        """The derivative Functions of the NLP in the transcription's order that the
        backend built anyway ({} if none: the KKT analysis builds its own)."""
        raise NotImplementedError


def points(solution: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, lam_x, lam_g) of an nlpsol output as flat arrays."""
    return tuple(np.asarray(solution[k]).ravel() for k in ("x", "lam_x", "lam_g"))
