"""The core's structure: imports flow one way through the layers, a model is one file and one
registry entry, the transcription collocates any OCP on a free or a fixed horizon, and library
errors name arguments, never command-line flags."""
from __future__ import annotations

import ast
import functools
import json
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import constant_mu
import even_split
import lagged_transfer
import quarter_turn
import uturn_ocp as uo
from uturn_ocp import cli
from uturn_ocp.models import TyreModel, registry, steady_state
from uturn_ocp.models.blocks import G
from uturn_ocp.models.layout import Entry, Layout
from uturn_ocp.ocp import Horizon, UTurn
from uturn_ocp.solve import nlp
from uturn_ocp.transcription import DirectCollocation, Structure

PACKAGE = Path(uo.__file__).resolve().parent
ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["version", "config", "output", "models", "ocp", "transcription", "solve", "analysis", "studies",
          "report", "workflows", "cli", "__main__"]
"""Bottom to top: a module may import from its own layer and those below, never above."""


@functools.cache
def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        out[".".join(parts)] = path
    return out


@functools.cache
def _nodes(path: Path) -> tuple[ast.AST, ...]:
    """Every node of the module at ``path`` (parsed once for all the tests here)."""
    return tuple(ast.walk(ast.parse(path.read_text())))


@functools.cache
def _imports(name: str, path: Path) -> frozenset[str]:
    """Package-internal modules imported anywhere in ``path`` (lazy imports included)."""
    modules = _modules()
    found = set()
    package = name.split(".")[:-1] if path.name != "__init__.py" else name.split(".")[:-1]
    for node in _nodes(path):
        targets = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                module = ".".join(base + ([node.module] if node.module else []))
            elif (node.module or "").startswith("uturn_ocp"):
                module = node.module[len("uturn_ocp."):] if "." in node.module else ""
            else:
                continue
            targets = [f"{module}.{a.name}".strip(".") for a in node.names] + [module]
        elif isinstance(node, ast.Import):
            targets = [a.name[len("uturn_ocp."):] for a in node.names
                       if a.name.startswith("uturn_ocp.")]
        for t in targets:
            while t and t not in modules and f"{t}.__init__" not in modules:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return frozenset(found)


def _layer(module: str) -> int:
    return LAYERS.index(module.split(".")[0])


@pytest.mark.slow
def test_imports_flow_one_way_through_the_layers():
    offences = []
    for name, path in _modules().items():
        if name == "__init__" or name.endswith("__init__"):
            continue  # a package's face re-exports its modules
        for target in _imports(name, path):
            if target != "__init__" and _layer(target) > _layer(name):
                offences.append(f"{name} imports {target}")
    assert not offences, offences


def test_the_import_graph_has_no_circle():
    graph = {n: {t for t in _imports(n, p) if not t.endswith("__init__") and t != "__init__"}
             for n, p in _modules().items() if not n.endswith("__init__")}
    done, stack = set(), []

    def visit(n):
        if n in stack:
            raise AssertionError("circle: " + " -> ".join(stack[stack.index(n):] + [n]))
        if n in done:
            return
        stack.append(n)
        for t in graph.get(n, ()):
            visit(t)
        stack.pop()
        done.add(n)

    for n in graph:
        visit(n)


MAX_MODULE_LINES = 450
"""Issue 21: a module owns one job; none is longer than this."""


def test_no_module_is_over_450_lines():
    lengths = {name: len(path.read_text().splitlines()) for name, path in _modules().items()}
    offenders = sorted(f"{name} ({n} lines)" for name, n in lengths.items()
                       if n > MAX_MODULE_LINES)
    assert not offenders, f"modules over {MAX_MODULE_LINES} lines: " + ", ".join(offenders)


def test_library_errors_name_arguments_not_flags():
    """Only cli.py speaks of flags: no string in a library raise starts like a flag."""
    offences = []
    for name, path in _modules().items():
        if name in ("cli", "__main__"):
            continue
        for node in _nodes(path):
            if isinstance(node, ast.Raise):
                for c in ast.walk(node):
                    if isinstance(c, ast.Constant) and isinstance(c.value, str) \
                            and c.value.lstrip().startswith("-"):
                        offences.append(f"{name}:{node.lineno}: {c.value!r}")
    assert not offences, offences


