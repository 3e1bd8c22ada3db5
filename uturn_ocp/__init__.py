"""uturn_ocp: the tightest constant-speed U-turn of a Formula Student car, as optimal control.

    >>> import uturn_ocp as uo
    >>> problem = uo.load_problem()                       # the bundled NVF car
    >>> heavy = uo.override(problem, {"vehicle.mass": 450.0})
    >>> results = uo.solve_models(heavy)                  # {"bicycle": Result, "four_wheel": Result}
    >>> results["four_wheel"].effective_radius            # [m]
    >>> sweep = uo.run_sweep(problem, [uo.Axis.linspace("vehicle.mass", 300, 500, 21)],
    ...                      out="sweeps/mass", workers=2)  # sweep.csv, sweep.json

The layers (docs/architecture.md): config -> models -> ocp -> transcription -> solve ->
analysis / studies -> report -> workflows -> cli.
"""
from .analysis.results import Result, radius_ratio
from .config import ArgumentError, Problem, ProblemError, bundled_problems, default_path
from .models import PAIR
from .report import report
from .studies import Axis, SweepResult
from .workflows import (load_problem, override, run_sweep, solve, solve_and_verify,
                        solve_models, solve_robust, verify, verify_all)

MODELS = PAIR
"""The paper's two models, ``("bicycle", "four_wheel")`` (``models.registry`` lists every
registered model)."""

__all__ = ["load_problem", "override", "bundled_problems", "default_path", "Problem",
           "ProblemError", "ArgumentError", "Result", "radius_ratio", "report", "MODELS",
           "solve", "solve_robust", "solve_models", "solve_and_verify", "verify", "verify_all",
           "Axis",
           "SweepResult", "run_sweep"]
from .version import __version__  # noqa: E402
