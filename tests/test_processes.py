"""Processes a sweep starts end with it, however it ends: SIGTERM is handled like Ctrl-C (the
finished rows kept, exit 143 and one line), and after a SIGKILL of the parent its workers end
too. Each sweep runs in a session of its own, so "no process of it" is "no live process in its
process group"."""
from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uturn_ocp.studies import CSV_NAME

ROOT = Path(__file__).resolve().parents[1]
# slow by construction: 200 points one after the other on each of 2 chains (continuation: a
# row as each point is solved), so the first rows are written long before the sweep could end
SWEEP = ["sweep", "--param", "vehicle.mass=300:500:200", "--model", "bicycle", "-N", "10",
         "--strategy", "continuation", "--workers", "2"]


def alive_in_group(pgid: int) -> list[int]:
    """The pids of the live (not zombie) processes of process group ``pgid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # state, ppid, pgrp, ...
        if int(fields[2]) == pgid and fields[0] not in "ZX":
            found.append(int(entry.name))
    return found


def start_sweep(out: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "uturn_ocp", *SWEEP, "--out", str(out)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def wait_for_rows(proc: subprocess.Popen, csv_path: Path, rows: int, timeout=120.0) -> None:
    """Until ``csv_path`` holds the header and ``rows`` rows (the workers are then running)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if csv_path.exists() and len(csv_path.read_text().splitlines()) > rows:
            return
        time.sleep(0.05)
    pytest.fail(f"no {rows} rows in {timeout} s")


def whole_rows(csv_path: Path) -> list[list[str]]:
    with open(csv_path, newline="") as fh:
        lines = list(csv.reader(fh))
    assert csv_path.read_bytes().endswith(b"\n")
    assert all(len(line) == len(lines[0]) for line in lines), "a torn row"
    return lines[1:]


def gone_within(pgid: int, seconds: float) -> list[int]:
    deadline = time.monotonic() + seconds
    while (left := alive_in_group(pgid)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_keeps_the_finished_rows_and_ends_every_worker(tmp_path):
    proc = start_sweep(tmp_path)
    wait_for_rows(proc, tmp_path / CSV_NAME, 1)
    assert len(alive_in_group(proc.pid)) >= 3  # the sweep and its two workers
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    said = [line for line in err.splitlines() if "terminated" in line]
    assert len(said) == 1 and "--resume" in said[0], err
    assert "Traceback" not in err
    assert gone_within(proc.pid, 5.0) == []
    rows = whole_rows(tmp_path / CSV_NAME)
    assert 1 <= len(rows) < 200


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_the_parent_ends_its_workers(tmp_path):
    proc = start_sweep(tmp_path)
    wait_for_rows(proc, tmp_path / CSV_NAME, 1)
    workers = [p for p in alive_in_group(proc.pid) if p != proc.pid]
    assert len(workers) >= 2
    proc.kill()
    proc.communicate(timeout=60)
    assert gone_within(proc.pid, 5.0) == []
    whole_rows(tmp_path / CSV_NAME)


FORKED_POOL = """
from uturn_ocp.solve import interrupts
from uturn_ocp.studies.executors import side_by_side
with interrupts.terminate_as_interrupt():   # as the command line runs
    print(side_by_side(abs, [(-1,), (-2,)], jobs=2))
"""


@pytest.mark.slow
def test_forked_workers_end_under_the_command_lines_sigterm_handler():
    """A forked worker inherits the command line's SIGTERM handler; the pool ends its workers
    with SIGTERM, so a worker must take SIGTERM's default action again, or the pool (and
    `solve --jobs`) waits for ever."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", FORKED_POOL], capture_output=True, text=True,
                          env=env, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == "[1, 2]", proc.stderr