def test_a_library_error_names_the_argument_and_the_cli_the_flag():
    with pytest.raises(uo.ArgumentError) as info:
        uo.solve_models(uo.load_problem(), starts=0)
    assert "`starts`" in str(info.value) and "--" not in str(info.value)
    renamed = info.value.renamed(cli.flag, "command line")
    assert str(renamed).startswith("command line: --starts: must be an integer in 1..")


# --- a third model: one file and one registry entry ---------------------------------------------

@pytest.fixture
def even():
    registry.register(even_split.NAME, even_split.build, "four-wheel, even split", "tab:green")
    yield even_split.NAME
    registry.unregister(even_split.NAME)


@pytest.mark.slow
def test_a_registered_model_is_everywhere(even, tmp_path, capsys):
    problem = uo.load_problem()
    out = tmp_path / "run"
    code = cli.main(["solve", "--model", even, "-N", "20", "--json", "--out", str(out), "--plot"])
    assert code == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    assert list(data["results"]) == [even] and data["results"][even]["success"]
    header = (out / f"trajectory_{even}.csv").read_text().splitlines()[0].split(",")
    model = registry.build(even, TyreModel.of(problem.tyre))
    assert tuple(header) == ("t",) + model.x.names + model.u.names + model.z.names + model.y.names
    assert (out / "trajectory.png").stat().st_size > 10_000
    assert cli.main(["solve", "--model", even, "-N", "20"]) == 0
    table = capsys.readouterr().out
    assert even in table.splitlines()[1]
    # the sweep takes it too
    sweep = uo.run_sweep(problem, [uo.Axis("vehicle.mass", (380.0, 420.0))], models=[even],
                         intervals=20)
    assert [r["model"] for r in sweep.rows] == [even, even] and not sweep.failed


@pytest.mark.slow
def test_the_even_split_model_is_the_four_wheel_model_at_lambda_f_one_half(even):
    """Physics check of the added model: the same equations as the four-wheel model with
    vehicle.load_transfer_front = 0.5, so the same optimum."""
    problem = uo.load_problem()
    added = uo.solve(problem, even, 20)
    reference = uo.solve(uo.override(problem, {"vehicle.load_transfer_front": 0.5}),
                         "four_wheel", 20)
    assert added.success and reference.success
    assert added.effective_radius == pytest.approx(reference.effective_radius, rel=1e-8)
    assert added.final_time == pytest.approx(reference.final_time, rel=1e-8)


@pytest.fixture
def lagged():
    """``register(tau) -> name``: the lagged model with time constant tau [s], registered
    under a name of its own until the test ends."""
    names = []

    def register(tau):
        name = f"{lagged_transfer.NAME}_{len(names)}"
        registry.register(name, lagged_transfer.builder(name, tau), "four-wheel, lag",
                          "tab:green")
        names.append(name)
        return name
    yield register
    for name in names:
        registry.unregister(name)


def test_a_model_state_of_its_own_is_in_the_steady_state_and_the_start(lagged):
    """A state no manoeuvre knows (the lagged model's a_t): the steady turn solves for it from
    the declarations (a_t = a_y there, so the four-wheel model's limit), the U-turn's start
    ramps it in with the others and its scale is its declared nominal."""
    problem = uo.load_problem()
    tyre = TyreModel.of(problem.tyre)
    model = registry.build(lagged(0.05), tyre)
    assert model.x.names[-1] == "a_t" and "a_t" in steady_state.unknowns(model)
    ss = steady_state.numerical(problem, model)
    reference = steady_state.numerical(problem, registry.build("four_wheel", tyre))
    assert ss.success and ss.values["a_t"] == pytest.approx(ss.ay, rel=1e-9)
    assert ss.ay == pytest.approx(reference.ay, rel=1e-9)
    assert ss.Fz == pytest.approx(reference.Fz, rel=1e-8)
    tr = nlp._transcription(Structure.of(problem, model.name, 10))[0]
    manoeuvre = tr.ocp.manoeuvre
    guess = manoeuvre.reference(problem, model)[1]
    P = tr.parameters(problem, manoeuvre.scales(problem, guess))
    assert tr.values(P)["scale_a_t"] == G
    w0 = tr.start_point(P, manoeuvre.start(problem, guess))
    X = tr.nodes(w0, P)["X"]
    a_t, ay = X[:, model.x.index("a_t")], ss.ay
    assert a_t[0] == 0 and a_t.max() == pytest.approx(ay, rel=1e-12)


