"""Inputs refused up front (issue 24): exit 2, one line on stderr naming what was given and
what is allowed, no traceback, nothing written. Table-driven: (id, setup(tmp) -> arguments,
words the line must hold, paths under tmp that must not exist afterwards)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from uturn_ocp.studies.executors import max_workers

ROOT = Path(__file__).resolve().parents[1]
HAIRPIN = ROOT / "problems" / "nvf_hairpin.yaml"
NVF_TEXT = (ROOT / "problems" / "nvf.yaml").read_text()


def fifo(t: Path) -> Path:
    os.mkfifo(t / "a_fifo.yaml")
    return t / "a_fifo.yaml"


def file_with(t: Path, old: str, new: str) -> Path:
    assert old in NVF_TEXT
    (t / "car.yaml").write_text(NVF_TEXT.replace(old, new))
    return t / "car.yaml"


def setting(key, value, problem=None):
    return lambda t: ["solve", *([problem] if problem else []), "--set", f"{key}={value}"]


def on_fatrop(assignment):
    return lambda t: ["solve", "--set", "solver.backend=fatrop", "--set", assignment]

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
    # row 4: convergence takes the bound of solve -N
    ("convergence-beyond-the-largest-mesh",
     lambda t: ["convergence", "--intervals", "20,200,2000,20000", "--out", t / "c"],
     ["--intervals", "20000", ">= 2 and <= 5000"], ["c"]),
    ("solve-beyond-the-largest-mesh", lambda t: ["solve", "-N", 20000],
     ["transcription.intervals", "20000", ">= 2 and <= 5000"], []),
    # rows 5 and 6: every number in a physical range, named with its unit
    ("huge-grip", setting("tyre.grip.mu_nom", "1e308"), ["tyre.grip.mu_nom", ">= 0.01 and <= 5"], []),
    ("hairpin-huge-grip", setting("tyre.grip.mu_nom", "1e6", HAIRPIN),
     ["tyre.grip.mu_nom", ">= 0.01 and <= 5", "got 1000000.0"], []),
    ("huge-wheelbase", setting("vehicle.wheelbase", "1e308"), ["vehicle.wheelbase", "6 m"], []),
    ("huge-cg-height", setting("vehicle.cg_height", "1e308"), ["vehicle.cg_height", "2 m"], []),
    ("huge-yaw-inertia", setting("vehicle.yaw_inertia", "1e308"),
     ["vehicle.yaw_inertia", "kg m^2"], []),
    ("huge-front-track", setting("vehicle.track_front", "1e308"),
     ["vehicle.track_front", ">= 0.3 and <= 3 m"], []),
    ("huge-rear-track", setting("vehicle.track_rear", "1e308"),
     ["vehicle.track_rear", ">= 0.3 and <= 3 m"], []),
    ("one-kilogram-car", setting("vehicle.mass", 1),
     ["command line: vehicle.mass", ">= 50 and <= 5000 kg", "got 1"], []),
    ("nanometre-wheelbase", setting("vehicle.wheelbase", "1e-9"),
     ["vehicle.wheelbase", ">= 0.5 and <= 6 m", "got 1e-09"], []),
    ("one-watt-hairpin", setting("vehicle.powertrain.max_power", 1, HAIRPIN),
     ["vehicle.powertrain.max_power", ">= 1000 and <= 1e+06 W", "got 1"], []),
    ("tiny-steer-rate", setting("vehicle.max_steer_rate", "1e-9"),
     ["vehicle.max_steer_rate", "rad/s"], []),
    ("a-file-names-itself", lambda t: ["solve", file_with(t, "mass: 400.0", "mass: 1.0")],
     ["car.yaml: vehicle.mass", ">= 50 and <= 5000 kg"], []),
    # row 10: only regular files are read (a FIFO would hang the reader)
    ("fifo", lambda t: ["solve", fifo(t)], ["a_fifo.yaml", "not a regular file", "FIFO"], []),
    ("directory", lambda t: ["solve", t], ["cannot read the file"], []),
    # row 11: a wall-time limit too short for any build, in seconds
    ("millisecond-wall-time", setting("solver.max_wall_time", 0.001),
     ["solver.max_wall_time", ">= 1 and <= 86400 s", "got 0.001"], []),
    # row 12: the IPOPT allow-list's own reason
    ("ipopt-prints-documentation", setting("solver.ipopt", "{print_options_documentation: yes}"),
     ["solver.ipopt.print_options_documentation", "prints to standard output"], []),
    ("ipopt-unquoted-yes", setting("solver.ipopt", "{mehrotra_algorithm: yes}"),
     ["solver.ipopt.mehrotra_algorithm", "'yes', 'no'", "quote it"], []),
    ("ipopt-list-value", setting("solver.ipopt", "{max_soc: [1]}"),
     ["solver.ipopt.max_soc", "an integer in [0, 100]"], []),
    # IPOPT itself stops with an invalid option above its residual_ratio_singular (1e-5)
    ("ipopt-loose-residual-ratio", setting("solver.ipopt", "{residual_ratio_max: 1.0e-4}"),
     ["solver.ipopt.residual_ratio_max", "a number in [1e-14, 1e-05]", "got 0.0001"], []),
    # the NLP backend and its own allow-list (solve.backends, config.fatrop)
    ("unknown-backend", setting("solver.backend", "knitro"),
     ["solver.backend", "knitro", "'ipopt'", "'fatrop'"], []),
    ("fatrop-unknown-option", on_fatrop("solver.fatrop={bogus_option: 1}"),
     ["solver.fatrop.bogus_option", "not an allowed fatrop option", "mu_init"], []),
    ("fatrop-ipopt-only-option", on_fatrop("solver.fatrop={mu_strategy: adaptive}"),
     ["solver.fatrop.mu_strategy", "not an allowed fatrop option"], []),
    ("fatrop-negative-mu-init", on_fatrop("solver.fatrop={mu_init: -1}"),
     ["solver.fatrop.mu_init", "a number in [1e-20, 1000]"], []),
    ("fatrop-fractional-iterations", on_fatrop("solver.fatrop={max_iter: 2.5}"),
     ["solver.fatrop.max_iter", "an integer"], []),
    ("fatrop-options-with-ipopt", setting("solver.fatrop", "{mu_init: 0.1}"),
     ["solver.fatrop", "read only with solver.backend: fatrop", "'ipopt'"], []),
    ("ipopt-options-with-fatrop", on_fatrop("solver.ipopt={mu_init: 0.1}"),
     ["solver.ipopt", "read only with solver.backend: ipopt", "'fatrop'"], []),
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
