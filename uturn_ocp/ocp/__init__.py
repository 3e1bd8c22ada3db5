"""The continuous problems: manoeuvres (boundary conditions, objective, constraints), their
starts and scales. No NLP here: ``transcription`` turns an :class:`Ocp` into one."""
from .base import Horizon, Ocp, Start
from ..config.errors import ProblemError
from ..models import validity
from .acceleration import Acceleration
from .hairpin import Hairpin
from .lane_change import LaneChange
from .road_file import RoadFile
from .skidpad import Skidpad
from .slalom import Slalom
from .uturn import Guess, UTurn

MANOEUVRES = {m.name: m for m in (UTurn, Hairpin, Skidpad, Acceleration, RoadFile, LaneChange,
                                   Slalom)}
"""The one list of manoeuvres: ``manoeuvre.type`` -> its class (structure and builder)."""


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
           "RoadFile", "LaneChange", "Slalom", "MANOEUVRES", "manoeuvre", "check"]