@pytest.mark.slow
@pytest.mark.slow
def test_a_fast_load_transfer_lag_is_the_four_wheel_model(lagged):
    """As the lag's time constant tau goes to 0 the lagged model becomes the four-wheel model:
    the optimal time's difference shrinks in proportion to tau (a_t trails a_y by about tau
    times its rate)."""
    problem = uo.load_problem()
    reference = uo.solve(problem, "four_wheel", 20)
    gaps = {}
    for tau in (1e-3, 1e-4):
        lagged_run = uo.solve(problem, lagged(tau), 20)
        assert reference.success and lagged_run.success
        gaps[tau] = abs(lagged_run.final_time / reference.final_time - 1)
        assert lagged_run.effective_radius == pytest.approx(reference.effective_radius,
                                                            rel=1e-5)
    assert gaps[1e-3] < 2e-4 and 5 < gaps[1e-3] / gaps[1e-4] < 20, gaps


def test_an_unregistered_model_is_refused(capsys):
    assert even_split.NAME not in registry.names()
    with pytest.raises(SystemExit) as info:
        cli.main(["solve", "--model", even_split.NAME])
    assert info.value.code == 2 and "invalid choice" in capsys.readouterr().err
    with pytest.raises(uo.ArgumentError, match="must be one of"):
        uo.solve(uo.load_problem(), even_split.NAME)


# --- a manoeuvre and a tyre law: one file and one registry call each ----------------------------

def _write(tmp_path, edit) -> Path:
    """The bundled problem as a file with ``edit(data)`` applied."""
    import yaml
    data = uo.load_problem().model_dump()
    edit(data)
    path = tmp_path / "problem.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _refusal(path, overrides=None) -> uo.ProblemError:
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(path, overrides)
    assert "\n" not in str(err.value)
    return err.value


@pytest.fixture
def quarter():
    from uturn_ocp import ocp
    ocp.register(quarter_turn.QuarterTurn)
    yield quarter_turn.NAME
    ocp.unregister(quarter_turn.NAME)


@pytest.fixture
def constant_mu_curve():
    from uturn_ocp.models import tyres
    tyres.register(constant_mu.ConstantMuCurve)
    yield constant_mu.NAME
    tyres.unregister(constant_mu.ConstantMuCurve)


def test_a_registered_manoeuvre_is_read_from_yaml(quarter, tmp_path):
    """tests/quarter_turn.py's YAML class is its own, in that file; one ``ocp.register`` call
    makes the schema take it: its keys, their bounds and units, overrides, and the usual
    one-line refusals."""
    from uturn_ocp import ocp
    from uturn_ocp.config.schema import unit_of, value_at

    def quarter_of(data, **keys):
        data["manoeuvre"] = {"type": quarter, "speed": 10.0, **keys}

    problem = uo.load_problem(_write(tmp_path, quarter_of))
    assert isinstance(problem.manoeuvre, quarter_turn.QuarterTurnSection)
    assert value_at(problem, "manoeuvre.heading_change") == pytest.approx(np.pi / 2)
    assert unit_of("manoeuvre.heading_change") == "rad"
    assert ocp.manoeuvre(problem) == quarter_turn.QuarterTurn()
    turned = uo.override(problem, {"manoeuvre.heading_change": 1.0})
    assert turned.manoeuvre.heading_change == 1.0 and turned.manoeuvre.type == quarter
    error = _refusal(_write(tmp_path, lambda d: quarter_of(d, exit="free")))
    assert error.path == "manoeuvre.exit"
    assert error.allowed == "unknown key; allowed keys: type, speed, heading_change"
    error = _refusal(_write(tmp_path, quarter_of), {"manoeuvre.heading_change": 2.0})
    assert (error.path, error.allowed, error.source) == (
        "manoeuvre.heading_change", "must be > 0 and <= 1.5708 rad", "<override>")
    error = _refusal(_write(tmp_path, lambda d: d["manoeuvre"].update(type="no_such_type")))
    assert error.allowed.endswith(", 'slalom', 'quarter_turn'")
    # the U-turn is unchanged beside it
    assert uo.load_problem().manoeuvre.type == "uturn"


