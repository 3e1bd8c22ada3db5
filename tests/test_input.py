"""Bad input is one line naming the file, key path, value and what is allowed; never a traceback.

The library raises :class:`ProblemError`; ``python -m uturn_ocp solve`` prints it on one stderr
line and exits 2, before anything is solved.
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

import uturn_ocp as uo
from uturn_ocp import cli, config
from uturn_ocp.config import Problem, ProblemError

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "uturn_ocp" / "problems"
NVF = BUNDLED / "nvf.yaml"
TABLE = BUNDLED / "nvf_dugoff_table.yaml"
CONVEX_KINK = [0.0, 850.0, 1600.0, 2500.0, 2800.0, 3250.0, 3600.0]  # slope 1.5 then 1.8


def _error(call) -> ProblemError:
    with pytest.raises(ProblemError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message
    return info.value


def _write(folder: Path, name: str, data) -> Path:
    path = folder / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _without(path: Path, dotted: str) -> dict:
    """The raw document at ``path`` with one dotted key deleted."""
    data = config.read_yaml(path)
    *parents, last = dotted.split(".")
    node = data
    for part in parents:
        node = node[part]
    del node[last]
    return data


# (problem file, key path, bad value); the value also goes into the file through an override
BAD_VALUES = [
    (NVF, "vehicle.mass", "heavy"),
    (NVF, "vehicle.mass", "400"),
    (NVF, "vehicle.mass", True),
    (NVF, "vehicle.mass", [400.0]),
    (NVF, "vehicle.mass", None),
    (NVF, "vehicle.mass", math.inf),
    (NVF, "vehicle.mass", 0),
    (NVF, "vehicle.mass", -3),
    (NVF, "vehicle.yaw_inertia", 0.0),
    (NVF, "vehicle.yaw_inertia", -110.0),
    (NVF, "vehicle.track_front", 0.0),
    (NVF, "vehicle.track_rear", -1.2),
    (NVF, "vehicle.wheelbase", 0.0),
    (NVF, "manoeuvre.speed", 0.0),
    (NVF, "manoeuvre.speed", -10.0),
    (NVF, "vehicle.weight_front", 0),
    (NVF, "vehicle.weight_front", 1),
    (NVF, "vehicle.weight_front", 1.2),
    (NVF, "vehicle.weight_front", -0.1),
    (NVF, "vehicle.load_transfer_front", 0),
    (NVF, "vehicle.load_transfer_front", 1),
    (NVF, "vehicle.load_transfer_front", 1.2),
    (NVF, "vehicle.load_transfer_front", -0.1),
    (NVF, "vehicle.max_steer", 0.0),
    (NVF, "vehicle.max_steer", math.pi / 2),
    (NVF, "vehicle.max_steer", 2.0),
    (NVF, "vehicle.max_steer_rate", 0.0),
    (NVF, "vehicle.max_steer_rate", -2.0),
    (NVF, "tyre.grip.k_mu", 0.1),    # convex grip curve
    (NVF, "tyre.grip.k_mu", -2.0),   # D(F_z) < 0 below the largest wheel load, 2276 N
    (NVF, "tyre.grip.k_mu", -1.3),
    (NVF, "tyre.grip.k_mu", math.nan),
    (NVF, "tyre.grip.type", "pacejka"),
    (NVF, "tyre.law.type", "brush"),
    (NVF, "tyre.law.shape", 1.0),
    (NVF, "tyre.law.shape", 2.0),
    (NVF, "tyre.law.shape", 2.5),
    (NVF, "tyre.law.alpha_peak", 0.0),
    (NVF, "manoeuvre.exit", "curvy"),
    (NVF, "transcription.intervals", 1),
    (NVF, "transcription.intervals", 60.5),
    (NVF, "transcription.grading", 1.0),
    (NVF, "transcription.grading", -0.1),
    (NVF, "solver.ipopt.max_cpu_time", [1.0]),
    (NVF, "name", 5),
    (TABLE, "tyre.grip.fy_max", CONVEX_KINK),
    (TABLE, "tyre.grip.fy_max", [0.0, 850.0, 1600.0, 2250.0, 2800.0, 3250.0]),
    (TABLE, "tyre.grip.fy_max", [0.0, 850.0, 1600.0, 2250.0, 2250.0, 3250.0, 3600.0]),
    (TABLE, "tyre.grip.fz", [0.0, 500.0, 400.0, 1500.0, 2000.0, 2500.0, 3000.0]),
    (TABLE, "tyre.grip.fz", [-500.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]),
    (TABLE, "tyre.grip.fz", [0.0, 500.0]),
    (TABLE, "tyre.law.slip_limit", 2.0),
]


@pytest.mark.parametrize("problem, key, value", BAD_VALUES,
                         ids=[f"{p.stem}:{k}={v!r}" for p, k, v in BAD_VALUES])
def test_bad_value_names_path_and_value(tmp_path, problem, key, value):
    """In a file, the error names the file; given as an override, the override's source."""
    path = _write(tmp_path, problem.name, config.apply_overrides(
        config.read_yaml(problem), {key: value}, str(problem)))
    err = _error(lambda: uo.load_problem(path))
    message = str(err)
    assert err.path == key
    assert message.startswith(f"{path}: {key}: ")
    assert repr(value) in message
    err = _error(lambda: uo.load_problem(problem, {key: value}, override_source="command line"))
    assert err.path == key and str(err).startswith(f"command line: {key}: ")


