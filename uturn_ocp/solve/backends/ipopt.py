"""IPOPT, the default backend: the tool's NLP as it is, with the derivative Functions
assembled per interval (``transcription.derivatives``), its option sets and its return
statuses."""
from __future__ import annotations

import casadi as ca

from ...transcription import derivatives
from .base import Backend, Outcome, points

IPOPT_STATUS = {
    "Solve_Succeeded": (True, "optimal solution found"),
    "Solved_To_Acceptable_Level": (True, "solved to IPOPT's acceptable tolerance"),
    "Infeasible_Problem_Detected": (False, "the turn is infeasible (constraints contradict)"),
    "Search_Direction_Becomes_Too_Small": (False, "search direction became too small"),
    "Diverging_Iterates": (False, "iterates diverged"),
    "Feasible_Point_Found": (False, "feasible point found, not optimal"),
    "Maximum_Iterations_Exceeded": (False, "iteration limit reached (solver.max_iter)"),
    "Restoration_Failed": (False, "feasibility restoration failed"),
    "Error_In_Step_Computation": (False, "error in step computation"),
    "Maximum_CpuTime_Exceeded": (False, "CPU time limit reached"),
    "Maximum_WallTime_Exceeded": (False, "wall time limit reached"),
    "Not_Enough_Degrees_Of_Freedom": (False, "too few degrees of freedom"),
    "Invalid_Problem_Definition": (False, "invalid problem definition"),
    "Invalid_Option": (False, "invalid IPOPT option (solver.ipopt)"),
    "Invalid_Number_Detected": (False, "NaN or Inf in a function evaluation"),
    "Unrecoverable_Exception": (False, "unrecoverable exception in IPOPT"),
    "NonIpopt_Exception_Thrown": (False, "exception outside IPOPT"),
    "Insufficient_Memory": (False, "out of memory"),
    "Internal_Error": (False, "IPOPT internal error"),
}
"""IPOPT return status -> (success, message)."""

LIGHT_MUMPS = {"mumps_permuting_scaling": 0, "mumps_scaling": 8, "mumps_pivot_order": 2,
               "mumps_mem_percent": 50}
"""MUMPS without its MC64 permuting scaling, which costs more than the factorization of these
KKT systems, keeping its cheap iterative row/column scaling (measured on 18 cold NVF solves:
4.6 s against 6.4 s with MUMPS' defaults; with no scaling at all one of them took 30 times
longer per iteration); the approximate minimum fill ordering (AMF, pivot order 2) instead of
MUMPS' automatic choice, whose fill grows faster than N on these banded KKT systems; and
50 % workspace headroom instead of IPOPT's 1000 %, whose allocation is paid at every
factorization (IPOPT raises it when MUMPS asks). Measured in CPU time per iteration, the same
iterations and optima (docs/hairpin.md §5.1): the bicycle hairpin 18.0 against 22.0 ms at
N = 40 and 50 against 70 ms at N = 80; the four-wheel hairpin 21.8 against 22.2 ms at N = 40;
the four-wheel U-turn 2.13 against 3.26 s at N = 160 and 0.53 against 0.49 s at N = 40. AMD
(order 0) was as fast at N = 80-160 and 15 % slower at N = 40."""


WARM = {**LIGHT_MUMPS, "warm_start_init_point": "yes", "mu_init": 1e-5,
        "mu_strategy": "adaptive", "warm_start_bound_push": 1e-6,
        "warm_start_mult_bound_push": 1e-6, "warm_start_slack_bound_push": 1e-6}
"""From a converged neighbour: start the barrier small and keep the point (and its
multipliers) where it is instead of pushing it into the interior."""

HOLD = {"adaptive_mu_globalization": "never-monotone-mode"}
"""What the hold's option set adds to the warm one. A hold starts from a solution whose
complementarity is about 1e-9, infeasible by the tightening (up to 0.1 of a limit); the
adaptive barrier's default globalisation falls back to its monotone mode there with mu fixed
near 1e-6, where the fraction-to-the-boundary rule cuts the steps to 1e-3 to 5e-2 for a dozen
iterations. Kept in the free mode, the oracle's small mu takes steps of 0.03 to 0.4 from the
first iteration. Measured on every bundled problem whose placement holds (the three NVF
hairpins, the FS EV hairpin, the lane change, the roll and .tir hairpins; both default
models): 178 against 198 hold iterations, the default four-wheel hairpin's first hold 32
against 49, no hold more than one iteration slower, the times equal to 3e-9. On the re-solves
of a split mesh (moved points) the same option took the segment's four-wheel car 602 against
420 iterations: it stays the hold's alone (docs/log/free_speed.md)."""