@pytest.mark.slow
def test_the_quarter_turn_is_the_uturn_through_90_degrees(quarter):
    """Physics check of the added manoeuvre: the U-turn's NLP to a 90 deg course change."""
    data = uo.load_problem().model_dump()
    data["manoeuvre"] = {"type": quarter, "speed": 10.0}
    added = uo.solve(uo.config.parse(data), "bicycle", 20)
    reference = uo.solve(uo.override(uo.load_problem(), {"manoeuvre.heading_change": np.pi / 2}),
                         "bicycle", 20)
    assert added.success and reference.success
    assert added.final_time == pytest.approx(reference.final_time, rel=1e-8)


def test_a_registered_grip_curve_is_read_from_yaml(constant_mu_curve, tmp_path):
    """tests/constant_mu.py: one ``tyres.register`` call puts the law into GRIP_CURVES and its
    YAML class into the schema's ``tyre.grip`` union; D = mu F_z is the linear load
    sensitivity with k_mu = 0."""
    from uturn_ocp.models import tyres

    def grip(data, **keys):
        data["tyre"]["grip"] = {"type": constant_mu_curve, "mu": 1.4, **keys}

    problem = uo.load_problem(_write(tmp_path, grip))
    assert isinstance(problem.tyre.grip, constant_mu.ConstantMu)
    tyre = tyres.TyreModel.of(problem.tyre)
    assert isinstance(tyre.grip_curve, constant_mu.ConstantMuCurve)
    reference = tyres.linear_load_sensitivity(900.0, 1.4, 0.0, 1000.0)
    assert float(tyre.grip(900.0, {"mu_const": 1.4})) == pytest.approx(reference)
    error = _refusal(_write(tmp_path, lambda d: grip(d, k_mu=-0.1)))
    assert (error.path, error.allowed) == (
        "tyre.grip.k_mu", "unknown key; allowed keys: type, mu, longitudinal_ratio")
    error = _refusal(_write(tmp_path, lambda d: grip(d, mu="1.4")))
    assert (error.path, error.allowed) == ("tyre.grip.mu", "must be a number")
    assert uo.load_problem().tyre.grip.type == "linear_load_sensitivity"


def test_an_unregistered_manoeuvre_or_law_is_refused(tmp_path):
    """Registration does not leak out of a test: the fixtures took them out again."""
    from uturn_ocp import ocp
    from uturn_ocp.config import schema
    from uturn_ocp.models import tyres
    assert quarter_turn.NAME not in ocp.MANOEUVRES and quarter_turn.NAME not in \
        schema.members("manoeuvre")
    assert constant_mu.NAME not in tyres.GRIP_CURVES and constant_mu.NAME not in \
        schema.members("tyre.grip")
    error = _refusal(_write(tmp_path, lambda d: d.update(manoeuvre={"type": quarter_turn.NAME,
                                                                      "speed": 10.0})))
    assert error.path == "manoeuvre.type" and error.allowed == (
        "must be one of 'uturn', 'hairpin', 'skidpad', 'acceleration', 'road_file', "
        "'lane_change', 'slalom'")
    error = _refusal(_write(tmp_path, lambda d: d["tyre"].update(
        grip={"type": constant_mu.NAME, "mu": 1.4})))
    assert error.path == "tyre.grip.type" and error.allowed == (
        "must be one of 'linear_load_sensitivity', 'table', 'mf61'")


