"""The one-line errors of bad input: a pydantic validation error translated into a
:class:`ProblemError` that names the key path, the value given and what is allowed (the whole
range of a bounded number with its unit, the members of a union, the allowed keys), and
:func:`parse`, which validates a mapping into a :class:`Problem` with them. It reads the
schema (``config.schema``) to find the field an error is at; the schema knows nothing of it."""
from __future__ import annotations

import re
from typing import Annotated, Any, get_args, get_origin

from pydantic import BaseModel, ValidationError

from . import fatrop, ipopt, tir
from .errors import NO_VALUE, ProblemError
from .schema import Problem, _annotation, _bare, _is_union, _members
from .unions import PluginUnion


def parse(data: Any, source: str = "<problem>") -> Problem:
    """Validate a plain mapping (e.g. from YAML) into a :class:`Problem` (schema only; a
    ``tyre.tir`` file is read and checked by ``config.tir``, its refusals naming the file)."""
    try:
        problem = Problem.model_validate(require_mapping(data, source))
    except ValidationError as exc:
        raise _from_pydantic(exc.errors(), source) from None
    try:
        check_solver_options(problem.solver)
    except ProblemError as exc:
        raise exc.with_source(source) from None
    if problem.tyre.tir is not None:  # a bad .tir is its own one-line error, from the file
        tir.cached_tir(problem.tyre.tir)
    return problem


ALLOW_LISTS = {"ipopt": ipopt.check, "fatrop": fatrop.check}
"""Each ``solver.backend`` and the check of its own options, ``solver.<backend>``."""


def check_solver_options(solver) -> None:
    """The options of the chosen backend against its allow-list; options given for another
    backend are refused (they would be silently unused)."""
    for name, check in ALLOW_LISTS.items():
        given = getattr(solver, name)
        if name == solver.backend:
            check(given)
        elif given:
            raise ProblemError(f"solver.{name}", given,
                               f"is read only with solver.backend: {name}, and solver.backend "
                               f"is {solver.backend!r}; remove solver.{name} or set "
                               f"solver.backend: {name}")


def require_mapping(data: Any, source: str) -> dict:
    """``data`` itself if it is a mapping (a YAML document must be one), else a ProblemError."""
    if not isinstance(data, dict):
        raise ProblemError("", data, "the document must be a mapping of keys to values", source)
    return data


_TYPES = {"string_type": "a string", "int_type": "an integer", "float_type": "a number",
          "finite_number": "a finite number", "bool_type": "true or false", "list_type": "a list",
          "dict_type": "a mapping", "model_type": "a mapping", "model_attributes_type": "a mapping"}
_BOUNDS = {"greater_than": "> {gt}", "greater_than_equal": ">= {ge}", "less_than": "< {lt}",
           "less_than_equal": "<= {le}", "too_short": "at least {min_length} items long"}


def _from_pydantic(errors: list[dict], source: str) -> ProblemError:
    """The first error pydantic found, as key path, value given and what is allowed."""
    err = errors[0]
    kind, ctx, value = err["type"], err.get("ctx", {}), err.get("input")
    path, owner, node = _walk(err["loc"])
    if kind in ("union_tag_invalid", "union_tag_not_found"):  # a bad or missing grip/law type
        key = ctx["discriminator"].strip("'")
        key = "type" if key.endswith("()") else key  # a callable discriminator reads ``type``
        path.append(key)
        value = value.get(key, NO_VALUE)
        allowed = "must be one of " + ", ".join(repr(_label(m)) for m in _members(node))
        allowed = allowed if value is not NO_VALUE else "required key is missing; " + allowed
    elif kind in _TYPES:  # a union reports one such error per member type
        wanted = [_TYPES[e["type"]] for e in errors
                  if e["type"] in _TYPES and _walk(e["loc"])[0] == path]
        allowed = "must be " + " or ".join(dict.fromkeys(wanted))
    elif kind in _BOUNDS:
        allowed = "must be " + (_range(owner, path[-1], node) or
                                _BOUNDS[kind].format(**{k: _fmt(v) for k, v in ctx.items()}))
    elif kind == "extra_forbidden":
        allowed = "unknown key; allowed keys: " + ", ".join(owner.model_fields)
    elif kind == "missing":
        allowed, value = "required key is missing", NO_VALUE
    elif kind == "literal_error":
        allowed = f"must be one of {ctx['expected']}"
    else:
        allowed = err["msg"][0].lower() + err["msg"][1:]
    return ProblemError(".".join(str(p) for p in path), value, allowed, source)


def _walk(loc: tuple) -> tuple[list, Any, Any]:
    """Follow a pydantic error location through the schema. Returns the key path without the
    labels pydantic inserts for union members (a grip/law tag, or 'str'/'int'/'float'), the
    model owning the last key (None if a list index or dict key) and the annotation there."""
    path: list = []
    owner, node = None, Problem
    for part in loc:
        members = [m for m in _members(node) if m is not type(None)] \
            if _is_union(node) else [_bare(node)]
        if len(members) > 1 or isinstance(node, PluginUnion):  # ``part`` tags the failed one
            node = next((m for m in members if _label(m) == part), None)
            continue
        node = members[0]
        path.append(part)
        if isinstance(node, type) and issubclass(node, BaseModel):
            owner, field = node, node.model_fields.get(part)
            node = _annotation(field) if field else None
        else:
            owner, node = None, (get_args(node) or (None,))[-1]
    return path, owner, node


def _label(member: Any) -> str:
    """How pydantic names a union member in an error location: its ``type`` tag or its name."""
    member = _bare(member)
    tag = getattr(member, "model_fields", {}).get("type")
    return get_args(tag.annotation)[0] if tag else getattr(member, "__name__", "")


def _range(owner: Any, key: Any, node: Any) -> str | None:
    """The whole allowed range of a bounded number with its unit (``>= 50 and <= 5000 kg``,
    ``> 0 and < 1``), or None where there is no field (a list item) or no bound."""
    field = owner.model_fields.get(key) if owner is not None else None
    if field is None:
        return None
    bounds = {}
    for constraint in [*field.metadata, *_metadata(field.annotation)]:
        for name in ("gt", "ge", "lt", "le"):
            if getattr(constraint, name, None) is not None:
                bounds[name] = getattr(constraint, name)
    found = re.search(r"\[([^\]]+)\]", field.description or "")
    unit = f" {found.group(1)}" if found and found.group(1) != "-" else ""
    parts = [_BOUNDS[kind].format(**{name: _fmt(bounds[name])})
             for name, kind in (("gt", "greater_than"), ("ge", "greater_than_equal"),
                                ("lt", "less_than"), ("le", "less_than_equal"))
             if name in bounds]
    return " and ".join(parts) + unit if parts else None


def _metadata(annotation: Any) -> list:
    """The constraints of an ``Annotated`` type (an Optional one's too)."""
    for member in (get_args(annotation) if _is_union(annotation) else (annotation,)):
        if get_origin(member) is Annotated:
            return [m for arg in get_args(member)[1:]
                    for m in (getattr(arg, "metadata", None) or [arg])]
    return []


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)
