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
    from uturn_ocp import cli

    def run(*args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()
        argv = [str(a) for a in args]
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["uturn_ocp", *argv], code, out, err)

    return run
