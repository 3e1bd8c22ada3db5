"""YAML -> validated, frozen :class:`Problem`; the errors bad input raises. Knows YAML and the
schema, nothing of the models."""
from .errors import NO_VALUE, ArgumentError, ProblemError
from .loader import (apply_overrides, bundled_problems, default_path, load, override,
                     parse_yaml, read_yaml)
from .messages import parse
from .schema import Problem, value_at

__all__ = ["NO_VALUE", "ArgumentError", "ProblemError", "apply_overrides", "bundled_problems",
           "default_path", "load", "override", "parse_yaml", "read_yaml", "Problem", "parse", "value_at"]
