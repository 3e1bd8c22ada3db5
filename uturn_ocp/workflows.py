"""The public workflows: load a problem, solve its models, verify, sweep.

Each composes the layers below (config -> models -> ocp -> transcription -> solve ->
analysis / studies) and returns what a user reads: a ``Problem``, ``Result`` objects, a
``SweepResult``. The command line (``cli.py``) calls these and nothing deeper.
"""
from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import config
from .analysis import sensitivity
from .analysis.results import Result, result_of
from .analysis.verify import mesh_check, verify
from .config.schema import Problem
from . import ocp
from .models import registry
from .ocp.base import Start
from .solve import nlp, refinement, strategies
from .transcription import Structure
from .studies import run as run_sweep
from .studies.executors import side_by_side

__all__ = ["load_problem", "override", "solve", "solve_robust", "solve_models",
           "solve_and_verify", "default_models", "verify", "verify_all", "run_sweep"]


def load_problem(path: str | Path | None = None,
                 overrides: Mapping[str, Any] | None = None,
                 override_source: str = "<override>") -> Problem:
    """Read, override and validate a problem file (None: the bundled NVF problem): its schema,
    then its physics (``models.validity``). An error caused by an overridden value names
    ``override_source`` and that key."""
    source = str(config.default_path() if path is None else path)
    problem = config.load(path, overrides, override_source)
    return ocp.check(problem, source, overrides, override_source)


def override(problem: Problem, overrides: Mapping[str, Any],
             source: str = "<override>") -> Problem:
    """A new problem with dotted-path values replaced, validated like a file."""
    return ocp.check(config.override(problem, overrides, source), source, overrides, source)


def _warm(warm_start: Result | None) -> dict | None:
    return warm_start.warm if warm_start is not None and warm_start.success else None


def solve(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
          warm_start: Result | None = None, kind: str | None = None,
          fractions: np.ndarray | None = None, start: Start | None = None) -> Result:
    """Tightest U-turn of ``model`` for ``problem``: one attempt of the NLP solver
    (``solver.backend``; ``solve.nlp.solve``).

    ``warm_start``: a solved Result of the same structure to start from (primal and dual);
    ``kind``: the solver's option set (``solve.backends.KINDS``), by default 'warm' with a
    usable warm start and 'cold' without one; ``fractions``: interval lengths as fractions of
    T (None: the graded default mesh); ``start``: a start point (``ocp.Start``) instead of
    the default circle.
    """
    warm = warm_start.warm if warm_start is not None else None
    return result_of(nlp.solve(problem, model, intervals, warm, kind, fractions, start))


def solve_robust(problem: Problem, model: str = "four_wheel", intervals: int | None = None,
                 warm_start: Result | None = None, fractions: np.ndarray | None = None,
                 start: Start | None = None) -> Result:
    """:func:`solve` with retries: warm (from a successful ``warm_start``), then cold, then the
    fallback option set; ``Result.attempts`` lists them."""
    return result_of(strategies.solve_robust(problem, model, intervals, _warm(warm_start),
                                             fractions, start))


def default_models(problem: Problem) -> tuple[str, ...]:
    """The bicycle/four-wheel pair the problem's manoeuvre takes (``models.PAIR`` for the
    constant-speed U-turn, ``models.registry.FREE_PAIR`` for the free-speed manoeuvres), and
    the models whose optional sections the problem gives (``registry.defaults``: the roll
    model with a ``vehicle.suspension``)."""
    from .ocp import manoeuvre
    return registry.defaults(manoeuvre(problem).speed, problem)


def solve_models(problem: Problem, models=None, intervals: int | None = None,
                 starts: int = strategies.DEFAULT_STARTS, refine: bool | None = None,
                 sensitivities: bool = False, jobs: int = 1) -> dict:
    """{model name: Result} for each requested model (None: the manoeuvre's pair,
    :func:`default_models`): the best of the first ``starts`` start points
    (``solve.strategies.solve_starts``; for the U-turn the default two are the circle and the
    exit start, each with its retries; a free-speed manoeuvre has its default start only);
    ``Result.starts`` says what each found and whether they agreed. ``refine`` (None:
    ``transcription.refine``): then adaptive mesh refinement from that solution
    (``solve.refinement.refine``). ``sensitivities``: ``Result.sensitivities``, the derivatives
    of T, R_eff and W with respect to every design value from the KKT system of the final
    solution (``analysis.sensitivity``; None for a failed solve). ``jobs`` > 1: the models
    solve side by side in up to that many forked processes (``studies.executors.
    side_by_side``; the same results, and this process's NLP caches stay as they were).
    """
    models, tasks = _model_tasks(problem, models, intervals, starts, refine, sensitivities)
    return dict(zip(models, side_by_side(_solve_model, tasks, jobs, lost=_lost)))


