"""Untrusted problem files and faults: nothing runs, nothing is lost, every error is one line.

Every case runs the command line (in this process, through ``cli.main``; a few also as a
subprocess) and checks the exit code, that stderr is one line naming the key, that there is
no traceback, and that no file was changed or left behind.
"""
from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import uturn_ocp as uo
from uturn_ocp import cli, config
from uturn_ocp.config import ProblemError
from uturn_ocp.solve import nlp
from uturn_ocp.studies import CSV_NAME, JSON_NAME

from helpers import ROOT, bundled, env, run, run_cli

NVF = bundled("nvf")
TABLE = bundled("nvf_dugoff_table")


def nvf_text(**sections) -> str:
    """The NVF problem as YAML text, with top-level sections replaced or added."""
    data = config.read_yaml(NVF)
    data.update(sections)
    return yaml.safe_dump(data)


def write(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


def snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


ALIAS_BOMB = "\n".join(
    ["name: bomb", "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    + ["description: *a8"])


def _victim(tmp):
    return write(tmp, "precious.txt", "do not empty me\n")


# (id, setup(tmp) -> command-line arguments, exit code, words that the stderr line must hold)
CASES = [
    # --- the cases of the issue ---
    ("ipopt-output-file-in-file",
     lambda t: ["solve", write(t, "p.yaml", nvf_text(solver={"ipopt": {"output_file": str(_victim(t))}}))],
     2, ["solver.ipopt.output_file", "writes"]),
    ("ipopt-output-file-by-set",
     lambda t: ["solve", "--set", f"solver.ipopt={{output_file: {_victim(t)}}}"],
     2, ["command line", "solver.ipopt.output_file"]),
    ("ipopt-unknown-option", lambda t: ["solve", "--set", "solver.ipopt={bogus_option: 1}"],
     2, ["solver.ipopt.bogus_option", "not an allowed IPOPT option"]),
    ("sweep-billion-points", lambda t: ["sweep", "--param", "vehicle.mass=300:500:1000000000",
                                        "--out", t / "s"], 2, ["COUNT", "100000"]),
    ("billion-laughs", lambda t: ["solve", write(t, "p.yaml", ALIAS_BOMB)],
     2, ["refused YAML", "aliases"]),
    ("duplicate-key", lambda t: ["solve", write(t, "p.yaml", NVF.read_text().replace(
        "  mass: 400.0", "  mass: 400.0\n  mass: 300.0"))], 2, ["duplicate key 'mass'", "line"]),
    ("exponent-float-is-a-number", lambda t: ["solve", "--set", "vehicle.mass=1e308"],
     2, ["command line", "vehicle.mass", "kg"]),
    ("heavy-car-names-the-mass", lambda t: ["solve", "--set", "vehicle.mass=3000"],
     2, ["command line: vehicle.mass", "< 1582 kg", "tyre.grip.k_mu = -0.2"]),
    ("slippery-tyre-names-mu", lambda t: ["solve", "--set", "tyre.grip.mu_nom=0.01"],
     2, ["command line: tyre.grip.mu_nom", "> 0.2552"]),
    ("resume-missing-directory", lambda t: ["sweep", "--param", "vehicle.mass=300:400:2",
                                            "--out", t / "nowhere", "--resume"],
     2, ["--resume", "no sweep.csv to resume"]),
    ("crawling-speed", lambda t: ["solve", "--set", "manoeuvre.speed=0.001"],
     2, ["manoeuvre.speed", ">= 2"]),
    ("huge-mesh", lambda t: ["solve", "-N", "5000", "--set", "solver.max_wall_time=1"],
     2, ["transcription.intervals", "5000", "solver.max_wall_time"]),
    # --- more of our own ---
    ("ipopt-option-file", lambda t: ["solve", "--set", "solver.ipopt={option_file_name: x.opt}"],
     2, ["solver.ipopt.option_file_name", "reads"]),
    ("ipopt-hsllib", lambda t: ["solve", "--set", "solver.ipopt={hsllib: /lib/libc.so.6}"],
     2, ["solver.ipopt.hsllib", "shared library"]),
    ("ipopt-pardisolib", lambda t: ["solve", "--set", "solver.ipopt={pardisolib: /x.so}"],
     2, ["solver.ipopt.pardisolib"]),
    ("ipopt-other-linear-solver", lambda t: ["solve", "--set", "solver.ipopt={linear_solver: ma57}"],
     2, ["solver.ipopt.linear_solver", "'mumps'"]),
    ("ipopt-negative-mu-init", lambda t: ["solve", "--set", "solver.ipopt={mu_init: -1}"],
     2, ["solver.ipopt.mu_init", "a number in"]),
    ("ipopt-fractional-iterations", lambda t: ["solve", "--set", "solver.ipopt={max_iter: 2.5}"],
     2, ["solver.ipopt.max_iter", "an integer"]),
    ("ipopt-prints-to-stdout", lambda t: ["solve", "--set",
                                          "solver.ipopt={print_timing_statistics: 'yes'}"],
     2, ["solver.ipopt.print_timing_statistics"]),
    ("dotted-output-file", lambda t: ["solve", "--set", f"solver.ipopt.output_file={_victim(t)}"],
     2, ["solver.ipopt.output_file"]),
    ("plain-alias", lambda t: ["solve", write(t, "p.yaml", nvf_text() + "x: &v 1\ny: *v\n")],
     2, ["aliases", "line"]),
    ("alias-in-set", lambda t: ["solve", "--set", "description=[&a x, *a]"],
     2, ["--set description", "aliases"]),
    ("oversized-file", lambda t: ["solve", write(t, "p.yaml", nvf_text() + "#" * (1 << 21))],
     2, ["larger than", "bytes"]),
    ("not-utf8", lambda t: ["solve", write(t, "p.yaml", b"name: \xff\xfe\n")], 2, ["UTF-8"]),
    ("too-deep", lambda t: ["solve", write(t, "p.yaml", "a: " + "[" * 100 + "]" * 100 + "\n")],
     2, ["nested deeper"]),
    ("impossible-date", lambda t: ["solve", write(t, "p.yaml", nvf_text() + "when: 2001-13-45\n")],
     2, ["malformed YAML"]),
    ("duplicate-nested-key", lambda t: ["solve", write(t, "p.yaml", NVF.read_text().replace(
        "    k_mu: -0.2", "    k_mu: -0.2\n    k_mu: -0.1"))], 2, ["duplicate key 'k_mu'"]),
    ("speeding", lambda t: ["solve", "--set", "manoeuvre.speed=1000"],
     2, ["manoeuvre.speed", "<= 100"]),
    ("negative-wall-time", lambda t: ["solve", "--set", "solver.max_wall_time=-1"],
     2, ["solver.max_wall_time", ">= 1", "s"]),
    ("million-point-grid", lambda t: ["sweep", "--param", "vehicle.mass=300:500:1000", "--param",
                                      "vehicle.cg_height=0.2:0.4:1000", "--out", t / "s"],
     2, ["--param", "at most 100000 points"]),
    ("nan-mass", lambda t: ["solve", "--set", "vehicle.mass=.nan"], 2, ["vehicle.mass"]),
    ("short-grip-table", lambda t: ["solve", TABLE, "--set", "tyre.grip.fz=[0, 1]"],
     2, ["tyre.grip.fz", "at least 3"]),
    ("unwritable-out", lambda t: ["solve", "-N", "10", "--out", "/proc/uturn_ocp_out"],
     2, ["--out", "cannot create"]),
    ("front-heavy-names-the-split", lambda t: ["solve", "--set", "vehicle.weight_front=0.95",
                                               "--set", "tyre.grip.k_mu=-0.7"],
     # D > 0 below F = 1000 (1 + 1.6/0.7) = 3286 N = 0.8373 m g
     2, ["command line: vehicle.weight_front", "between 0.1627 and 0.8373"]),
]


@pytest.fixture
def no_nlp(monkeypatch):
    """Building or solving an NLP in this process (or a process forked from it) fails the
    test: the calls are counted and raise. Yields the list of calls."""
    calls = []

    def refuse(name):
        def called(*args, **kwargs):
            calls.append(name)
            raise AssertionError(f"nlp.{name} was called: the input was not rejected up front")
        return called

    for name in ("transcription", "built", "solve"):
        monkeypatch.setattr(nlp, name, refuse(name))
    return calls


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_changes_nothing(case, tmp_path, capsys, no_nlp):
    name, setup, code, words = case
    work = tmp_path / "work"
    work.mkdir()
    args = setup(work)
    before = snapshot(work)
    got, out, err = run_cli(args, capsys)
    assert got == code, (got, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert snapshot(work) == before  # nothing changed, nothing left behind
    assert no_nlp == [], "rejected up front: no NLP built, nothing solved"


@pytest.mark.slow
def test_alias_bomb_is_refused_at_once_in_a_fresh_process(tmp_path):
    """At once: within 20 CPU-seconds (the interpreter and its imports take 1-3); walking the
    9^9 = 387 million leaves of the expanded document would take far longer, and the limit
    kills the process (a negative exit code)."""
    path = write(tmp_path, "bomb.yaml", ALIAS_BOMB)
    proc = run("solve", path, cwd=tmp_path, timeout=600, cpu_seconds=20)
    assert proc.returncode == 2 and "aliases" in proc.stderr, (proc.returncode, proc.stderr)
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_output_file_option_cannot_touch_a_file_in_a_fresh_process(tmp_path):
    victim = _victim(tmp_path)
    problem = write(tmp_path, "p.yaml", nvf_text(solver={"ipopt": {"output_file": str(victim)}}))
    proc = run("solve", problem, cwd=tmp_path)
    assert proc.returncode == 2 and "output_file" in proc.stderr
    assert victim.read_text() == "do not empty me\n"


@pytest.mark.slow
def test_a_short_grip_table_is_reported_not_silently_extrapolated(tmp_path, capsys):
    data = config.read_yaml(TABLE)
    data["tyre"]["grip"] = {"type": "table", "fz": [0.0, 300.0, 600.0],
                            "fy_max": [0.0, 520.0, 960.0]}
    path = write(tmp_path, "short.yaml", yaml.safe_dump(data))
    code, out, err = run_cli(["solve", path, "-N", "20", "--model", "four_wheel", "--json"],
                             capsys)
    assert code == 0
    info = json.loads(out)["results"]["four_wheel"]["grip_table"]
    assert info["range"] == [0.0, 600.0] and info["left"] is True
    assert info["wheels"]["rr"]["max_load"] > 600.0 and info["wheels"]["rr"]["seconds_outside"] > 0
    assert "leave the grip table" in err and "rr" in err
    code, out, err = run_cli(["solve", TABLE, "-N", "20", "--model", "four_wheel", "--json"],
                             capsys)
    assert code == 0 and json.loads(out)["results"]["four_wheel"]["grip_table"]["left"] is False
    assert "grip table" not in err


@pytest.mark.slow
def test_overrides_are_named_in_the_table_and_the_json(capsys):
    code, out, _ = run_cli(["solve", "-N", "10", "--model", "bicycle", "--set",
                            "vehicle.mass=350", "--set", "vehicle.cg_height=0.35"], capsys)
    assert code == 0
    assert out.splitlines()[0] == ("problem: nvf (+3 overrides: vehicle.mass=350, "
                                   "vehicle.cg_height=0.35, transcription.intervals=10)")
    code, out, _ = run_cli(["solve", "-N", "10", "--model", "bicycle", "--json"], capsys)
    data = json.loads(out)
    assert data["overrides"] == {"transcription.intervals": 10}
    columns = data["trajectory_columns"]["bicycle"]
    assert columns["t"] == "s" and columns["delta_rate"] == "rad/s" and columns["Fz_fl"] == "N"


# --- nothing torn -----------------------------------------------------------------------------

@pytest.mark.slow
def test_resume_repairs_a_torn_last_line_and_solves_that_point_again(tmp_path, capsys):
    args = ["sweep", "--param", "vehicle.mass=350:450:3", "-N", "20", "--model", "bicycle"]
    assert run_cli([*args, "--out", tmp_path / "whole"], capsys)[0] == 0
    whole = (tmp_path / "whole" / CSV_NAME).read_text().splitlines()
    cut = tmp_path / "cut"
    cut.mkdir()
    # a crash mid-write: two rows whole, the third torn halfway
    (cut / CSV_NAME).write_text("\n".join(whole[:3]) + "\n" + whole[3][: len(whole[3]) // 2])
    code, _, err = run_cli([*args, "--out", cut, "--resume"], capsys)
    assert code == 0, err
    rows = (cut / CSV_NAME).read_text().splitlines()
    assert len(rows) == len(whole) == 4
    assert all(len(r.split(",")) == len(whole[0].split(",")) for r in rows)
    summary = json.loads((cut / JSON_NAME).read_text())["summary"]
    assert summary["solves_recorded"] == 3 and summary["failed"] == 0
    point = {int(r.split(",")[0]) for r in rows[1:]}
    assert point == {0, 1, 2}


def _fill_disk(monkeypatch, after: int):
    """Every fsync after the first ``after`` fails as a full disk would."""
    calls = {"n": 0}
    real = os.fsync

    def fsync(fd):
        calls["n"] += 1
        if calls["n"] > after:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)
    monkeypatch.setattr(os, "fsync", fsync)


@pytest.mark.parametrize("after", [pytest.param(0, marks=pytest.mark.slow),
                                   pytest.param(2, marks=pytest.mark.slow),
                                   pytest.param(5, marks=pytest.mark.slow)])
def test_a_full_disk_during_solve_out_leaves_no_file(tmp_path, capsys, monkeypatch, after):
    out = tmp_path / "run"
    uo.solve_models(uo.load_problem(None, {"transcription.intervals": 10}))  # builds warm
    _fill_disk(monkeypatch, after)
    code, _, err = run_cli(["solve", "-N", "10", "--out", out, "--plot"], capsys)
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0] and "Traceback" not in err
    assert list(out.iterdir()) == []  # neither whole files nor temporary ones


@pytest.mark.slow
def test_a_full_disk_during_a_sweep_is_one_line_and_the_rows_so_far_are_kept(
        tmp_path, capsys, monkeypatch):
    out = tmp_path / "sweep"
    _fill_disk(monkeypatch, 4)  # the header, two rows and a chain state get written
    code, _, err = run_cli(["sweep", "--param", "vehicle.mass=350:450:4", "-N", "10",
                            "--model", "bicycle", "--out", out], capsys)
    assert code == 1, err
    assert len(err.strip().splitlines()) == 1 and "No space left on device" in err
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    rows = (out / CSV_NAME).read_text().splitlines()
    assert 1 <= len(rows) < 5 and all(r.count(",") == rows[0].count(",") for r in rows)


@pytest.mark.slow
def test_a_real_tiny_filesystem(tmp_path, capsys):
    """The same on a real 64 kB tmpfs (needs root and mount; skipped elsewhere)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True)
    if proc.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        code, _, err = run_cli(["solve", "-N", "10", "--out", mount / "run", "--plot"], capsys)
        assert code == 1 and "No space left on device" in err
        assert len(err.strip().splitlines()) == 1
        assert list((mount / "run").iterdir()) == []
    finally:
        subprocess.run(["umount", str(mount)])


# --- the library reports failure too ---------------------------------------------------------

@pytest.mark.slow
def test_an_unguarded_sweep_script_fails_loudly(tmp_path):
    script = write(tmp_path, "unguarded.py",
                   "import uturn_ocp as uo\n"
                   "problem = uo.load_problem()\n"
                   "uo.run_sweep(problem, [uo.Axis.linspace('vehicle.mass', 350, 450, 3)],\n"
                   "             out='sweeps/mass', workers=2, intervals=10)\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          env=env(), cwd=tmp_path, timeout=300)
    assert proc.returncode != 0
    assert "worker processes could not start" in proc.stderr
    assert "__name__ == '__main__'" in proc.stderr
    assert not (tmp_path / "sweeps").exists()  # nothing written: no NaN rows


# --- property-based: the loader never raises anything but ProblemError ----------------------

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 12, 10 ** 12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12)
KEYS = st.sampled_from([
    "name", "vehicle", "vehicle.mass", "vehicle.cg_height", "vehicle.load_transfer_front",
    "vehicle.max_steer", "tyre", "tyre.grip", "tyre.grip.type", "tyre.grip.k_mu",
    "tyre.grip.fz", "tyre.law", "tyre.law.type", "tyre.law.shape", "manoeuvre.speed",
    "manoeuvre.exit", "transcription", "transcription.intervals", "transcription.degree",
    "solver", "solver.ipopt", "solver.ipopt.mu_init", "solver.ipopt.output_file", "x.y"])


def _outcome(call) -> int:
    """0 for a valid problem, 2 for a ProblemError; anything else fails the test."""
    try:
        call()
    except ProblemError as exc:
        assert "\n" not in str(exc)
        return 2
    return 0


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(KEYS, VALUES, max_size=4))
def test_fuzz_overrides_never_raise_anything_else(changes):
    assert _outcome(lambda: uo.load_problem(NVF, changes)) in (0, 2)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(st.text(max_size=300))
def test_fuzz_raw_yaml_text(text):
    assert _outcome(lambda: config.parse_yaml(text, "fuzz")) in (0, 2)


@pytest.mark.slow
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(KEYS, st.text(max_size=40))
def test_fuzz_set_values(key, text):
    def load():
        overrides = dict([cli.parse_assignment(f"{key}={text}")])
        uo.load_problem(NVF, overrides, override_source="command line")
    assert _outcome(load) in (0, 2)


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(VALUES)
def test_fuzz_whole_documents(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("fuzz") / "doc.yaml"
    path.write_text(yaml.safe_dump(document))
    assert _outcome(lambda: uo.load_problem(path)) in (0, 2)


def test_docs_list_every_allowed_ipopt_option():
    from uturn_ocp.config.ipopt import ACTS_ON_THE_MACHINE, ALLOWED
    text = (ROOT / "docs" / "input.md").read_text()
    for name in (*ALLOWED, *ACTS_ON_THE_MACHINE):
        assert f"| `{name}` |" in text, name


def test_a_mesh_that_does_not_fit_in_memory_is_refused_before_it_is_built(monkeypatch):
    """With 1 GB available, N = 5000 (an estimated 2.5 GB: 100 MB + 0.12 MB per collocation
    point) is a ProblemError naming transcription.intervals and the estimate, raised before
    any build; the default mesh (0.12 GB) passes."""
    from uturn_ocp.solve import nlp
    from uturn_ocp.transcription import Structure
    monkeypatch.setattr(nlp, "available_memory", lambda: 1e9)
    problem = uo.load_problem()
    with pytest.raises(ProblemError) as info:
        nlp.check_resources(Structure.of(problem, "four_wheel", 5000), 1e4)
    text = str(info.value)
    assert "transcription.intervals" in text and "2.5 GB" in text and "5000" in text
    assert nlp.check_resources(Structure.of(problem, "four_wheel"), 1e4) is not None
