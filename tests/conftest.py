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