def test_a_plug_in_must_name_its_yaml_class_under_its_own_type():
    from typing import Literal

    from uturn_ocp import ocp
    from uturn_ocp.config.frozen import _Frozen
    from uturn_ocp.models import tyres

    class Misnamed(quarter_turn.QuarterTurn):
        name = "misnamed"  # its schema's type is still quarter_turn

    with pytest.raises(uo.ArgumentError, match="Literal"):
        ocp.register(Misnamed)
    class OtherSection(_Frozen):
        type: Literal["uturn"]

    class Other(quarter_turn.QuarterTurn):
        name, schema = "uturn", OtherSection  # a second class for a bundled type

    with pytest.raises(uo.ArgumentError, match="already"):
        ocp.register(Other)
    assert "misnamed" not in ocp.MANOEUVRES and ocp.MANOEUVRES["uturn"] is UTurn
    with pytest.raises(uo.ArgumentError, match="GripCurve, ForceLaw or CombinedModel"):
        tyres.register(quarter_turn.QuarterTurn)


def test_every_model_above_a_plug_in_union_is_rebuilt_with_it():
    """``schema.HOLDERS`` (rebuilt, inner first, when a member is registered) is every schema
    model with a plug-in field in it or in a model below it."""
    from pydantic import BaseModel

    from uturn_ocp.config import schema
    from uturn_ocp.config.unions import PluginUnion
    order: list = []

    def holds(model) -> bool:  # post-order: a model after the models below it
        found = False
        for field in model.model_fields.values():
            node = schema._annotation(field)
            found |= isinstance(node, PluginUnion)
            below = () if isinstance(node, PluginUnion) else \
                (schema._members(node) if schema._is_union(node) else (schema._bare(node),))
            found |= any(holds(m) for m in below
                         if isinstance(m, type) and issubclass(m, BaseModel))
        if found and model not in order:
            order.append(model)
        return found

    holds(schema.Problem)
    assert tuple(order) == schema.HOLDERS