OPTION_SETS = {
    "cold": dict(LIGHT_MUMPS),
    "warm": WARM,
    # the same NLP from its own solution, its path limits tightened (a hold)
    "hold": {**WARM, **HOLD},
    # a start that already has the wanted structure: a small first barrier and almost no push
    # away from the bounds, so IPOPT stays in the start's basin instead of first moving the
    # point into the interior and forgetting its exit (docs/validation.md §4.1)
    "guided": {**LIGHT_MUMPS, "mu_init": 1e-3, "bound_push": 1e-6, "bound_frac": 1e-6},
    # the last resort for a point that failed cold: another barrier strategy, more room from
    # the bounds, and MUMPS with its default scaling (different linear algebra)
    "fallback": {"mu_strategy": "adaptive", "bound_push": 1e-2, "bound_frac": 1e-2},
}
"""IPOPT options added to the problem's own ``solver`` settings, per kind of attempt."""

FREE_SPEED_MUMPS = {"mumps_scaling": 0}
"""The free-speed NLPs' linear algebra in the cold, warm, hold and guided option sets: MUMPS
without its row/column scaling too. Measured by scripts/benchmark_hairpin.py against the scaled
baseline in the same run (every free-speed problem, cold, N = 40, both models): the same
times to 1e-7 and iterations (one 91 instead of 92), the solves 10-16 % faster; on the U-turn
no scaling made one solve 30 times slower per iteration (LIGHT_MUMPS)."""

FREE_SPEED = {"cold": {**FREE_SPEED_MUMPS, "mu_strategy": "adaptive"},
              "warm": FREE_SPEED_MUMPS, "hold": FREE_SPEED_MUMPS, "guided": FREE_SPEED_MUMPS}
"""What a free-speed model's option sets add (none to the fallback): FREE_SPEED_MUMPS, and
for its cold solves IPOPT's adaptive barrier (its quality-function rule, with the default
globalisation) instead of the monotone Fiacco-McCormick decrease, whose last superlinear step
(mu 2e-6 to 2.5e-9) lands far from the central path on these NLPs with thousands of
inequalities and then creeps, regularising the Hessian at most steps. Measured on every
bundled free-speed problem, both models, cold at N = 40 and 160 (32 solves per N, the same
optima to 5e-6): 881 against 1358 iterations at N = 40, 1341 against 1840 at N = 160, 25 %
less CPU time (docs/hairpin.md §5.1)."""


def ipopt_options(settings, kind: str = "cold", speed: str = "constant") -> dict:
    """CasADi nlpsol options: the problem's ``solver`` settings plus ``OPTION_SETS[kind]``
    (with ``FREE_SPEED[kind]`` for a free-speed model, ``speed`` free);
    the problem's ``solver.ipopt`` entries win over all."""
    opts = {"ipopt.max_iter": settings.max_iter, "ipopt.tol": settings.tol,
            "ipopt.max_wall_time": settings.max_wall_time,
            "ipopt.print_level": settings.print_level, "ipopt.sb": "yes",
            "print_time": False}
    if kind == "fallback":
        opts["ipopt.max_iter"] = 3 * settings.max_iter
    opts.update({f"ipopt.{k}": v for k, v in OPTION_SETS[kind].items()})
    if speed == "free":
        opts.update({f"ipopt.{k}": v for k, v in FREE_SPEED.get(kind, {}).items()})
    opts.update({f"ipopt.{k}": v for k, v in settings.ipopt.items()})
    return opts


class Ipopt(Backend):
    """IPOPT (with MUMPS, the linear solver the casadi wheel ships) on the transcription's
    NLP; the compiled cache holds its solvers."""

    name = "ipopt"
    compiled = True
    option_sets = OPTION_SETS

    def options(self, settings, kind: str, speed: str) -> dict:
        return ipopt_options(settings, kind, speed)

    def prepare(self, transcription) -> tuple[dict, dict]:
        """(nlp, derivative options): the NLP on MX symbols and IPOPT's derivative Functions
        (``derivatives.for_ipopt``)."""
        return derivatives.for_ipopt(transcription)

    def solver(self, name: str, prepared, options: dict) -> ca.Function:
        nlp, derivative_options = prepared
        return ca.nlpsol(name, "ipopt", nlp, {**dict(options), **derivative_options})

    def arguments(self, prepared, args: dict) -> dict:
        return args

    def outcome(self, prepared, solution: dict, stats: dict, options: dict) -> Outcome:
        status = stats.get("return_status", "unknown")
        success, message = IPOPT_STATUS.get(status, (False, status))
        return Outcome(status, bool(success), message, int(stats.get("iter_count", -1)),
                       *points(solution))

    def derivative_functions(self, prepared) -> dict:
        """``grad_f(x, p) -> (f, df/dx)``, ``jac_g(x, p) -> (g, dg/dx)``, ``hess_lag(x, p,
        lam_f, lam_g)`` -> the upper triangle of the Hessian of lam_f f + lam_g'g in x."""
        return dict(prepared[1])


IPOPT = Ipopt()
