"""The .tir reader refuses bad files in one line (exit 2, under a second each), reads the
format's comments, quotes and units, and the ``tyre`` command summarises and plots a file."""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from uturn_ocp.config.errors import ProblemError
from uturn_ocp.config.tir import MAX_TIR_BYTES, parse_tir, read_tir

ROOT = Path(__file__).resolve().parents[1]
FS = ROOT / "problems" / "tyres" / "fs_10in.tir"
FS_TEXT = FS.read_text()


def edited(t: Path, old: str, new: str) -> Path:
    assert old in FS_TEXT, old
    (t / "bad.tir").write_text(FS_TEXT.replace(old, new, 1))
    return t / "bad.tir"


def line_of(text: str, start: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith(start))


def truncated(t: Path) -> Path:
    cut = FS_TEXT.index("\nPKY1") + 1
    (t / "bad.tir").write_text(FS_TEXT[: cut + 14])  # ends inside the PKY1 line
    return t / "bad.tir"


def cut_at_section(t: Path) -> Path:
    (t / "bad.tir").write_text(FS_TEXT[: FS_TEXT.index("\nPKY1") + 1])  # whole lines, PKY1.. gone
    return t / "bad.tir"


def oversized(t: Path) -> Path:
    path = t / "big.tir"
    with open(path, "wb") as fh:
        fh.truncate(2 << 30)  # 2 GiB, sparse: nothing written
    return path


def fifo(t: Path) -> Path:
    os.mkfifo(t / "pipe.tir")
    return t / "pipe.tir"