@pytest.mark.slow
def test_every_bundled_type_is_in_the_schema_whatever_is_imported_first():
    """``uturn_ocp.config`` cannot import the layers that register the types, but importing
    any module of the package first runs ``uturn_ocp/__init__.py``, which imports them all:
    a fresh interpreter that imports only the loader loads every bundled problem."""
    import subprocess
    import sys
    code = ("import uturn_ocp.config.loader as loader\n"
            "from uturn_ocp.config import schema\n"
            "for path in loader.bundled_problems(): loader.load(path)\n"
            "print({path: list(schema.members(path)) for path in schema.UNIONS})\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-600:]
    from uturn_ocp.config import schema
    assert proc.stdout.strip() == str({path: list(schema.members(path))
                                       for path in schema.UNIONS})


# --- the transcription collocates any OCP, free or fixed horizon --------------------------------

@pytest.mark.slow
def test_fixed_horizon():
    """The U-turn's OCP on a fixed horizon T*, the free optimum's duration, minimising only
    the steer-rate regulariser: the free optimum is feasible for it, so the fixed-horizon
    optimum reaches the same boundary conditions at exactly T* with no more steering effort."""
    problem = uo.load_problem()
    N = 20
    free = nlp.solve(problem, "bicycle", N)
    assert free.success
    T_star = free.final_time
    ocp = free.transcription.ocp
    fixed = replace(ocp, horizon=Horizon(free=False, length="T_fixed"),
                    parameters=ocp.parameters + Layout.of(
                        Entry("T_fixed", "s", "the fixed horizon", derive=lambda p: T_star)),
                    objective=lambda T_scaled, g: 0)
    tr = DirectCollocation("radau", 4, N).transcribe(fixed)
    assert "T" not in tr.index and "scale_T" not in tr.ocp.scale_names
    _, _, P = nlp.parameters(problem, tr)
    solver = ca.nlpsol("fixed", "ipopt", tr.nlp, {"ipopt.print_level": 0, "print_time": False,
                                                   "ipopt.sb": "yes", "ipopt.tol": 1e-10})
    x0 = tr.start_point(P, free.polynomial().start())
    sol = solver(x0=x0, p=P, lbx=tr.lbw, ubx=tr.ubw, lbg=tr.lbg, ubg=tr.ubg)
    assert solver.stats()["success"]
    w = np.asarray(sol["x"]).ravel()
    traj = tr.sample(w, P)
    assert traj["t"][-1] == pytest.approx(T_star, rel=1e-12)
    assert traj["psi"][-1] + traj["beta"][-1] == pytest.approx(np.pi, abs=1e-8)
    for state in ("beta", "r", "delta"):
        assert traj[state][-1] == pytest.approx(0.0, abs=1e-9)
    effort = float(sol["f"])
    free_effort = free.objective - float(free.w[free.transcription.index["T"][0]])
    assert effort <= free_effort * (1 + 1e-6)


def test_a_layout_packs_and_unpacks_by_name():
    lay = Layout.of(Entry("a", "m"), Entry("b", "s", size=3), Entry("c"))
    v = lay.pack({"a": 1.0, "b": [2.0, 3.0, 4.0], "c": 5.0})
    assert v.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]
    back = lay.unpack(v)
    assert back["a"] == 1.0 and back["b"].tolist() == [2.0, 3.0, 4.0] and back["c"] == 5.0
    assert lay.pack({"a": 7.0}, default=0.0).tolist() == [7.0, 0, 0, 0, 0]
    with pytest.raises(KeyError, match="c"):
        lay.pack({"a": 1.0, "b": 0.0})
    with pytest.raises(ValueError, match="unique"):
        Layout.of("a", "a")
    assert lay.block(Layout.of(Entry("b", size=3), "c")) == slice(1, 5)


def test_the_uturn_structure_is_a_cache_key():
    problem = uo.load_problem()
    assert UTurn.of(problem) == UTurn("straight", "time")
    width = uo.override(problem, {"manoeuvre.objective": "width"})
    assert nlp.transcription(problem, "bicycle", 10) is nlp.transcription(problem, "bicycle", 10)
    assert nlp.transcription(width, "bicycle", 10) is not nlp.transcription(problem, "bicycle", 10)
    assert "W" in nlp.transcription(width, "bicycle", 10).index


def test_ci_runs_the_readme_test_command_verbatim():
    """The second Quick start command of the README (install and run the tests) is the line
    .ci/run runs, character for character."""
    import re
    from helpers import ROOT
    quick = (ROOT / "README.md").read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```sh\n(.*?)\n```", quick, re.S)
    assert len(commands) == 2 and "pytest" in commands[1], commands
    assert commands[1] in (ROOT / ".ci" / "run").read_text().splitlines()


def test_no_module_imports_the_package_root():
    """The root (uturn_ocp/__init__) imports every layer, so a module inside the package that
    imports a name of it (``from .. import __version__``, ``import uturn_ocp``), lazily too,
    closes an import circle through it; importing a submodule (``from . import config``) does
    not."""
    import ast
    root = Path(__file__).resolve().parents[1] / "uturn_ocp"
    offences = []
    for path in root.rglob("*.py"):
        if path == root / "__init__.py":
            continue
        package = path.parent  # the package a relative import starts from
        for node in _nodes(path):
            if isinstance(node, ast.Import):
                offences += [f"{path.relative_to(root)}:{node.lineno}" for a in node.names
                             if a.name == "uturn_ocp"]
                continue
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = package
                for _ in range(node.level - 1):
                    base = base.parent
                base = base.joinpath(*node.module.split(".")) if node.module else base
            elif node.module and node.module.split(".")[0] == "uturn_ocp":
                base = root.parent.joinpath(*node.module.split("."))
            else:
                continue
            if base != root:
                continue
            for alias in node.names:  # a submodule of the root is fine, a root name is not
                if not ((root / f"{alias.name}.py").exists() or (root / alias.name).is_dir()):
                    offences.append(f"{path.relative_to(root)}:{node.lineno} {alias.name}")
    assert not offences, offences


