"""The schema's plug-in unions: a field of the problem schema whose value is one of several
YAML classes picked by their ``type`` (``manoeuvre``, ``tyre.grip``, ``tyre.law``,
``tyre.combined``), with the classes registered at run time by the layer that owns them.

A plug-in's YAML class lives in the plug-in's own module (a manoeuvre's in ``ocp/<name>.py``, a
tyre law's in ``models/tyres/<law>.py``), above this layer; config cannot import it. So the
field is annotated ``Annotated[Any, union]`` with a :class:`PluginUnion`, which gives pydantic
the discriminated union of its members at the time the schema is built, and
``config.schema.register`` rebuilds the models that hold such a field when a member is added
or removed. The registries of the owning layers (``ocp.MANOEUVRES``, ``models.tyres``) call it,
so their one registry line is also what puts a class into the schema.
"""
from __future__ import annotations

from typing import Annotated, Any, Callable, Literal, Union, get_args, get_origin

from pydantic import BaseModel, Discriminator, Tag
from pydantic_core import PydanticCustomError, core_schema

from .errors import ArgumentError


def tag_of(cls: type) -> str:
    """The ``type`` literal of a YAML class (``Literal["hairpin"]`` -> ``"hairpin"``)."""
    field = getattr(cls, "model_fields", {}).get("type")
    args = get_args(field.annotation) if field is not None else ()
    if field is None or get_origin(field.annotation) is not Literal or len(args) != 1:
        raise ArgumentError("cls", cls, "must be a schema class with a field `type: "
                                        "Literal[\"<name>\"]`, its YAML type")
    return args[0]


class PluginUnion:
    """The members of one plug-in union, in registration order (the order an error lists
    them in), and its pydantic schema (``__get_pydantic_core_schema__``).

    ``discriminator`` is the key that picks the member (``"type"``) or a callable of the raw
    value that returns its tag (the manoeuvre's, which reads a missing ``type`` as
    ``uturn``)."""

    def __init__(self, path: str, discriminator: str | Callable[[Any], str] = "type"):
        self.path = path
        self.discriminator = discriminator
        self._members: dict[str, type[BaseModel]] = {}

    @property
    def members(self) -> dict[str, type[BaseModel]]:
        """Tag -> YAML class (a copy)."""
        return dict(self._members)

    def add(self, *classes: type[BaseModel]) -> None:
        """Add ``classes`` under their ``type``s, all or (an error) none."""
        tags = [tag_of(cls) for cls in classes]
        for tag, cls in zip(tags, classes):
            if self._members.get(tag, cls) is not cls:
                raise ArgumentError("cls", cls, f"names the {self.path} type {tag!r}, which "
                                                f"{self._members[tag].__qualname__} has already")
        self._members.update(zip(tags, classes))

    def remove(self, tag: str) -> None:
        self._members.pop(tag, None)

    def annotation(self) -> Any:
        """The discriminated union as a typing annotation (two members or more)."""
        members = tuple(Annotated[cls, Tag(tag)] for tag, cls in self._members.items())
        return Annotated[Union[members], Discriminator(self.discriminator)]

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> Any:
        if len(self._members) > 1:
            return handler.generate_schema(self.annotation())
        if self._members:  # typing collapses a Union of one member; tag it all the same
            return core_schema.tagged_union_schema(
                {tag: handler.generate_schema(cls) for tag, cls in self._members.items()},
                self.discriminator)
        path = self.path

        def refuse(value: Any) -> Any:  # the package half imported: nothing registered yet
            raise PydanticCustomError("no_members", f"No {path} type is registered (the "
                                                    f"registries of uturn_ocp register them)")
        return core_schema.no_info_plain_validator_function(refuse)


def union_of(annotation: Any) -> PluginUnion | None:
    """The :class:`PluginUnion` of an ``Annotated[Any, union]`` annotation or field metadata
    list, else None."""
    extras = annotation if isinstance(annotation, list) else (
        get_args(annotation)[1:] if get_origin(annotation) is Annotated else ())
    return next((m for m in extras if isinstance(m, PluginUnion)), None)