CASES = [
    ("truncated", truncated, ["ends inside a line", "truncated"]),
    ("cut-at-a-line", cut_at_section, ["LATERAL_COEFFICIENTS.PKY1", "is missing", "line"]),
    ("wrong-fittyp", lambda t: edited(t, "FITTYP                   = 61",
                                       "FITTYP                   = 52"),
     ["MODEL.FITTYP", f"line {line_of(FS_TEXT, 'FITTYP')}", "61 (MF 6.1) or 62", "52"]),
    ("pac2002", lambda t: edited(t, "FITTYP                   = 61",
                                  "FITTYP                   = 6"),
     ["MODEL.FITTYP", "PAC2002", "not implemented"]),
    ("missing-coefficient", lambda t: edited(t, "PDY2                     = -0.2", ""),
     ["LATERAL_COEFFICIENTS.PDY2", "is missing", "starts at line"]),
    ("unknown-coefficient", lambda t: edited(t, "PDY2 ", "PDY9 "),
     ["LATERAL_COEFFICIENTS.PDY9", f"line {line_of(FS_TEXT, 'PDY2')}", "not an MF 6.1/6.2"]),
    ("nan", lambda t: edited(t, "PDY1                     = 1.6", "PDY1 = NaN"),
     ["LATERAL_COEFFICIENTS.PDY1", f"line {line_of(FS_TEXT, 'PDY1')}", "finite number",
      "NaN"]),
    ("overflow", lambda t: edited(t, "PDY1                     = 1.6", "PDY1 = 1e999"),
     ["LATERAL_COEFFICIENTS.PDY1", "finite number"]),
    ("bare-word", lambda t: edited(t, "TYRESIDE                 = 'LEFT'", "TYRESIDE = LEFT"),
     ["MODEL.TYRESIDE", "a number or a quoted string"]),
    ("non-si-length", lambda t: edited(t, "LENGTH                   = 'meter'",
                                        "LENGTH = 'mm'"),
     ["UNITS.LENGTH", "'meter'", "only SI units"]),
    ("duplicate-key", lambda t: edited(t, "PDY3 ", "PDY2 "),
     ["LATERAL_COEFFICIENTS.PDY2", "appears twice", f"line {line_of(FS_TEXT, 'PDY2')}"]),
    ("unknown-section", lambda t: edited(t, "[VERTICAL]", "[VERTICALS]"),
     ["[VERTICALS]", "not a section", "did you mean [VERTICAL]"]),
    ("speed-dependent-friction", lambda t: edited(t, "LMP                      = 1",
                                                   "LMP = 1\nLMUV = 0.1"),
     ["SCALING_COEFFICIENTS.LMUV", "must be 0"]),
    ("over-the-size-limit", oversized, ["larger than", str(MAX_TIR_BYTES)]),
    ("a-directory", lambda t: t, ["not a regular file", "directory"]),
    ("a-fifo", fifo, ["not a regular file", "FIFO"]),
    ("absent", lambda t: t / "nothing.tir", ["file not found"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_a_bad_tir_is_one_line_and_exit_2_in_under_a_second(case, tmp_path, cli_here):
    _, setup, words = case
    path = setup(tmp_path)
    start = time.perf_counter()
    proc = cli_here("tyre", path)
    took = time.perf_counter() - start
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith(f"error: {path}"), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert took < 1.0, took
    assert proc.stdout == ""


def test_comments_quotes_and_units_are_read():
    text = ("[UNITS]\nLENGTH = 'meter' $ a comment\nFORCE='newton'\nANGLE = 'radians'\n"
            "MASS = 'kg'\nTIME = 'second'\nPRESSURE = 'psi' ! psi is converted\n"
            "!: a header comment = with an equals sign\n")
    tir = read_tir(FS)
    body = FS_TEXT[FS_TEXT.index("[MODEL]"):].replace("83000", "12")
    parsed = parse_tir(text + "$ a whole-line comment\n" + body, "psi.tir")
    assert parsed.value("UNITS", "PRESSURE") == "psi"
    assert parsed.value("OPERATING_CONDITIONS", "NOMPRES") == pytest.approx(12 * 6894.757293168)
    assert parsed.value("VERTICAL", "FNOMIN") == tir.value("VERTICAL", "FNOMIN") == 1000.0
    assert parsed.lines["LATERAL_COEFFICIENTS.PKY1"] > 0
    assert tir.model == "MF 6.1" and tir.value("MODEL", "TYRESIDE") == "LEFT"


def test_mf62_and_crlf_line_ends_are_read():
    text = FS_TEXT.replace("= 61 ", "= 62 ").replace("\n", "\r\n")
    tir = parse_tir(text, "mf62.tir")
    assert tir.model == "MF 6.2" and tir.coefficients() == read_tir(FS).coefficients()


def test_pressure_terms_are_optional_and_zero():
    text = "\n".join(line for line in FS_TEXT.splitlines()
                     if not line.startswith(("PPX", "PPY"))) + "\n"
    p = parse_tir(text, "no_pressure.tir").coefficients()
    assert all(p[k] == 0.0 for k in ("PPX1", "PPX4", "PPY1", "PPY5"))


def test_an_error_names_the_file_key_line_value_and_what_is_allowed():
    with pytest.raises(ProblemError) as info:
        parse_tir(FS_TEXT.replace("PKY4                     = 2.0", "PKY4 = 'two'"), "x.tir")
    n = line_of(FS_TEXT, "PKY4")
    assert str(info.value) == (f"x.tir: LATERAL_COEFFICIENTS.PKY4 (line {n}): must be a number,"
                               " got 'two'")


@pytest.mark.slow
def test_tyre_command_draws_the_curves(tmp_path, cli_here):
    out = tmp_path / "fs.png"
    proc = cli_here("tyre", FS, "--plot", out)
    assert proc.returncode == 0, proc.stderr
    assert "mu_y = 1.600" in proc.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tyre_command_prints_the_summary(cli_here):
    proc = cli_here("tyre", FS)
    assert proc.returncode == 0, proc.stderr
    assert "mu_y = 1.600" in proc.stdout and "K_ya = -30991 N/rad" in proc.stdout
    proc = cli_here("tyre", FS, "--json")
    data = json.loads(proc.stdout)
    assert data["model"] == "MF 6.1" and data["mu_y"] == pytest.approx(1.6)
    assert data["load_sensitivity"] == pytest.approx(-0.2)
    assert [r["Fz"] for r in data["loads"]] == [500.0, 1000.0, 1500.0, 2000.0]
    assert len(proc.stdout.strip().splitlines()) > 1 and proc.stderr == ""
