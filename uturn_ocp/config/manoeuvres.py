"""What the manoeuvre schema classes share, and the ``manoeuvre`` union they are registered
into. Each manoeuvre's YAML class lives in its own module beside its structure class (the
constant-speed ``uturn`` in ``ocp/uturn.py``; the free-speed ``hairpin``, ``skidpad``,
``acceleration``, ``road_file``, ``lane_change`` and ``slalom`` in ``ocp/<name>.py``), and
``ocp.MANOEUVRES``' registration puts it into :data:`MANOEUVRE` (``config.schema.register``;
tests/test_architecture.py checks the schema's types are the registry's). Here: the entry speed
type and :class:`_Entry`, the base of the runs from an entry line, and the union's
discriminator, which reads a missing ``type`` as ``uturn``.
"""
from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from .frozen import _Frozen
from .unions import PluginUnion


EntrySpeed = Annotated[float, Field(gt=0.5, le=80)]


class _Entry(_Frozen):
    """What a run from an entry line says of its entry (the base of the manoeuvres that have
    one)."""

    entry_speed: EntrySpeed = Field(default=15.0, description="V at the entry line [m/s]")
    entry: Literal["fixed", "free"] = Field(
        default="fixed", description="fixed: V = entry_speed at the entry line; free: V <= "
        "entry_speed there [-]")


def _manoeuvre_tag(value: Any) -> str:
    """The manoeuvre's ``type`` (uturn when absent: files older than the free-speed types)."""
    if isinstance(value, dict):
        return value.get("type", "uturn")
    return getattr(value, "type", "uturn")


MANOEUVRE = PluginUnion("manoeuvre", _manoeuvre_tag)
"""The manoeuvre types, ``manoeuvre.type`` (``ocp.MANOEUVRES`` registers them)."""
