"""The fatrop options a problem file may set (``solver.fatrop``, read with ``solver.backend:
fatrop`` only): a few algorithmic ones, each typed and bounded.

Each was tried on the fatrop of the casadi wheel (fatrop 1.1.8 in casadi 3.7): CasADi hands
an option it does not know to fatrop at the solve, where an unknown name is an error, and
fatrop takes any value of the right type without a range check of its own; the ranges here
are the IPOPT ones of the same options. fatrop has no option that writes or reads a file or
loads a library, so nothing is refused for acting on the machine: everything not listed is
refused as unknown.
"""
from __future__ import annotations

from .ipopt import ALLOWED as _IPOPT
from .options import check as _check

NAMES = ("tol", "max_iter", "constr_viol_tol", "compl_inf_tol", "mu_init", "barrier_tol_factor",
         "mu_linear_decrease_factor", "mu_superlinear_decrease_power", "bound_push",
         "bound_frac", "max_soc")
"""The options fatrop takes under IPOPT's names and meanings (each tried, module docstring)."""

ALLOWED = {name: _IPOPT[name] for name in NAMES}
"""Option name -> its type, range and meaning. Every other option is refused."""


def check(options: dict, path: str = "solver.fatrop") -> None:
    """A ProblemError naming ``path.<name>`` for the first option that is not allowed or
    whose value is out of its type or range (``config.options.check``)."""
    _check(options, path, ALLOWED, {}, "fatrop")
