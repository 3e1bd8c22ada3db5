"""The typed, documented problem schema and its physical validation.

A problem is a frozen tree of pydantic models: ``vehicle``, ``tyre`` (``grip`` curve and
lateral-force ``law``), ``manoeuvre``, ``transcription`` and ``solver``. Every quantity is SI:
metres, kilograms, seconds, newtons, radians. Unknown keys and wrong types are rejected
(strict mode: a quoted ``"400"`` is not a mass); physically impossible values are rejected
by :func:`check_physics` with the key path, the value and what is allowed.

Library code raises :class:`ProblemError`; only the command line turns it into an exit code.
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from . import tyres

G = 9.81
"""Gravitational acceleration g [m/s^2] (the paper's value)."""


class ProblemError(ValueError):
    """Bad input: names the source, the dotted key path, the value given and what is allowed."""

    def __init__(self, path: str, value: Any, allowed: str, source: str = "<problem>"):
        self.path, self.value, self.allowed, self.source = path, value, allowed, source
        super().__init__(self._text())

    def _text(self) -> str:
        where = f"{self.path}: " if self.path else ""
        got = "" if self.value is _MISSING else f", got {self.value!r}"
        return f"{self.source}: {where}{self.allowed}{got}"

    def with_source(self, source: str) -> "ProblemError":
        return ProblemError(self.path, self.value, self.allowed, source)

    def __str__(self) -> str:
        return self._text()


_MISSING = object()


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


Positive = Annotated[float, Field(gt=0)]
Fraction = Annotated[float, Field(gt=0, lt=1)]
SteerAngle = Annotated[float, Field(gt=0, lt=math.pi / 2)]


class Vehicle(_Frozen):
    """Rigid chassis, constant speed, no aero, no Ackermann, rigid suspension (the paper's car)."""

    mass: Positive = Field(description="m, total mass [kg]")
    yaw_inertia: Positive = Field(description="I_z, yaw moment of inertia about the CG [kg m^2]")
    wheelbase: Positive = Field(description="L, front-to-rear axle distance [m]")
    weight_front: Fraction = Field(description="w_f, static front weight fraction [-]")
    cg_height: Annotated[float, Field(ge=0)] = Field(description="h, CG height above ground [m]")
    track_front: Positive = Field(description="t_f, front track [m]")
    track_rear: Positive = Field(description="t_r, rear track [m]")
    load_transfer_front: Optional[Fraction] = Field(
        default=None,
        description="lambda_f, share of the lateral load transfer taken by the front axle [-]; "
        "null means w_f (each axle transfers its own share)",
    )
    max_steer: SteerAngle = Field(description="delta_max, road-wheel steer limit [rad]")
    max_steer_rate: Annotated[float, Field(gt=0)] = Field(
        description="delta_rate_max, road-wheel steer-rate limit [rad/s]"
    )

    @property
    def lambda_f(self) -> float:
        """Front lateral-load-transfer distribution actually used [-]."""
        return self.weight_front if self.load_transfer_front is None else self.load_transfer_front

    @property
    def a(self) -> float:
        """CG to front axle [m]."""
        return (1.0 - self.weight_front) * self.wheelbase

    @property
    def b(self) -> float:
        """CG to rear axle [m]."""
        return self.weight_front * self.wheelbase

    @property
    def static_wheel_loads(self) -> tuple[float, float]:
        """(F_zf0, F_zr0): static vertical load of one front and one rear tyre [N]."""
        return (self.weight_front * self.mass * G / 2, (1 - self.weight_front) * self.mass * G / 2)

    @property
    def max_wheel_load(self) -> float:
        """Largest load any tyre can reach: a whole axle on its outer wheel [N]."""
        return 2 * max(self.static_wheel_loads)


class LinearLoadSensitivity(_Frozen):
    """D = F_z (mu_nom + k_mu (F_z - F_z,nom)/F_z,nom), Pacejka's PDY1/PDY2 form."""

    type: Literal["linear_load_sensitivity"]
    mu_nom: Positive = Field(description="mu_nom, peak friction coefficient at F_z,nom [-]")
    k_mu: float = Field(description="k_mu, load sensitivity of mu per unit relative load [-]; <= 0")
    fz_nom: Positive = Field(description="F_z,nom, nominal tyre load [N]")


class GripTable(_Frozen):
    """Measured points (F_z, D) interpolated smoothly, monotonically and concavely."""

    type: Literal["table"]
    fz: list[float] = Field(min_length=3, description="vertical loads F_z [N], increasing")
    fy_max: list[float] = Field(min_length=3, description="peak lateral force D at each load [N]")


class MagicFormula(_Frozen):
    """F_y = D(F_z) sin(C atan(B alpha)) with B = tan(pi/(2C))/alpha_peak."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(default=1.45, description="C, shape factor [-]")
    alpha_peak: SteerAngle = Field(description="alpha_peak, slip angle of peak force [rad]")


class Dugoff(_Frozen):
    """The paper's lambda model with mu = D(F_z)/F_z and C_alpha = c_alpha F_z."""

    type: Literal["dugoff"]
    cornering_stiffness: Positive = Field(
        description="c_alpha, cornering stiffness per unit load C_alpha/F_z [1/rad]"
    )
    slip_limit: SteerAngle = Field(description="largest allowed |alpha| [rad]")


class Tyre(_Frozen):
    grip: Annotated[Union[LinearLoadSensitivity, GripTable], Field(discriminator="type")]
    law: Annotated[Union[MagicFormula, Dugoff], Field(discriminator="type")] = Field(
        default_factory=lambda: MagicFormula(type="magic_formula", alpha_peak=math.radians(8))
    )

    @property
    def slip_limit(self) -> float:
        """Bound on |alpha| [rad]: the peak of the magic formula, or Dugoff's slip_limit."""
        return self.law.alpha_peak if isinstance(self.law, MagicFormula) else self.law.slip_limit


class Manoeuvre(_Frozen):
    type: Literal["uturn"] = "uturn"
    speed: Positive = Field(description="V, constant speed [m/s]")
    heading_change: Annotated[float, Field(gt=0, le=2 * math.pi)] = Field(
        default=math.pi, description="final course angle psi + beta [rad]"
    )
    exit: Literal["straight", "free"] = Field(
        default="straight", description="straight: beta = r = delta = 0 at the end; free: unconstrained"
    )
    objective: Literal["time", "width"] = Field(
        default="time", description="time: minimum time; width: narrowest road 0 <= y <= W"
    )


class Transcription(_Frozen):
    scheme: Literal["radau", "legendre"] = "radau"
    degree: Annotated[int, Field(ge=1, le=9)] = 3
    intervals: Annotated[int, Field(ge=2, le=5000)] = 60


IpoptValue = Union[str, int, float]


class Solver(_Frozen):
    max_iter: Annotated[int, Field(ge=1)] = 3000
    tol: Positive = 1e-8
    print_level: Annotated[int, Field(ge=0, le=12)] = 0
    ipopt: dict[str, IpoptValue] = Field(default_factory=dict, description="extra IPOPT options")


class Problem(_Frozen):
    name: str
    description: str = ""
    vehicle: Vehicle
    tyre: Tyre
    manoeuvre: Manoeuvre
    transcription: Transcription = Field(default_factory=Transcription)
    solver: Solver = Field(default_factory=Solver)


def _describe(error: dict) -> str:
    kind, ctx = error["type"], error.get("ctx", {})
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    bounds = {"greater_than": "> {gt}", "greater_than_equal": ">= {ge}",
              "less_than": "< {lt}", "less_than_equal": "<= {le}"}
    if kind in bounds:
        return "must be " + bounds[kind].format(**{k: _fmt(v) for k, v in ctx.items()})
    return error["msg"][0].lower() + error["msg"][1:]


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _allowed_keys(model: type[BaseModel], loc: tuple) -> str:
    """The keys allowed beside an unknown one, for the error message."""
    node: Any = model
    for part in loc[:-1]:
        if isinstance(part, int) or node is None:
            return ""
        field = node.model_fields.get(part) if hasattr(node, "model_fields") else None
        node = _model_of(field.annotation) if field else None
    return ", ".join(node.model_fields) if node is not None and hasattr(node, "model_fields") else ""


def _model_of(annotation: Any) -> Any:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _model_of(arg)
        if found is not None:
            return found
    return None


def parse(data: Any, source: str = "<problem>") -> Problem:
    """Validate a plain mapping (e.g. from YAML) into a :class:`Problem`, then check its physics."""
    if not isinstance(data, dict):
        raise ProblemError("", data if not isinstance(data, str) else data[:40],
                           "the document must be a mapping of keys to values", source)
    try:
        problem = Problem.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and p in _UNION_TAGS))
        path = ".".join(str(p) for p in loc)
        allowed = _describe(err)
        if err["type"] == "extra_forbidden":
            keys = _allowed_keys(Problem, loc)
            allowed += f"; allowed keys: {keys}" if keys else ""
        value = _MISSING if err["type"] == "missing" else err.get("input")
        raise ProblemError(path, value, allowed, source) from None
    try:
        check_physics(problem)
    except ProblemError as exc:
        raise exc.with_source(source) from None
    return problem