def test_every_registered_model_provides_the_columns_the_reports_read():
    from uturn_ocp.report import missing_columns
    tyre = TyreModel.of(uo.load_problem().tyre)
    for name in registry.names():
        model = registry.build(name, tyre)
        variable = "s" if registry.info(name).speed == "free" else "t"
        assert missing_columns(model, variable) == [], name


def test_every_manoeuvre_declares_its_speed_once_and_is_in_the_schema():
    """One class per manoeuvre type: its speed (the models it takes), its checks and its
    largest wheel load are its own; the schema's manoeuvre types are exactly the registry's."""
    from uturn_ocp import ocp
    from uturn_ocp.config import schema
    assert not hasattr(schema, "FREE_SPEED")
    assert schema.members("manoeuvre") == {name: kind.schema
                                           for name, kind in ocp.MANOEUVRES.items()}
    assert _allowed_types("manoeuvre") == list(ocp.MANOEUVRES)
    for name, kind in ocp.MANOEUVRES.items():
        assert kind.name == name and kind.speed in ("constant", "free"), name
        assert kind.schema.__module__ == kind.__module__, name  # its YAML class is its own
        assert registry.pair(kind.speed), name
        for method in ("of", "ocp", "check", "max_wheel_load", "reference", "scales", "start",
                       "metrics", "metric_weights"):
            assert callable(getattr(kind, method, None)), (name, method)



# --- tyre laws: one file and one registry entry each --------------------------------------------

def _allowed_types(path: str) -> list[str]:
    """The ``type``s the built problem schema takes at ``path``, read from the one-line error
    of a type it does not take (so the built schema is checked, not only the registry)."""
    import re
    data = uo.load_problem().model_dump()
    node = data
    for part in path.split(".")[:-1]:
        node = node[part]
    node[path.split(".")[-1]] = {"type": "no_such_type"}
    with pytest.raises(uo.ProblemError) as err:
        uo.config.parse(data)
    assert err.value.path == f"{path}.type", err.value
    return re.findall(r"'([a-z_0-9]+)'", err.value.allowed)


def _symbols(entries) -> dict:
    layout = Layout(tuple(entries))
    return layout.symbols("p")


TYRE_FILE_KEYS = ("tyre.tir", "tyre.scaling.", "tyre.pressure")
"""The keys of the tyre file's parts (``models/tyres/mf61_law.py``), which its grip curve,
law and combined model share."""