def solve_and_verify(problem: Problem, models=None, intervals: int | None = None,
                     starts: int = strategies.DEFAULT_STARTS, refine: bool | None = None,
                     sensitivities: bool = False, jobs: int = 1,
                     **options) -> tuple[dict, dict]:
    """(:func:`solve_models`' {model name: Result}, :func:`verify_all`'s {model name:
    Verification}) in one pass: each model is verified (``options`` as
    ``analysis.verify.verify``) in the process that solved it, right after its solve, where
    its NLP is built and the mesh placement's last re-integration of the same solution is
    at hand, instead of in a second round of processes that build and integrate again. The
    same Results and Verifications as the two calls."""
    models, tasks = _model_tasks(problem, models, intervals, starts, refine, sensitivities)
    pairs = side_by_side(partial(_solve_and_verify, options), tasks, jobs,
                         lost=partial(_lost_and_verified, options))
    return dict(zip(models, (r for r, _ in pairs))), dict(zip(models, (v for _, v in pairs)))


def verify_all(results: dict, problem: Problem, jobs: int = 1, **options) -> dict:
    """{model name: Verification} for every Result in ``results`` (``options`` as
    ``analysis.verify.verify``); ``jobs`` > 1: the re-integrations side by side in up to that
    many forked processes, as :func:`solve_models` solves (the same Verifications)."""
    tasks = [(r, problem) for r in results.values()]
    return dict(zip(results, side_by_side(partial(verify, **options), tasks, jobs)))


def _model_tasks(problem: Problem, models, intervals: int | None, starts: int,
                 refine: bool | None, sensitivities: bool) -> tuple[list, list]:
    """(models, one :func:`_solve_model` task per model) of :func:`solve_models`, bad input
    refused before any model is solved."""
    refine = problem.transcription.refine if refine is None else refine
    models = default_models(problem) if models is None else models
    strategies.check_starts(starts)
    for m in models:
        registry.info(m)
        nlp.check_resources(Structure.of(problem, m, intervals), problem.solver.max_wall_time)
    return list(models), [(problem, m, starts, intervals, refine, sensitivities)
                          for m in models]


WORKER_DIED = "worker_died"
"""The status of a model whose side-by-side process died without a result."""


def _lost(task: tuple, why: str) -> Result:
    """The failed Result of a model of :func:`solve_models` whose process died (``why``):
    a status, not a crash; the other models keep theirs."""
    problem, model = task[:2]
    return Result.failure(problem.name, model, WORKER_DIED,
                          f"{why}; solve it alone (--jobs 1) or with more memory",
                          getattr(problem.manoeuvre, "heading_change", float("nan")),
                          manoeuvre=problem.manoeuvre.type)


def _lost_and_verified(options: dict, task: tuple, why: str) -> tuple:
    """:func:`_lost`'s Result of a model whose process died, and its Verification
    ('not_verified': no solution)."""
    result = _lost(task, why)
    return result, verify(result, task[0], **options)


def _solve_and_verify(options: dict, *task) -> tuple:
    """(Result, Verification) of one model of :func:`solve_and_verify`."""
    result = _solve_model(*task)
    return result, verify(result, task[0], **options)


def places_mesh(problem: Problem) -> bool:
    """Whether a solve places its mesh on the path limits (``transcription.place``; null: the
    manoeuvre's ``place_mesh``)."""
    from .ocp import manoeuvre
    setting = problem.transcription.place
    return manoeuvre(problem).place_mesh if setting is None else setting


def _solve_model(problem: Problem, model: str, starts: int, intervals: int | None,
                 refine: bool, sensitivities: bool) -> Result:
    """One model of :func:`solve_models`: its starts, refinement and sensitivities."""
    solution = strategies.solve_starts(problem, model, starts, intervals)
    if refine and solution.success:
        solution = refinement.refine(problem, model, first=solution, starts=starts)
    elif places_mesh(problem) and solution.success:
        solution = refinement.place(problem, model, first=solution, starts=starts,
                                    check=lambda s: mesh_check(result_of(s), problem),
                                    splits=problem.transcription.place_splits)
    result = result_of(solution)
    if sensitivities:
        result.sensitivities = sensitivity.of(solution)
    return result
