"""Named layouts of vectors: the only place a state, control, algebraic or parameter is found by
position.

A :class:`Layout` is an ordered tuple of :class:`Entry` (name, unit, description; a size for
vector-valued entries). It makes the CasADi symbols of a vector and packs and unpacks numeric
vectors by name (acados' ``model.x``, do-mpc's ``model.x['beta']``). Variables (states,
controls, algebraics) may name a ``limit``: the parameter that bounds their magnitude, which
the transcription also uses as their scale; the others declare a ``nominal`` magnitude, the
scale wherever the manoeuvre gives none. Every variable has a ``start`` value, which a start
point takes where its manoeuvre says nothing of it, and a state says whether it is a ``pose``
(where the car is, not how it moves: free in a steady state). Parameters name their ``source``: the YAML key
path the value comes from (``vehicle.mass``), and ``derive(problem)`` where the value is not
read there as it is; road data (``road``) are given per point by the transcription.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Entry:
    """One named element (or block, ``size`` > 1) of a vector, in SI units."""

    name: str
    unit: str = "-"
    description: str = ""
    size: int = 1
    limit: str | None = None
    """Variables: the parameter L with |value| <= L; the variable is scaled by L."""
    label: str | None = None
    """Variables with a limit: the limit's short name in reports (``steer``)."""
    nominal: float | None = None
    """Variables without a limit: their nominal magnitude [SI], the scale the transcription
    gives them where the manoeuvre gives none (``scale_<name>``)."""
    start: float = 0.0
    """Variables: the value [SI] of a start point where the manoeuvre's start does not give
    one (the model's own states, which no manoeuvre knows)."""
    pose: bool = False
    """States: a position or heading of the car, not a measure of its motion. A steady state
    leaves it free (it grows at a constant rate), a steady turn's unknowns are the others."""
    straight: bool = False
    """States: one that straight running is, 0 there (the sideslip, the yaw rate, the steer):
    a straight exit requires it 0 at the end, so that the car leaves running straight."""
    quadrature: bool = False
    """States: one that no equation or limit depends on, only its own derivative (distance and
    time along a road): the transcription integrates it by the collocation quadrature from the
    other states, a decision variable at the interval boundaries only
    (``transcription.interval``)."""
    source: str | None = None
    """Parameters: the YAML key path of the value (``vehicle.mass``)."""
    derive: Callable[[Any], Any] | None = None
    """Parameters: ``derive(problem) -> value`` when it is not the value at ``source``."""
    road: str | None = None
    """Parameters: the road quantity this entry is at each point (``curvature``). Not one
    value per problem but one per collocation point, given to the NLP as data by the
    transcription from the manoeuvre's road (``Road.data``); outside a transcription its value
    is 0 (a straight road)."""

    def value(self, problem) -> Any:
        """The value of a parameter for ``problem`` (its ``derive``, else the value at
        ``source``)."""
        if self.road is not None:
            return 0.0
        if self.derive is not None:
            return self.derive(problem)
        node = problem
        for part in self.source.split("."):
            node = getattr(node, part)
        return node