def test_every_tyre_law_keeps_its_contract_and_is_in_the_schema():
    """Each registered grip curve, lateral force law and combined-slip model is a hashable
    law object of its kind under its own YAML name, declares its parameters with their YAML
    sources and gives the behaviour the models call (symbolically); the schema's ``type``
    literals are exactly the registries' keys."""
    from uturn_ocp.config import schema
    from uturn_ocp.models import tyres
    for section, laws, kind in (("grip", tyres.GRIP_CURVES, tyres.GripCurve),
                                ("law", tyres.FORCE_LAWS, tyres.ForceLaw),
                                ("combined", tyres.COMBINED, tyres.CombinedModel)):
        assert schema.members(f"tyre.{section}") == {n: c.schema for n, c in laws.items()}
        assert _allowed_types(f"tyre.{section}") == list(laws), section
        for name, cls in laws.items():
            assert issubclass(cls, kind) and cls.name == name, (section, name)
            assert cls.schema.__module__ == cls.__module__, name  # its YAML class is its own
            law = cls()  # every law has a default structure (the smallest table)
            assert law == cls() and hash(law) == hash(cls()), name
            assert callable(cls.of), name
            assert all(isinstance(e, Entry) for e in law.params), name
            # its own section's keys, or the tyre file's (tyre.tir, tyre.scaling, tyre.pressure)
            assert all(e.source and e.source.startswith((f"tyre.{section}",) + TYRE_FILE_KEYS)
                       for e in law.params), name
    Fz, alpha, D = ca.SX.sym("Fz"), ca.SX.sym("alpha"), ca.SX.sym("D")
    for name, cls in tyres.GRIP_CURVES.items():
        curve = cls()
        p, q = _symbols(curve.params)
        assert not ca.Function("D", [Fz, p], [curve.grip(Fz, q)]).has_free(), name
        assert callable(curve.check) and callable(curve.load_range), name
        # the free-speed models read the longitudinal grip ratio of any grip curve
        assert "longitudinal_ratio" in cls.schema.model_fields, name
    for name, cls in tyres.FORCE_LAWS.items():
        law = cls()
        p, q = _symbols(law.params)
        f = ca.Function("Fy", [alpha, Fz, D, p], [law.force(alpha, Fz, D, q), law.slip_limit(q)])
        assert not f.has_free() and f.size1_out(0) == 1, name
        assert isinstance(cls.twice_differentiable, bool), name
    for name, cls in tyres.COMBINED.items():
        model = cls()
        assert isinstance(cls.slip_ratios, bool), name
        assert cls.lateral_laws is None or set(cls.lateral_laws) <= set(tyres.FORCE_LAWS), name
        p, q = _symbols(model.params + (Entry("mu_ratio"),))
        n = 2
        a, kappa, Fx, Fy0, D_x, Fz_ = (ca.SX.sym(s, n)
                                       for s in ("a", "k", "Fx", "Fy0", "Dx", "Fz"))
        Fy, residual = model.forces([a[i] for i in range(n)],
                                    [kappa[i] for i in range(n)] if cls.slip_ratios else [],
                                    [Fx[i] for i in range(n)], [Fy0[i] for i in range(n)],
                                    [D_x[i] for i in range(n)], q, [Fz_[i] for i in range(n)])
        assert Fy.shape == (n, 1) and residual.shape == ((n, 1) if cls.slip_ratios else (0, 1))
        assert not ca.Function("c", [a, kappa, Fx, Fy0, D_x, Fz_, p],
                               [Fy, residual]).has_free()
        if cls.slip_ratios:  # their bound and scale, and a start value
            assert "kappa_peak" in Layout(model.params).names, name
            assert cls.start_slip_ratio is not tyres.CombinedModel.start_slip_ratio, name


def test_no_module_branches_on_a_tyre_type_name():
    """A tyre law's behaviour is asked of its object (``TyreModel``, the registries), never
    found by comparing its YAML type name outside ``models/tyres`` and ``config``."""
    from uturn_ocp.models import tyres
    kinds = set(tyres.GRIP_CURVES) | set(tyres.FORCE_LAWS) | set(tyres.COMBINED)
    offences = []
    for name, path in _modules().items():
        if name.startswith(("models.tyres", "config")):
            continue
        for node in _nodes(path):
            if isinstance(node, ast.Compare) and any(
                    isinstance(c, ast.Constant) and c.value in kinds
                    for side in (node.left, *node.comparators) for c in ast.walk(side)):
                offences.append(f"{name}:{node.lineno}: {ast.unparse(node)}")
    assert not offences, offences


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "scripts").glob("*.py")
                                          if not p.name.startswith("_")))
def test_every_script_starts(script, tmp_path):
    """Each script imports what it uses from the package and its sibling scripts and answers
    --help without writing anything (a refactor that renames what a script imports fails
    here, not in a benchmark run; a script that took ``--help`` for a file name once wrote
    one into the checkout); one that needs an optional extra (`pip install ".[bench]"`) may
    say so instead."""
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / script), "--help"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    optional = "No module named 'rockit'" in proc.stderr
    assert proc.returncode == 0 or optional, proc.stderr[-600:]
    assert not any(tmp_path.iterdir()), sorted(p.name for p in tmp_path.iterdir())
