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

from .options import check as _check
from .options import integer as _int
from .options import real as _real

ALLOWED = {
    "tol": _real(1e-14, 1.0, "relative convergence tolerance (also solver.tol)"),
    "max_iter": _int(0, 100_000, "iteration limit (also solver.max_iter)"),
    "constr_viol_tol": _real(1e-14, 1e10, "absolute constraint violation tolerance"),
    "compl_inf_tol": _real(1e-14, 1e10, "absolute complementarity tolerance"),
    "mu_init": _real(1e-20, 1e3, "initial barrier parameter"),
    "barrier_tol_factor": _real(1e-3, 1e3, "barrier subproblem tolerance factor"),
    "mu_linear_decrease_factor": _real(1e-3, 0.999, "monotone barrier linear decrease"),
    "mu_superlinear_decrease_power": _real(1.0, 2.0, "monotone barrier superlinear decrease"),
    "bound_push": _real(1e-12, 1.0, "initial distance from the bounds (absolute)"),
    "bound_frac": _real(1e-12, 0.5, "initial distance from the bounds (relative)"),
    "max_soc": _int(0, 100, "second-order corrections per step"),
}
"""Option name -> its type, range and meaning. Every other option is refused."""


def check(options: dict, path: str = "solver.fatrop") -> None:
    """A ProblemError naming ``path.<name>`` for the first option that is not allowed or
    whose value is out of its type or range (``config.options.check``)."""
    _check(options, path, ALLOWED, {}, "fatrop")
