"""uturn_ocp: the tightest constant-speed U-turn of a Formula Student car, as optimal control.

    >>> import uturn_ocp as uo
    >>> problem = uo.load_problem()                       # the bundled NVF car
    >>> heavy = uo.override(problem, {"vehicle.mass": 450.0})
    >>> results = uo.solve_models(heavy)                  # {"bicycle": Result, "four_wheel": Result}
    >>> results["four_wheel"].effective_radius            # [m]
"""
from .loader import bundled_problems, default_path, load as load_problem, override
from .problem import Problem, ProblemError
from .result import Result, radius_ratio, report
from .solver import MODELS, solve, solve_models

__all__ = ["load_problem", "override", "bundled_problems", "default_path", "Problem",
           "ProblemError", "Result", "radius_ratio", "report", "MODELS", "solve", "solve_models"]
__version__ = "0.1.0"
