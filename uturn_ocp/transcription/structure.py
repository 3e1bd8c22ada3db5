"""What changes the shape of the NLP (:class:`Structure`: a change needs a new build) and what
a build of it costs (its memory and build-time estimates)."""
from __future__ import annotations

from dataclasses import dataclass, replace

from ..config.errors import ProblemError
from ..config.schema import Problem
from ..models import registry
from ..models.layout import Layout
from ..models.tyres import TyreModel
from ..ocp import manoeuvre
from ..ocp.base import Ocp
from .direct_collocation import DirectCollocation, parameter_layout
from .transcription import Transcription


MEMORY_BASE = 100e6
"""Memory of the interpreter, CasADi and a small NLP [bytes]."""
MEMORY_PER_POINT = 0.12e6
"""Memory per collocation point of the NLP, its derivatives and IPOPT's KKT data [bytes]:
the larger of the measured 0.047 MB (four-wheel U-turn) and 0.11 MB (free-speed hairpin)."""
BUILD_TIME_PER_POINT = 0.0002
"""Build time per collocation point, on the low side of what was measured [s]."""


def quadrature(problem: Problem, plugin) -> bool:
    """Whether the states no row reads are integrated by quadrature: ``transcription.quadrature``,
    or where it is null the problem's manoeuvre ``plugin``'s ``quadrature_states`` (on at free
    speed), but never with fatrop, whose stage-ordered NLP collocates every state (a
    ProblemError if asked)."""
    setting = problem.transcription.quadrature
    fatrop = problem.solver.backend == "fatrop"
    if setting and fatrop:
        raise ProblemError("transcription.quadrature", True,
                           "must be false or null with solver.backend fatrop (its "
                           "stage-ordered NLP collocates every state)")
    if setting is None:
        return plugin.quadrature_states and not fatrop
    return setting


@dataclass(frozen=True)
class Structure:
    """Everything that changes the shape of the NLP (so needs a new build)."""

    model: str
    tyre: TyreModel
    manoeuvre: object
    method: DirectCollocation
    jump_weight: float | None = None
    """``transcription.jump_weight``: the Ocp's weight on the control jumps (None: the
    manoeuvre's own, ``Ocp.jump_weight``)."""

    @classmethod
    def of(cls, problem: Problem, model: str, intervals: int | None = None) -> "Structure":
        t = problem.transcription
        structure = manoeuvre(problem)
        registry.check_speed(model, structure.speed, structure.name)
        registry.check_requires(model, problem)
        return cls(model, TyreModel.of(problem.tyre), structure,
                   DirectCollocation(t.scheme, t.degree, intervals or t.intervals,
                                     quadrature(problem, structure)),
                   t.jump_weight)

    def ocp(self) -> Ocp:
        ocp = self.manoeuvre.ocp(registry.build(self.model, self.tyre))
        return ocp if self.jump_weight is None else replace(ocp, jump_weight=self.jump_weight)

    def build(self) -> "Transcription":
        return self.method.transcribe(self.ocp())

    def memory_estimate(self) -> float:
        """Memory to build and solve this NLP [bytes]: a base for the interpreter and
        CasADi, and MEMORY_PER_POINT per collocation point. Measured peak RSS of a build
        and a cold solve, Radau degree 4, with the derivatives assembled per interval:
        the four-wheel U-turn 138 MB at N = 320 and 319 MB at N = 1280; the four-wheel
        hairpin 155 MB at N = 160 and 369 MB at N = 640."""
        return MEMORY_BASE + MEMORY_PER_POINT * self.method.intervals * self.method.degree

    def build_time_estimate(self) -> float:
        """Time to build this NLP [s], a lower estimate: BUILD_TIME_PER_POINT per collocation
        point. Radau degree 4, the derivatives assembled per interval: the four-wheel U-turn
        measured 0.28 s at N = 320 and 1.67 s at N = 1280, the four-wheel hairpin 0.30 s at
        N = 160 and 1.43 s at N = 640, on a 2-core machine."""
        return BUILD_TIME_PER_POINT * self.method.intervals * self.method.degree

    def parameter_layout(self) -> Layout:
        """The layout of the NLP parameter vector P, without building the NLP."""
        return parameter_layout(self.ocp(), self.method.intervals, self.method.degree)
