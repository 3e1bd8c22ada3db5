"""The IPOPT options a problem file may set: algorithmic ones only, each typed and bounded.

A problem file is untrusted input, and some IPOPT options act on the machine: ``output_file``
(truncates any file the user can write), ``option_file_name`` (reads a file), ``hsllib`` and
``pardisolib`` (load a shared library), ``linear_solver`` other than MUMPS (loads one by
name). ``solver.ipopt`` therefore takes only the options of :data:`ALLOWED`, with values of
the stated type and range; anything else is a one-line error naming the key.
"""
from __future__ import annotations

from .options import YES_NO as _YES_NO
from .options import check as _check
from .options import choice as _choice
from .options import integer as _int
from .options import real as _real

ALLOWED = {
    # termination
    "tol": _real(1e-14, 1.0, "relative convergence tolerance (also solver.tol)"),
    "max_iter": _int(0, 100_000, "iteration limit (also solver.max_iter)"),
    "max_wall_time": _real(1e-3, 86_400, "wall-time limit [s] (also solver.max_wall_time)"),
    "max_cpu_time": _real(1e-3, 86_400, "CPU-time limit [s]"),
    "dual_inf_tol": _real(1e-14, 1e10, "absolute dual infeasibility tolerance"),
    "constr_viol_tol": _real(1e-14, 1e10, "absolute constraint violation tolerance"),
    "compl_inf_tol": _real(1e-14, 1e10, "absolute complementarity tolerance"),
    "acceptable_tol": _real(1e-14, 1.0, "'acceptable' relative tolerance"),
    "acceptable_iter": _int(0, 1000, "iterations at 'acceptable' before stopping"),
    "acceptable_constr_viol_tol": _real(1e-14, 1e10, "'acceptable' constraint violation"),
    "acceptable_dual_inf_tol": _real(1e-14, 1e10, "'acceptable' dual infeasibility"),
    "acceptable_compl_inf_tol": _real(1e-14, 1e10, "'acceptable' complementarity"),
    "acceptable_obj_change_tol": _real(0.0, 1e10, "'acceptable' objective change"),
    "diverging_iterates_tol": _real(1.0, 1e300, "iterate size taken as divergence"),
    # barrier parameter
    "mu_strategy": _choice("barrier update strategy", "monotone", "adaptive"),
    "mu_oracle": _choice("adaptive barrier oracle", "quality-function", "probing", "loqo"),
    "mu_init": _real(1e-20, 1e3, "initial barrier parameter"),
    "mu_min": _real(1e-20, 1.0, "smallest barrier parameter (adaptive)"),
    "mu_max": _real(1e-10, 1e10, "largest barrier parameter (adaptive)"),
    "mu_target": _real(0.0, 1.0, "target barrier parameter"),
    "barrier_tol_factor": _real(1e-3, 1e3, "barrier subproblem tolerance factor"),
    "mu_linear_decrease_factor": _real(1e-3, 0.999, "monotone barrier linear decrease"),
    "mu_superlinear_decrease_power": _real(1.0, 2.0, "monotone barrier superlinear decrease"),
    "adaptive_mu_globalization": _choice("adaptive barrier globalisation", "kkt-error",
                                         "obj-constr-filter", "never-monotone-mode"),
    "fixed_mu_oracle": _choice("oracle when switching to monotone mode", "probing", "loqo",
                               "quality-function", "average_compl"),
    # initialisation
    "bound_push": _real(1e-12, 1.0, "initial distance from the bounds (absolute)"),
    "bound_frac": _real(1e-12, 0.5, "initial distance from the bounds (relative)"),
    "slack_bound_push": _real(1e-12, 1.0, "initial slack distance (absolute)"),
    "slack_bound_frac": _real(1e-12, 0.5, "initial slack distance (relative)"),
    "constr_mult_init_max": _real(0.0, 1e10, "largest initial constraint multiplier"),
    "bound_mult_init_val": _real(1e-12, 1e10, "initial bound multipliers"),
    "bound_mult_init_method": _choice("initial bound multipliers", "constant", "mu-based"),
    "least_square_init_primal": _choice("least-squares initial primal point", *_YES_NO),
    "least_square_init_duals": _choice("least-squares initial duals", *_YES_NO),
    "warm_start_init_point": _choice("start from the given primal and dual point", *_YES_NO),
    "warm_start_bound_push": _real(1e-20, 1.0, "warm-start bound push"),
    "warm_start_bound_frac": _real(1e-20, 0.5, "warm-start bound fraction"),
    "warm_start_slack_bound_push": _real(1e-20, 1.0, "warm-start slack push"),
    "warm_start_slack_bound_frac": _real(1e-20, 0.5, "warm-start slack fraction"),
    "warm_start_mult_bound_push": _real(1e-20, 1.0, "warm-start multiplier push"),
    # scaling
    "nlp_scaling_method": _choice("NLP scaling", "none", "gradient-based",
                                  "equilibration-based"),
    "nlp_scaling_max_gradient": _real(1e-6, 1e10, "gradient-based scaling target"),
    "nlp_scaling_min_value": _real(0.0, 1.0, "smallest scaling factor"),
    "obj_scaling_factor": _real(1e-10, 1e10, "objective scaling factor"),
    # step computation and line search
    "line_search_method": _choice("globalisation", "filter", "cg-penalty", "penalty"),
    "alpha_for_y": _choice("dual step size", "primal", "bound-mult", "min", "max", "full",
                           "min-dual-infeas", "safer-min-dual-infeas", "primal-and-full",
                           "dual-and-full", "acceptor"),
    "accept_every_trial_step": _choice("skip the line search", *_YES_NO),
    "max_soc": _int(0, 100, "second-order corrections per step"),
    "watchdog_shortened_iter_trigger": _int(0, 1000, "watchdog trigger"),
    "mehrotra_algorithm": _choice("Mehrotra predictor-corrector", *_YES_NO),
    "recalc_y": _choice("least-squares constraint multipliers each iteration", *_YES_NO),
    "hessian_approximation": _choice("Hessian", "exact", "limited-memory"),
    "limited_memory_max_history": _int(1, 500, "L-BFGS history"),
    "expect_infeasible_problem": _choice("quicker infeasibility detection", *_YES_NO),
    "start_with_resto": _choice("start in feasibility restoration", *_YES_NO),
    "required_infeasibility_reduction": _real(0.0, 0.999, "restoration target"),
    # linear algebra: MUMPS, the solver the casadi wheel ships
    "linear_solver": _choice("linear solver (only MUMPS ships with casadi)", "mumps"),
    "mumps_pivtol": _real(0.0, 1.0, "MUMPS pivot tolerance"),
    "mumps_pivtolmax": _real(0.0, 1.0, "MUMPS largest pivot tolerance"),
    "mumps_mem_percent": _int(0, 1000, "MUMPS workspace increase [%]"),
    "mumps_permuting_scaling": _int(0, 7, "MUMPS permuting scaling (MC64 job)"),
    "mumps_pivot_order": _int(0, 7, "MUMPS pivot ordering"),
    "mumps_scaling": _int(-2, 77, "MUMPS scaling"),
    "residual_ratio_max": _real(1e-14, 1e-5, "linear solves' relative residual before "
                                "iterative refinement stops (IPOPT refuses above 1e-5)"),
}
"""Option name -> its type, range and meaning. Every other option is refused."""

ACTS_ON_THE_MACHINE = {
    "output_file": "writes (truncates) a file",
    "file_print_level": "controls output_file",
    "option_file_name": "reads an options file",
    "hsllib": "loads a shared library",
    "pardisolib": "loads a shared library",
    "print_options_documentation": "prints to standard output",
    "print_user_options": "prints to standard output",
    "print_timing_statistics": "prints to standard output",
    "derivative_test": "prints to standard output",
}
"""Options refused with their reason (the rest of the unknown ones are refused as unknown)."""


def check(options: dict, path: str = "solver.ipopt") -> None:
    """A ProblemError naming ``path.<name>`` for the first option that is not allowed or
    whose value is out of its type or range (``config.options.check``)."""
    _check(options, path, ALLOWED, ACTS_ON_THE_MACHINE, "IPOPT")
