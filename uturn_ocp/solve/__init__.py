"""Solving the NLP: one call of the NLP solver (``nlp``, the solver a backend behind
``backends``: IPOPT, or fatrop opt-in), and the strategies that call it: retries and
multistart (``strategies``), mesh refinement (``refinement``); Ctrl-C handling
(``interrupts``)."""
from .backends import BACKENDS
from .backends.ipopt import IPOPT_STATUS, OPTION_SETS
from .nlp import Solution, built, solve, transcription
from .refinement import refine
from .strategies import MAX_STARTS, STARTS, solve_robust, solve_starts

__all__ = ["BACKENDS", "IPOPT_STATUS", "OPTION_SETS", "Solution", "built", "solve",
           "transcription", "refine", "MAX_STARTS", "STARTS", "solve_robust", "solve_starts"]