@pytest.mark.parametrize("key, allowed", [
    ("masss", "vehicle"),
    ("vehicle.masss", "mass"),
    ("vehicle.foo", "yaw_inertia"),
    ("tyre.grip.mu", "mu_nom"),
    ("tyre.law.peak", "alpha_peak"),
    ("manoeuvre.speeed", "speed"),
])
def test_unknown_key_lists_allowed_keys(key, allowed):
    message = str(_error(lambda: uo.load_problem(NVF, {key: 1})))
    assert f": {key}: unknown key; allowed keys: " in message
    assert allowed in message.split("allowed keys: ")[1]
    assert message.endswith("got 1")


def test_convex_grip_says_what_is_allowed():
    assert "<= 0" in str(_error(lambda: uo.load_problem(NVF, {"tyre.grip.k_mu": 0.1})))


def test_non_positive_grip_gives_the_allowed_bound():
    message = str(_error(lambda: uo.load_problem(NVF, {"tyre.grip.k_mu": -2.0})))
    assert "must be > -1.254" in message and "2276 N" in message


@pytest.mark.parametrize("key, expected", [
    ("tyre.grip.type", "'linear_load_sensitivity', 'table'"),
    ("tyre.law.type", "'magic_formula', 'dugoff'"),
])
def test_unknown_type_lists_the_types(key, expected):
    err = _error(lambda: uo.load_problem(NVF, {key: "foo"}))
    assert err.path == key and expected in str(err) and "'foo'" in str(err)


@pytest.mark.parametrize("problem, key", [
    (NVF, "vehicle.mass"),
    (NVF, "tyre"),
    (NVF, "manoeuvre.speed"),
    (NVF, "tyre.grip.type"),
    (NVF, "tyre.law.alpha_peak"),
    (TABLE, "tyre.grip.fy_max"),
])
def test_missing_required_key(tmp_path, problem, key):
    path = _write(tmp_path, "missing_key.yaml", _without(problem, key))
    err = _error(lambda: uo.load_problem(path))
    assert err.path == key
    assert str(err).startswith(f"{path}: {key}: required key is missing")


@pytest.mark.parametrize("text, expected", [
    ("vehicle: [unclosed\n", "malformed YAML"),
    ("name: nvf\n  vehicle: 1\n", "malformed YAML"),
    ("", "must be a mapping of keys to values, got None"),
    ("- vehicle\n- tyre\n", "must be a mapping of keys to values, got ['vehicle', 'tyre']"),
    ("just a string\n", "got 'just a string'"),
], ids=["unclosed", "bad-indent", "empty", "list", "scalar"])
def test_unreadable_document(tmp_path, text, expected):
    path = _write(tmp_path, "doc.yaml", text)
    message = str(_error(lambda: uo.load_problem(path)))
    assert message.startswith(f"{path}: ") and expected in message


def test_malformed_yaml_gives_the_position(tmp_path):
    path = _write(tmp_path, "doc.yaml", "name: nvf\nvehicle: [unclosed\n")
    assert "line 3, column 1" in str(_error(lambda: uo.load_problem(path)))


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    assert str(_error(lambda: uo.load_problem(path))) == f"{path}: file not found"


@pytest.mark.parametrize("assignment, key, value", [
    ("vehicle.foo=1", "vehicle.foo", 1),
    ("vehicle.mass=-3", "vehicle.mass", -3),
    ("vehicle.mass=heavy", "vehicle.mass", "heavy"),
    ("vehicle.mass.kg=3", "vehicle.mass", 400.0),
])
def test_set_override(assignment, key, value):
    err = _error(lambda: uo.load_problem(NVF, dict([cli.parse_assignment(assignment)])))
    assert err.path == key and repr(value) in str(err)


