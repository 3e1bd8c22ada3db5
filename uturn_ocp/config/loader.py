"""YAML -> Problem: the only module that reads YAML. Also dotted-path overrides.

``load(path)`` reads with a safe loader and validates against the schema; ``default_path()``
is the bundled NVF problem (shipped inside the package, so it works after a plain
``pip install``); ``override(problem, {"vehicle.mass": 350})`` returns a new, re-validated
problem. The physics of the values is checked a layer up (``models.validity``); the public
``uturn_ocp.load_problem`` and ``uturn_ocp.override`` do both.
"""
from __future__ import annotations

import copy
import re
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import NO_VALUE, ProblemError
from .files import read_bounded
from .messages import parse, require_mapping
from .schema import Problem

DEFAULT_PROBLEM = "nvf.yaml"


def bundled_problems() -> list[Path]:
    """Paths of the problems shipped with the package."""
    folder = resources.files("uturn_ocp") / "problems"
    return sorted(Path(str(p)) for p in folder.iterdir() if p.name.endswith(".yaml"))


def default_path() -> Path:
    return Path(str(resources.files("uturn_ocp") / "problems" / DEFAULT_PROBLEM))


MAX_FILE_BYTES = 1 << 20
"""Largest problem file read [bytes] (1 MiB; the bundled ones are under 2 kB)."""
MAX_DEPTH = 32
"""Deepest nesting of mappings and lists in a problem document."""

_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class _Refused(yaml.MarkedYAMLError):
    """A document this loader will not build (an alias, a duplicate key, too deep)."""


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, bounded: no aliases (no "billion laughs"), no duplicate keys, a
    nesting limit, and floats written with an exponent but no point (``1e308``, ``1e-3``)
    read as numbers, as YAML 1.2 does."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(problem=f"aliases (*{event.anchor}) are not allowed",
                           problem_mark=event.start_mark)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(problem=f"nested deeper than {MAX_DEPTH} levels",
                           problem_mark=self.peek_event().start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node.start_mark.line + 1)
            except TypeError:
                continue  # an unhashable key: the base constructor reports it
            if first != key_node.start_mark.line + 1:
                raise _Refused(problem=f"duplicate key {key!r} (first at line {first})",
                               problem_mark=key_node.start_mark)
        return super().construct_mapping(node, deep)


_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT,
                                    list("-+0123456789"))


def parse_yaml(text: str, source: str) -> Any:
    """The document in YAML ``text``; malformed or refused YAML is a one-line ProblemError
    from ``source`` giving the line and column."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        kind = "refused YAML" if isinstance(exc, _Refused) else "malformed YAML"
        raise ProblemError(where, NO_VALUE, f"{kind} ({exc.problem or 'syntax error'})",
                           source) from None
    except yaml.YAMLError as exc:
        raise ProblemError("", NO_VALUE, f"malformed YAML ({exc})", source) from None
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        # e.g. an impossible timestamp such as 2001-13-45
        raise ProblemError("", NO_VALUE, f"malformed YAML ({type(exc).__name__}: {exc})",
                           source) from None


def read_yaml(path: str | Path) -> Any:
    """The raw document in a YAML file; an unreadable, oversized or malformed file is a
    ProblemError."""
    path = Path(path)
    data = read_bounded(path, MAX_FILE_BYTES, "a problem file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ProblemError("", NO_VALUE, "cannot read the file (not UTF-8 text)",
                           str(path)) from None
    return parse_yaml(text, str(path))


def load(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None,
         override_source: str = "<override>") -> Problem:
    """Read, override and validate a problem file against the schema (None: the bundled NVF
    problem). An error about an overridden key names ``override_source`` as its source."""
    path = default_path() if path is None else Path(path)
    data = _resolve_files(read_yaml(path), path.resolve().parent)
    if overrides:
        data = apply_overrides(data, overrides, override_source)
    try:
        return parse(data, str(path))
    except ProblemError as exc:
        raise attributed(exc, overrides, override_source) from None


FILE_KEYS = ("file", "tir")
"""Keys whose value is a path (a road file, a tyre property file): a relative one is
relative to the problem file's folder."""


def _resolve_files(data: Any, folder: Path) -> Any:
    """``data`` with every relative path under a FILE_KEYS key made absolute against
    ``folder`` (the problem file's), so the problem means the same from any working
    directory."""
    if isinstance(data, dict):
        return {k: (str(folder / v) if k in FILE_KEYS and isinstance(v, str) and v
                    and not Path(v).is_absolute() else _resolve_files(v, folder))
                for k, v in data.items()}
    if isinstance(data, list):
        return [_resolve_files(v, folder) for v in data]
    return data


def override(problem: Problem, overrides: Mapping[str, Any], source: str = "<override>") -> Problem:
    """A new problem with dotted-path values replaced, validated against the schema."""
    data = apply_overrides(problem.model_dump(), overrides, source)
    return parse(data, source)


def attributed(exc: ProblemError, overrides: Mapping[str, Any] | None,
               source: str) -> ProblemError:
    """``exc`` with ``source`` as its source when its key is one of ``overrides`` (or lies
    under or above one): the error is about a value given there, not in the file."""
    keys = list(overrides or ())
    path = exc.path
    if path and any(path == k or path.startswith(k + ".") or k.startswith(path + ".")
                    for k in keys):
        return exc.with_source(source)
    return exc


def apply_overrides(data: Any, overrides: Mapping[str, Any], source: str) -> dict:
    """Deep-copied ``data`` with each dotted key set; the path must lead through mappings."""
    data = copy.deepcopy(require_mapping(data, source))
    for key, value in overrides.items():
        node = data
        parts = key.split(".")
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ProblemError(".".join(parts[: i + 1]), child,
                                   f"is not a section, cannot set {key}", source)
            node = child
        node[parts[-1]] = value
    return data