@dataclass(frozen=True)
class Layout:
    """An ordered, named vector layout."""

    entries: tuple[Entry, ...] = ()

    def __post_init__(self):
        names = [e.name for e in self.entries]
        if len(set(names)) != len(names):
            raise ValueError(f"layout names must be unique, got {names}")
        slices, start = {}, 0
        for e in self.entries:
            slices[e.name] = slice(start, start + e.size)
            start += e.size
        object.__setattr__(self, "_slices", slices)  # where each entry sits, once

    @classmethod
    def of(cls, *entries: Entry | str) -> "Layout":
        """A layout of entries (a plain string is a dimensionless scalar entry)."""
        return cls(tuple(e if isinstance(e, Entry) else Entry(e) for e in entries))

    def __add__(self, other: "Layout") -> "Layout":
        return Layout(self.entries + other.entries)

    def __iter__(self):
        return iter(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def __contains__(self, name: str) -> bool:
        return name in self.names

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.entries)

    @property
    def size(self) -> int:
        """Length of the vector [-]."""
        return sum(e.size for e in self.entries)

    def entry(self, name: str) -> Entry:
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(f"{name!r} is not in the layout {self.names}")

    def slice(self, name: str) -> slice:
        """Where ``name`` sits in the vector."""
        try:
            return self._slices[name]
        except KeyError:
            raise KeyError(f"{name!r} is not in the layout {self.names}") from None

    def block(self, sub: "Layout") -> slice:
        """Where the entries of ``sub`` sit in this vector (they must be contiguous, in order)."""
        first, last = self.slice(sub.names[0]), self.slice(sub.names[-1])
        if last.stop - first.start != sub.size or self.names[
                self.names.index(sub.names[0]):][:len(sub)] != sub.names:
            raise KeyError(f"{sub.names} are not a contiguous block of {self.names}")
        return slice(first.start, last.stop)

    def index(self, name: str) -> int:
        """Position of the scalar entry ``name``."""
        s = self.slice(name)
        if s.stop - s.start != 1:
            raise KeyError(f"{name!r} is a block of {s.stop - s.start}, not a scalar")
        return s.start

    # --- symbolic ---------------------------------------------------------------------------
    def symbols(self, prefix: str) -> tuple[ca.SX, dict]:
        """A fresh SX vector and ``{name: its element}`` (a column for blocks)."""
        v = ca.SX.sym(prefix, self.size)
        return v, self.split(v)

    def split(self, v) -> dict:
        """``{name: element}`` of a CasADi or numpy vector laid out like this."""
        return {e.name: (v[self.slice(e.name)] if e.size > 1 else v[self.index(e.name)])
                for e in self.entries}

    def stack(self, values: Mapping[str, Any]):
        """A CasADi column from ``{name: expression}`` in layout order (every entry given)."""
        return ca.vertcat(*[values[name] for name in self.names])

    # --- numeric ----------------------------------------------------------------------------
    def pack(self, values: Mapping[str, Any], default: float | None = None) -> np.ndarray:
        """The numeric vector of ``{name: value}``; a missing entry takes ``default`` (None: a
        KeyError)."""
        out = np.empty(self.size)
        for e in self.entries:
            if e.name in values:
                value = values[e.name]
            elif default is not None:
                value = default
            else:
                raise KeyError(f"no value for {e.name!r} of {self.names}")
            out[self._slices[e.name]] = value
        return out

    def unpack(self, vector) -> dict:
        """``{name: float}`` (a numpy array for blocks) of a numeric vector."""
        v = np.asarray(vector, dtype=float).ravel()
        if v.size != self.size:
            raise ValueError(f"vector of {v.size} for a layout of {self.size} ({self.names})")
        return {e.name: (v[self.slice(e.name)].copy() if e.size > 1 else float(v[self.index(e.name)]))
                for e in self.entries}

    def columns(self, matrix) -> dict:
        """``{name: column}`` of an (n, size) array of scalar entries, one row a sample."""
        m = np.asarray(matrix, dtype=float)
        return {e.name: m[:, self.index(e.name)] for e in self.entries}

    def rows(self, columns: Mapping[str, Iterable]) -> np.ndarray:
        """The (n, size) array of ``{name: column}``: :meth:`columns` inverted."""
        return np.column_stack([np.asarray(columns[name], float) for name in self.names])

    def complete(self, columns: Mapping[str, Any], n: int) -> dict:
        """``columns`` (name -> (n,) values) with every missing entry at its ``start`` value:
        a start point for a layout whose maker knows only some of its entries."""
        return {e.name: columns[e.name] if e.name in columns else np.full(n, e.start)
                for e in self.entries}

    def values(self, problem) -> np.ndarray:
        """The numeric parameter vector of ``problem`` (every entry's :meth:`Entry.value`)."""
        return self.pack({e.name: e.value(problem) for e in self.entries})
