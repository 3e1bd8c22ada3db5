"""uturn_ocp: the tightest constant-speed U-turn of a Formula Student car, as optimal control.

    >>> import uturn_ocp as uo
    >>> problem = uo.load_problem()                       # the bundled NVF car
    >>> heavy = uo.override(problem, {"vehicle.mass": 450.0})
    >>> results = uo.solve_models(heavy)                  # {"bicycle": Result, "four_wheel": Result}
    >>> results["four_wheel"].effective_radius            # [m]
    >>> sweep = uo.run_sweep(problem, [uo.Axis.linspace("vehicle.mass", 300, 500, 21)],
    ...                      out="sweeps/mass", workers=2)  # sweep.csv, sweep.json
"""
from .loader import bundled_problems, default_path, load as load_problem, override
from .problem import Problem, ProblemError
from .result import Result, radius_ratio, report
from .solver import MODELS, solve, solve_models
from .sweep import Axis, SweepResult, run as run_sweep

__all__ = ["load_problem", "override", "bundled_problems", "default_path", "Problem",
           "ProblemError", "Result", "radius_ratio", "report", "MODELS", "solve", "solve_models", "Axis", "SweepResult", "run_sweep"]
__version__ = "0.1.0"
