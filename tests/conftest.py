import os
import subprocess

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OMP_NUM_THREADS", "1")


@pytest.fixture
def cli_here(capsys, monkeypatch):
    """The command line in this process, for the fast tier's bad-input cases (a subprocess
    costs a second of interpreter start and imports each): ``run(*args, cwd=None)`` ->
    CompletedProcess with the exit code, stdout and stderr. The subprocess tests of
    test_cli.py keep the command as a user runs it."""
    from helpers import run_cli

    def run(*args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()  # what earlier steps of the test printed
        code, out, err = run_cli(args, capsys)
        return subprocess.CompletedProcess(["uturn_ocp", *map(str, args)], code, out, err)

    return run


@pytest.fixture(scope="session")
def nvf_uturn():
    """The bundled U-turn solved at N = 20 for each model from its first start
    (``strategies.solve_starts``): the one solve that the fast tier's checks of a solved turn,
    its sensitivities and its figures share. {model: Solution}"""
    import uturn_ocp as uo
    from uturn_ocp.solve import strategies
    problem = uo.override(uo.load_problem(), {"transcription.intervals": 20})
    out = {model: strategies.solve_starts(problem, model, starts=1)
           for model in ("bicycle", "four_wheel")}
    assert all(s.success for s in out.values()), {m: s.status for m, s in out.items()}
    return out


def pytest_collection_modifyitems(config, items):
    """Parallel workers (pytest-xdist, ``--dist loadgroup``): the tests of a module that share
    a module-scoped fixture (a solve, a sweep) form one group and run on one worker, so each
    such fixture is computed once; every other test goes to whichever worker is free."""
    for item in items:
        defs = getattr(item, "_fixtureinfo", None)
        shared = [name for name, fixturedefs in (defs.name2fixturedefs.items() if defs else ())
                  if fixturedefs and fixturedefs[-1].scope == "module"]
        if shared:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