@pytest.mark.parametrize("assignment", ["vehicle.mass", "=3", "vehicle.mass=[1"])
def test_malformed_set(assignment):
    assert "--set" in str(_error(lambda: cli.parse_assignment(assignment)))


# --- the positive side -------------------------------------------------------------------

def test_bundled_problems_are_found():
    assert {p.name for p in uo.bundled_problems()} >= {p.name for p in BUNDLED.glob("*.yaml")}
    assert len(uo.bundled_problems()) >= 3


@pytest.mark.parametrize("path", sorted(BUNDLED.glob("*.yaml")), ids=lambda p: p.stem)
def test_bundled_problem_loads(path):
    assert isinstance(uo.load_problem(path), Problem)


def test_integer_for_float_is_accepted(tmp_path):
    text = NVF.read_text().replace("mass: 400.0", "mass: 400")
    assert "mass: 400 " in text
    problem = uo.load_problem(_write(tmp_path, "int_mass.yaml", text))
    assert problem.vehicle.mass == 400.0 and isinstance(problem.vehicle.mass, float)


def test_override_returns_a_new_validated_problem():
    original = uo.load_problem(NVF)
    heavy = uo.override(original, {"vehicle.mass": 450, "tyre.law.shape": 1.6})
    assert isinstance(heavy, Problem) and heavy is not original
    assert (heavy.vehicle.mass, heavy.tyre.law.shape) == (450.0, 1.6)
    assert (original.vehicle.mass, original.tyre.law.shape) == (400.0, 1.45)
    assert original == uo.load_problem(NVF)
    err = _error(lambda: uo.override(original, {"vehicle.mass": -1}))
    assert err.path == "vehicle.mass" and original.vehicle.mass == 400.0


@pytest.mark.parametrize("overrides", [
    {"vehicle.cg_height": 0.6},       # the inner wheels lift: a result, not bad input
    {"tyre.grip.k_mu": -1.25},        # just inside the positive-grip bound
    {"vehicle.load_transfer_front": 0.7},
], ids=["inner-wheel-lifts", "k_mu-near-bound", "load-transfer"])
def test_unusual_but_valid_cars_load(overrides):
    problem = uo.load_problem(NVF, overrides)
    key, value = next(iter(overrides.items()))
    section, field = key.rsplit(".", 1)
    node = problem
    for part in section.split("."):
        node = getattr(node, part)
    assert getattr(node, field) == value


# --- the command line --------------------------------------------------------------------

def _nvf_with(key: str, value) -> dict:
    return config.apply_overrides(config.read_yaml(NVF), {key: value}, str(NVF))


CLI_CASES = {
    "unknown-key": (lambda d: _write(d, "p.yaml", _nvf_with("vehicle.masss", 400.0)), [],
                    "vehicle.masss"),
    "wrong-type": (lambda d: _write(d, "p.yaml", _nvf_with("vehicle.mass", "heavy")), [],
                   "'heavy'"),
    "quoted-number": (lambda d: _write(d, "p.yaml", _nvf_with("vehicle.mass", "400")), [],
                      "'400'"),
    "weight-front": (lambda d: _write(d, "p.yaml", _nvf_with("vehicle.weight_front", 1.2)), [],
                     "vehicle.weight_front"),
    "convex-table": (lambda d: _write(d, "p.yaml", config.apply_overrides(
        config.read_yaml(TABLE), {"tyre.grip.fy_max": CONVEX_KINK}, "")), [], "tyre.grip.fy_max"),
    "grip-type": (lambda d: _write(d, "p.yaml", _nvf_with("tyre.grip.type", "foo")), [],
                  "tyre.grip.type"),
    "missing-key": (lambda d: _write(d, "p.yaml", _without(NVF, "vehicle.mass")), [],
                    "vehicle.mass"),
    "malformed": (lambda d: _write(d, "p.yaml", "vehicle: [unclosed\n"), [], "malformed YAML"),
    "empty": (lambda d: _write(d, "p.yaml", ""), [], "mapping"),
    "list": (lambda d: _write(d, "p.yaml", "- a\n- b\n"), [], "mapping"),
    "missing-file": (lambda d: d / "nope.yaml", [], "file not found"),
    "set-unknown-key": (lambda d: NVF, ["--set", "vehicle.foo=1"], "vehicle.foo"),
    "set-bad-value": (lambda d: NVF, ["--set", "vehicle.mass=-3"], "vehicle.mass"),
    "N-1": (lambda d: NVF, ["-N", "1"], "-N"),
}


@pytest.mark.parametrize("case", CLI_CASES)
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, case, cli_here):
    make, extra, expected = CLI_CASES[case]
    run = cli_here("solve", make(tmp_path), *extra, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], run.stderr
    assert run.stdout == ""