_UNION_TAGS = {"linear_load_sensitivity", "table", "magic_formula", "dugoff"}


def check_physics(problem: Problem) -> None:
    """Reject what the schema's ranges cannot: a grip curve that is not positive and concave
    over the loads the car can reach, 0 < F_z <= 2 max(F_zf0, F_zr0)."""
    fz_max = problem.vehicle.max_wheel_load
    grip = problem.tyre.grip
    loads = np.linspace(fz_max * 1e-3, fz_max, 400)
    if isinstance(grip, LinearLoadSensitivity):
        if grip.k_mu > 0:
            raise ProblemError("tyre.grip.k_mu", grip.k_mu,
                               "must be <= 0 (a grip curve convex in load is not physical)")
        d = tyres.linear_load_sensitivity(loads, grip.mu_nom, grip.k_mu, grip.fz_nom)
        if np.min(d) <= 0:
            raise ProblemError("tyre.grip.k_mu", grip.k_mu,
                               f"makes the grip curve D(F_z) non-positive below {fz_max:.0f} N, "
                               "the largest wheel load this car can reach")
    else:
        fz, d_points = np.asarray(grip.fz), np.asarray(grip.fy_max)
        if fz.size != d_points.size:
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               f"must have as many points as tyre.grip.fz ({fz.size})")
        if np.any(np.diff(fz) <= 0) or fz[0] < 0:
            raise ProblemError("tyre.grip.fz", grip.fz, "must be >= 0 and strictly increasing [N]")
        if np.any(np.diff(d_points) <= 0):
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               "must increase strictly with load (a monotone grip curve)")
        table = tyres.ConcaveTable.fit(fz, d_points)
        if not table.is_concave():
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               "must be concave in load (each slope no steeper than the one before)")
        d = table.numeric(loads)
        if np.min(d) <= 0 or np.min(table.slope(loads)) <= 0:
            raise ProblemError("tyre.grip.fy_max", grip.fy_max,
                               f"must give a positive, increasing D(F_z) up to {fz_max:.0f} N, "
                               "the largest wheel load this car can reach")
    if problem.tyre.slip_limit >= math.pi / 2:
        raise ProblemError("tyre.law", problem.tyre.slip_limit, "slip limit must be < pi/2 rad")
