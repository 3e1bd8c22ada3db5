"""fatrop, opt-in (``solver.backend: fatrop``): an interior-point method that factorises the
KKT system stage by stage (a Riccati recursion) instead of as one sparse matrix (MUMPS), on the
transcription's NLP in stage order (``transcription.stages``), with nlpsol's own symbolic
derivatives of that layout.

What it does not have, and what happens instead:

- **no wall-time limit**: fatrop (1.1.8 in the casadi wheel) has no time option and CasADi
  calls no iteration callback for it, so an attempt ends at ``solver.max_iter`` iterations at
  the latest; ``solver.max_wall_time`` bounds only the estimated build
  (``nlp.check_resources``). Ctrl-C is noticed when the attempt ends.
- **no dual warm start**: CasADi hands fatrop the primal start only (x0; lam_x0 and lam_g0
  are not read), so a 'warm' attempt starts from the neighbour's point with a small barrier.
- **no compiled cache**: ``solve.compiled`` holds IPOPT solvers; with UTURN_OCP_COMPILED set
  a fatrop solver is built in memory (and a CompiledCacheWarning says so).
- **one success code**: CasADi's fatrop interface returns 0 (converged), -1 (an exception)
  or 1 for everything else; an iteration count at the limit is read as the limit. A
  "converged" point that is not finite or violates the constraints (a failed function
  evaluation, which fatrop does not stop on) is the status ``Invalid_Point``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ...transcription.stages import Stages, stage_layout
from .base import Backend, Outcome, points

FATROP_STATUS = {
    "Success": (True, "optimal solution found"),
    "Maximum_Iterations_Exceeded": (False, "iteration limit reached (solver.max_iter)"),
    "Not_Converged": (False, "fatrop stopped without converging (a failed line search or "
                      "restoration, or only an acceptable point: its interface does not say "
                      "which)"),
    "Exception": (False, "exception inside fatrop"),
    "Invalid_Point": (False, "fatrop reported success at a point that is not finite or "
                      "violates the constraints (a failed function evaluation)"),
}
"""fatrop status -> (success, message)."""

CONSTR_VIOL_TOL = 1e-4
"""Largest constraint violation of a point fatrop calls converged, unless
``solver.fatrop.constr_viol_tol`` says otherwise: fatrop's (and IPOPT's) default."""

WARM = {"mu_init": 1e-5}
"""A primal start only (no multipliers reach fatrop): a small first barrier keeps it there."""

OPTION_SETS = {
    "cold": {},
    "warm": WARM,
    # the warm set: fatrop has no adaptive barrier to keep out of a monotone mode
    "hold": WARM,
    # as IPOPT's guided set: almost no push away from the bounds, so the start's structure stays
    "guided": {"mu_init": 1e-3, "bound_push": 1e-6, "bound_frac": 1e-6},
    # more room from the bounds (fatrop has no other barrier strategy)
    "fallback": {"bound_push": 1e-2, "bound_frac": 1e-2},
}
"""fatrop options per kind of attempt (the same for both speeds: fatrop has only the monotone
barrier that IPOPT's free-speed cold set replaces)."""


def fatrop_options(settings, kind: str = "cold") -> dict:
    """CasADi nlpsol options: the problem's ``solver`` settings plus ``OPTION_SETS[kind]``
    (three times the iterations for the fallback); ``solver.fatrop`` wins over all."""
    opts = {"fatrop.max_iter": settings.max_iter * (3 if kind == "fallback" else 1),
            "fatrop.tol": settings.tol, "fatrop.print_level": settings.print_level,
            "print_time": False}
    opts.update({f"fatrop.{k}": v for k, v in OPTION_SETS[kind].items()})
    opts.update({f"fatrop.{k}": v for k, v in settings.fatrop.items()})
    return opts


def _status(code, iterations: int, valid: bool, max_iter: int) -> str:
    if code == 0:
        return "Success" if valid else "Invalid_Point"
    if code == -1:
        return "Exception"
    return "Maximum_Iterations_Exceeded" if iterations >= max_iter else "Not_Converged"


class Fatrop(Backend):
    """fatrop on the stage-ordered NLP."""

    name = "fatrop"
    compiled = False
    option_sets = OPTION_SETS

    def options(self, settings, kind: str, speed: str) -> dict:
        return fatrop_options(settings, kind)

    def prepare(self, transcription) -> Stages:
        return stage_layout(transcription)

    def solver(self, name: str, prepared: Stages, options: dict) -> ca.Function:
        structure = {"structure_detection": "manual", "N": prepared.N, "nx": prepared.nx,
                     "nu": prepared.nu, "ng": prepared.ng,
                     "equality": [bool(e) for e in prepared.equality], "expand": True}
        return ca.nlpsol(name, "fatrop", prepared.nlp, {**dict(options), **structure})

    def arguments(self, prepared: Stages, args: dict) -> dict:
        out = prepared.bounds(args["lbx"], args["ubx"], args["lbg"], args["ubg"])
        return {**out, "p": args["p"], "x0": prepared.stage_point(args["x0"])}

    def outcome(self, prepared: Stages, solution: dict, stats: dict,
                options: dict) -> Outcome:
        v, lam_v, lam_rows = points(solution)
        g = np.asarray(solution["g"]).ravel()
        excess = np.concatenate([prepared.lbx - v, v - prepared.ubx, prepared.lbg - g,
                                 g - prepared.ubg, [0.0]])
        valid = bool(np.all(np.isfinite(np.concatenate([v, lam_v, lam_rows, g])))
                     and np.isfinite(float(solution["f"]))
                     and np.max(excess) <= options.get("fatrop.constr_viol_tol",
                                                          CONSTR_VIOL_TOL))
        iterations = int(stats.get("iter_count", -1))
        status = _status(stats.get("return_status"), iterations, valid,
                         options["fatrop.max_iter"])
        success, message = FATROP_STATUS[status]
        return Outcome(status, success, message, iterations, prepared.point(v),
                       *prepared.multipliers(lam_v, lam_rows))

    def derivative_functions(self, prepared) -> dict:
        return {}  # nlpsol's own, of the stage layout


FATROP = Fatrop()
