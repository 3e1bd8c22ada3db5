"""What the tests share: the command line as a user runs it (a subprocess), the command line
in this process (``cli.main``, for the fast tier: a subprocess costs a second of interpreter
start and imports), and the bundled problems by name."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from uturn_ocp import cli
from uturn_ocp.analysis import sensitivity
from uturn_ocp.solve import nlp, strategies
from uturn_ocp.config import bundled_problems

ROOT = Path(__file__).resolve().parents[1]
"""The checkout (the subprocesses import the package from here)."""


def env(**extra: str) -> dict:
    """This process's environment for a subprocess of the package: the checkout on the path,
    headless figures, one OpenMP thread, plus ``extra``."""
    return dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", OMP_NUM_THREADS="1",
                **extra)


def run(*args, cwd=None, timeout: float = 300, extra_env: dict | None = None,
        cpu_seconds: int | None = None):
    """``python -m uturn_ocp ARGS`` in a fresh process: a CompletedProcess (exit code, stdout,
    stderr). ``timeout`` [s] only stops a hung process (it is never what a test checks).
    ``cpu_seconds``: the process is killed (SIGXCPU, a negative exit code) once it has used
    that much CPU time, a bound on its work that other load on the machine does not move."""
    def limit():
        import resource
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds))

    return subprocess.run([sys.executable, "-m", "uturn_ocp", *map(str, args)],
                          capture_output=True, text=True, env=env(**(extra_env or {})),
                          cwd=cwd or ROOT, timeout=timeout,
                          preexec_fn=limit if cpu_seconds is not None else None)


def run_cli(args, capsys) -> tuple[int, str, str]:
    """The command line in this process: (exit code, stdout, stderr)."""
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


BUNDLED: dict[str, Path] = {p.stem: p for p in bundled_problems()}
"""The bundled problem files by name (``nvf``, ``nvf_hairpin``, ...)."""


def bundled(name: str) -> Path:
    """The bundled problem file ``name`` (its stem, e.g. ``nvf_dugoff_table``)."""
    return BUNDLED[name]


def road(problem):
    """The road of ``problem``'s manoeuvre (each free-speed manoeuvre builds its own)."""
    from uturn_ocp.ocp import manoeuvre
    return manoeuvre(problem).road(problem)


def straight_run_times(problem, model: str, intervals: int, length: float,
                       entry_speed: float) -> tuple[float, float]:
    """(T of ``problem``, T of the bundled acceleration run over ``length`` [m] from
    ``entry_speed`` [m/s]), each one solve of ``model`` on the same uniform mesh of
    ``intervals``: the oracle of a manoeuvre that reduces to a straight line."""
    import numpy as np
    import uturn_ocp as uo
    straight = uo.override(uo.load_problem(bundled("nvf_acceleration")),
                           {"manoeuvre.length": length, "manoeuvre.entry_speed": entry_speed})
    mesh = np.full(intervals, 1 / intervals)
    a, b = (uo.solve(p, model, intervals, fractions=mesh) for p in (problem, straight))
    assert a.success and b.success, (a.status, b.status)
    return a.final_time, b.final_time


def derivatives_of(problem, model, intervals=20):
    solution = strategies.solve_starts(problem, model, intervals=intervals)
    assert solution.success, solution.status
    return solution, sensitivity.of(solution)


def finite_difference(solution, key, step=1e-5):
    """Central differences of T and R_eff from warm re-solves on the same mesh and branch."""
    entry = dict(sensitivity.design_keys(solution.problem))[key]
    h = step * max(abs(entry), 1e-3)
    out = []
    for sign in (1, -1):
        s = nlp.solve(sensitivity.with_value(solution.problem, key, entry + sign * h),
                      solution.model, solution.transcription.intervals, warm=solution.warm,
                      fractions=solution.transcription.fractions(solution.P))
        assert s.success, (key, s.status)
        out.append(np.array([s.final_time, s.metrics()["effective_radius"]]))
    return (out[0] - out[1]) / (2 * h)


def assert_matches_finite_differences(solution, s, keys) -> None:
    """The KKT derivatives of T and R_eff (``s``, of ``solution``) with respect to each of
    ``keys`` equal the central differences of warm re-solves to 1e-4 relative (or 1e-6 of
    the elasticity's scale where the derivative is near zero)."""
    for key in keys:
        fd = finite_difference(solution, key)
        for i, out in enumerate(("final_time", "effective_radius")):
            kkt = s.entries[key].derivatives[out]
            scale = 1e-6 * s.values[out] / s.entries[key].value
            assert abs(kkt - fd[i]) <= 1e-4 * max(abs(fd[i]), scale), (key, out, kkt, fd[i])
