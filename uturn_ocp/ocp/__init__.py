"""The continuous problems: manoeuvres (boundary conditions, objective, constraints), their
starts and scales. No NLP here: ``transcription`` turns an :class:`Ocp` into one.

Adding a manoeuvre: one module ``ocp/<name>.py`` with its structure class and, as the class's
``schema``, its YAML class; the class in the :func:`register` call below (or one
``register`` call of your own), which puts both into :data:`MANOEUVRES` and the schema."""
from .base import Horizon, Ocp, Start
from ..config import schema
from ..config.errors import ArgumentError, ProblemError
from ..config.unions import tag_of
from ..models import validity
from .acceleration import Acceleration
from .hairpin import Hairpin
from .lane_change import LaneChange
from .road_file import RoadFile
from .skidpad import Skidpad
from .slalom import Slalom
from .uturn import Guess, UTurn

MANOEUVRES: dict[str, type] = {}
"""The one list of manoeuvres: ``manoeuvre.type`` -> its class (structure and builder); its
YAML class (``schema``) is the problem schema's ``manoeuvre`` of that type."""


def register(*kinds: type) -> None:
    """Add manoeuvres: each class under its ``name`` in :data:`MANOEUVRES`, and its YAML
    class, ``kind.schema`` (whose ``type`` literal is that name), to the problem schema."""
    for kind in kinds:
        if tag_of(kind.schema) != kind.name:
            raise ArgumentError("kind", kind, f"must have a YAML class `schema` whose `type` "
                                              f"is Literal[{kind.name!r}], its `name`")
    schema.register("manoeuvre", *(kind.schema for kind in kinds))
    MANOEUVRES.update({kind.name: kind for kind in kinds})


def unregister(*names: str) -> None:
    """Take manoeuvres out of :data:`MANOEUVRES` and the schema again (a test's own)."""
    for name in names:
        MANOEUVRES.pop(name, None)
    schema.unregister("manoeuvre", *names)


register(UTurn, Hairpin, Skidpad, Acceleration, RoadFile, LaneChange, Slalom)


def manoeuvre(problem):
    """The manoeuvre structure of ``problem`` (a hashable value: part of the NLP's shape)."""
    return MANOEUVRES[problem.manoeuvre.type].of(problem)


def check(problem, source: str = "<problem>", overrides=None,
          override_source: str = "<override>"):
    """``problem`` itself if its manoeuvre can be driven by its car: the manoeuvre's own
    checks (``check``: a powertrain at free speed, a road the car fits on, a road file), then
    the car's physics up to the manoeuvre's largest wheel load (``models.validity``). An
    error about an overridden key names ``override_source``."""
    kind = MANOEUVRES[problem.manoeuvre.type]
    try:
        kind.of(problem).check(problem)
    except ProblemError as exc:
        blamed = exc.path in list(overrides or ())
        raise exc.with_source(override_source if blamed else source) from None
    return validity.check(problem, kind.max_wheel_load(problem), source, overrides,
                          override_source)


__all__ = ["Horizon", "Ocp", "Start", "Guess", "UTurn", "Hairpin", "Skidpad", "Acceleration",
           "RoadFile", "LaneChange", "Slalom", "MANOEUVRES", "register", "unregister",
           "manoeuvre", "check"]
