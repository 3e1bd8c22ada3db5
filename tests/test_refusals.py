"""Inputs refused up front (issue 24): exit 2, one line on stderr naming what was given and
what is allowed, no traceback, nothing written. Table-driven: (id, setup(tmp) -> arguments,
words the line must hold, paths under tmp that must not exist afterwards)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from uturn_ocp.studies.executors import max_workers

CASES = [
    ("workers-beyond-the-cap",
     lambda t: ["sweep", "--param", "vehicle.mass=300:500:3", "--workers", 1000, "--out",
                t / "d"],
     ["--workers", "1000", f"from 1 to {max_workers()}", "per CPU core"], ["d"]),
    ("workers-zero", lambda t: ["sweep", "--param", "vehicle.mass=300:500:3", "--workers", 0,
                                "--out", t / "d"], ["--workers", "0"], ["d"]),
    ("resume-of-a-missing-directory-writes-nothing",
     lambda t: ["sweep", "--param", "vehicle.mass=300:400:2", "--resume", "--out",
                t / "missing_dir"], ["--resume", "no sweep.csv"], ["missing_dir"]),
]


def check_refused(cli_here, tmp_path, setup, words, absent):
    proc = cli_here(*setup(tmp_path))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for word in words:
        assert str(word) in lines[0], (word, lines[0])
    for name in absent:
        assert not (tmp_path / name).exists(), name
    return lines[0]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_refused_in_one_line_with_exit_2(case, tmp_path, cli_here):
    _, setup, words, absent = case
    check_refused(cli_here, tmp_path, setup, words, absent)


def test_never_more_workers_than_tasks(monkeypatch):
    from uturn_ocp.studies import executors
    started = []
    monkeypatch.setattr(executors, "ProcessPool", lambda n: started.append(n) or n)
    assert isinstance(executors.executor(2, None, tasks=1), executors.InProcess)
    assert executors.executor(2, None, tasks=5) == 2
    assert executors.executor(2, None, tasks=2) == 2 and started == [2, 2]
    with pytest.raises(executors.ArgumentError, match="from 1 to"):
        executors.executor(max_workers() + 1, None, tasks=1)
