"""The typed, documented problem schema: what a problem file may say, nothing about physics.

A problem is a frozen tree of pydantic models: ``vehicle`` (with ``aero``, ``powertrain`` and
``brakes`` for the free-speed manoeuvres), ``tyre`` (``grip`` curve, lateral-force ``law`` and
``combined``-slip model), ``road``, ``manoeuvre`` (``uturn`` at constant speed, the others at
free speed), ``transcription`` and ``solver``. The manoeuvre and the three parts of the tyre
are plug-in unions (``config.unions``): their YAML classes live in the plug-ins' own modules
(``ocp/<name>.py``, ``models/tyres/<law>.py``), whose registries put them in with
:func:`register`; :data:`UNIONS` lists the unions, :func:`members` their classes. Every
quantity is SI: metres, kilograms, seconds, newtons, radians. Unknown keys, wrong types, nan
and inf are rejected (strict mode: a quoted ``"400"`` is not a mass, an integer ``400`` is).
Whether the values make a car the models can drive (a positive, concave grip curve over the
loads it reaches) is checked above this layer, by ``models.validity``. Every error names the
key path, the value and what is allowed (``config.messages``).
"""
from __future__ import annotations

import math
import re
import types
from typing import Annotated, Any, Literal, Optional, Union, get_args, get_origin

from pydantic import BaseModel, BeforeValidator, Field, model_validator
from pydantic_core import PydanticCustomError

from .frozen import _Frozen
from .errors import ArgumentError
from .manoeuvres import MANOEUVRE
from .suspension import Suspension
from .unions import PluginUnion, union_of


Fraction = Annotated[float, Field(gt=0, lt=1)]
SteerAngle = Annotated[float, Field(gt=0, lt=math.pi / 2)]


class Aero(_Frozen):
    """Aerodynamic drag and downforce, both proportional to V^2 (default: off, as in the paper)."""

    drag_area: Annotated[float, Field(ge=0, le=10)] = Field(
        default=0.0, description="C_d A, drag coefficient times frontal area [m^2]")
    lift_area: Annotated[float, Field(ge=0, le=20)] = Field(
        default=0.0, description="C_l A, downforce coefficient times area [m^2] (downforce > 0)")
    balance_front: Annotated[float, Field(ge=0, le=1)] = Field(
        default=0.5, description="share of the downforce on the front axle [-]")
    air_density: Annotated[float, Field(gt=0, le=2)] = Field(
        default=1.2, description="rho, air density [kg/m^3]")
    cp_height: Optional[Annotated[float, Field(ge=0, le=3)]] = Field(
        default=None, description="h_cp, height of the aerodynamic centre of pressure above "
        "ground, where the drag acts (its pitch moment moves load to the rear) [m]; null means "
        "the CG height")


class Powertrain(_Frozen):
    """Drive force at the wheels: driven axle, power and force limits (free-speed manoeuvres)."""

    driven: Literal["rear", "all"] = Field(
        description="driven wheels [-]: rear (an open differential: equal force on both rear "
        "wheels) or all (every wheel's drive force in proportion to its static load)")
    max_power: Annotated[float, Field(ge=1e3, le=1e6)] = Field(
        description="P_max, largest drive power at the wheels [W] (FS electric rule: 80 kW at "
        "the battery; losses are neglected)")
    max_drive_force: Annotated[float, Field(ge=10, le=1e5)] = Field(
        description="largest drive force of one driven wheel [N] (motor torque x ratio / "
        "wheel radius)")
    rise_time: Annotated[float, Field(ge=1e-3, le=10)] = Field(
        default=0.05, description="time the total drive force needs from 0 to its maximum [s] "
        "(its rate limit)")


class Brakes(_Frozen):
    """Brake force at the wheels with a fixed front/rear balance (free-speed manoeuvres)."""

    balance_front: Annotated[float, Field(ge=0, le=1)] = Field(
        description="share of the brake force on the front axle [-]")
    max_force: Annotated[float, Field(ge=100, le=1e5)] = Field(
        description="largest total brake force at the four wheels [N]")
    rise_time: Annotated[float, Field(ge=1e-3, le=10)] = Field(
        default=0.05, description="time the total brake force needs from 0 to its maximum [s] "
        "(its rate limit)")


class Vehicle(_Frozen):
    """Rigid chassis, no Ackermann, rigid suspension (the paper's car; ``suspension`` gives the
    roll model its own); aero, rolling
    resistance, powertrain and brakes act only in the free-speed manoeuvres."""

    mass: Annotated[float, Field(ge=50, le=5000)] = Field(description="m, total mass [kg]")
    yaw_inertia: Annotated[float, Field(ge=1, le=20_000)] = Field(
        description="I_z, yaw moment of inertia about the CG [kg m^2]")
    wheelbase: Annotated[float, Field(ge=0.5, le=6)] = Field(
        description="L, front-to-rear axle distance [m]")
    weight_front: Fraction = Field(description="w_f, static front weight fraction [-]")
    cg_height: Annotated[float, Field(ge=0, le=2)] = Field(
        description="h, CG height above ground [m]")
    track_front: Annotated[float, Field(ge=0.3, le=3)] = Field(description="t_f, front track [m]")
    track_rear: Annotated[float, Field(ge=0.3, le=3)] = Field(description="t_r, rear track [m]")
    load_transfer_front: Optional[Fraction] = Field(
        default=None,
        description="lambda_f, share of the lateral load transfer taken by the front axle [-]; "
        "null means w_f (each axle transfers its own share)",
    )
    max_steer: SteerAngle = Field(description="delta_max, road-wheel steer limit [rad]")
    max_steer_rate: Annotated[float, Field(ge=0.01, le=50)] = Field(
        description="delta_rate_max, road-wheel steer-rate limit [rad/s]"
    )
    aero: Aero = Field(default_factory=Aero, description="aerodynamics (default: none) [-]")
    rolling_resistance: Annotated[float, Field(ge=0, le=0.1)] = Field(
        default=0.0, description="c_rr, rolling-resistance coefficient: F = c_rr F_z [-]")
    powertrain: Optional[Powertrain] = Field(
        default=None, description="drive (required by the free-speed manoeuvres) [-]")
    brakes: Optional[Brakes] = Field(
        default=None, description="brakes (required by the free-speed manoeuvres) [-]")
    suspension: Optional[Suspension] = Field(
        default=None, description="springs, bars, dampers and roll centres (required by the "
        "models with roll: four_wheel_roll) [-]")

    @property
    def aero_cp_height(self) -> float:
        """Height of the aerodynamic centre of pressure actually used [m]."""
        return self.cg_height if self.aero.cp_height is None else self.aero.cp_height

    @property
    def lambda_f(self) -> float:
        """Front lateral-load-transfer distribution actually used [-]."""
        return self.weight_front if self.load_transfer_front is None else self.load_transfer_front


GRIP = PluginUnion("tyre.grip")
"""The grip curves D(F_z), ``tyre.grip.type`` (``models.tyres.GRIP_CURVES`` registers them)."""
LAW = PluginUnion("tyre.law")
"""The lateral force laws, ``tyre.law.type`` (``models.tyres.FORCE_LAWS``)."""
COMBINED = PluginUnion("tyre.combined")
"""The combined-slip models, ``tyre.combined.type`` (``models.tyres.COMBINED``)."""


TIR_TYPE = "mf61"
"""The ``type`` of the grip curve, the lateral law and the combined-slip model a ``.tir``
file gives (``models/tyres/mf61_law.py`` registers them): with ``tyre.tir`` each of the
three defaults to it."""

_SCALE = Annotated[float, Field(ge=0, le=10)]
_SCALE_POSITIVE = Annotated[float, Field(gt=0, le=10)]


class TirScaling(_Frozen):
    """The Magic Formula scaling factors (``tyre.scaling``, with ``tyre.tir``): each multiplies
    the file's own factor of that name (default 1: the file as it is), so LMUY: 1.05 is "5 %
    more lateral grip" (a sweep or a sensitivity re-solves on the same build)."""

    LFZO: Annotated[float, Field(ge=0.2, le=5)] = Field(
        default=1.0, description="nominal load F_z0' = LFZO FNOMIN [-]")
    LMUX: _SCALE_POSITIVE = Field(default=1.0, description="peak friction mu_x [-]")
    LMUY: _SCALE_POSITIVE = Field(default=1.0, description="peak friction mu_y [-]")
    LKX: _SCALE_POSITIVE = Field(default=1.0, description="slip stiffness K_xk [-]")
    LKY: _SCALE_POSITIVE = Field(default=1.0, description="cornering stiffness K_ya [-]")
    LKYC: _SCALE = Field(default=1.0, description="camber stiffness K_yg [-]")
    LCX: Annotated[float, Field(gt=0.5, lt=2)] = Field(default=1.0, description="shape "
                                                       "factor C_x (C_x must stay in (1, 2)) [-]")
    LCY: Annotated[float, Field(gt=0.5, lt=2)] = Field(default=1.0, description="shape "
                                                       "factor C_y (C_y must stay in (1, 2)) [-]")
    LEX: _SCALE = Field(default=1.0, description="curvature factor E_x [-]")
    LEY: _SCALE = Field(default=1.0, description="curvature factor E_y [-]")
    LHX: _SCALE = Field(default=1.0, description="horizontal shift S_Hx [-]")
    LHY: _SCALE = Field(default=1.0, description="horizontal shift S_Hy [-]")
    LVX: _SCALE = Field(default=1.0, description="vertical shift S_Vx [-]")
    LVY: _SCALE = Field(default=1.0, description="vertical shift S_Vy [-]")
    LXAL: _SCALE = Field(default=1.0, description="combined slip: alpha's effect on F_x [-]")
    LYKA: _SCALE = Field(default=1.0, description="combined slip: kappa's effect on F_y [-]")
    LVYKA: _SCALE = Field(default=1.0, description="combined slip: kappa-induced F_y [-]")


RELAXATION_FROM_FILE = "tir"
"""``tyre.relaxation_length`` that takes the lengths from the ``.tir`` file."""


def _relaxation_length(value: Any) -> Any:
    """null, ``'tir'`` or a length in (0, 2] m (a float)."""
    if value is None or value == RELAXATION_FROM_FILE:
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value) and 0 < value <= 2:
        return float(value)
    raise PydanticCustomError("relaxation_length", "must be a length > 0 and <= 2 m, 'tir' "
                              "(the file's, at each tyre's load) or null (no lag)")


class Tyre(_Frozen):
    """The tyre: its grip curve, its lateral force law and its combined-slip model, each one of
    the YAML classes registered under its ``type`` (``models/tyres/<law>.py``). With ``tir``,
    a Magic Formula 6.1/6.2 property file, all three are the file's (``type: mf61``, the
    default then; another type is refused by ``models.validity``), at ``pressure`` and with
    the ``scaling`` factors; ``null`` for one of the three means its default."""

    tir: Optional[str] = Field(
        default=None, description="path of a Magic Formula 6.1/6.2 tyre property file "
        "(.tir), relative to the problem file's folder (on the command line, to the working "
        "directory); with it the grip curve, the lateral law and the combined-slip model are "
        "the file's MF 6.1 (docs/tyres.md) [-]")
    pressure: Optional[Annotated[float, Field(ge=1e4, le=1e6)]] = Field(
        default=None, description="inflation pressure, with tyre.tir [Pa]; null means the "
        "file's INFLPRES (NOMPRES where it has none)")
    scaling: TirScaling = Field(
        default_factory=TirScaling, description="Magic Formula scaling factors, with "
        "tyre.tir, each multiplying the file's [-]")
    relaxation_length: Annotated[Union[float, str, None],
                                 BeforeValidator(_relaxation_length)] = Field(
        default=None, description="lateral relaxation length sigma_y: each tyre's slip "
        "angle alpha' follows its axle's kinematic one, sigma_y d(alpha')/dt = u (alpha - "
        "alpha'), u the wheel's forward speed [m]; null means no lag (the force follows the "
        "slip at once); 'tir' means the file's at each tyre's load, |K_ya| / C_y (with "
        "tyre.tir and its [STRUCTURAL] LATERAL_STIFFNESS)")
    grip: Annotated[Any, GRIP]
    law: Annotated[Any, LAW] = Field(  # the YAML of the default, validated as given
        default={"type": "magic_formula", "alpha_peak": math.radians(8)}, validate_default=True)
    combined: Annotated[Any, COMBINED] = Field(
        default={"type": "ellipse"}, validate_default=True,
        description="combined longitudinal and lateral grip at free speed [-]: ellipse "
        "(default) or magic_formula (needs tyre.law.type magic_formula)")

    @model_validator(mode="before")
    @classmethod
    def _file_parts(cls, data: Any) -> Any:
        """With ``tir``, a missing (or null) grip, law or combined is the file's."""
        if isinstance(data, dict) and data.get("tir") is not None:
            data = {**data, **{part: {"type": TIR_TYPE} for part in ("grip", "law", "combined")
                               if data.get(part) is None}}
        return data


class Road(_Frozen):
    """A hairpin road: entry straight, a 180 deg arc, exit straight (the skidpad uses the arc's
    radius and width only). Default: 12 m outside diameter, 3.5 m wide, 20 m straights."""

    inner_radius: Annotated[float, Field(gt=0.5, le=1000)] = Field(
        default=2.5, description="radius of the inner road edge of the arc [m]")
    width: Annotated[float, Field(gt=0, le=50)] = Field(default=3.5, description="road width w [m]")
    entry_length: Annotated[float, Field(ge=0, le=1000)] = Field(
        default=20.0, description="straight before the arc, entry line to arc start [m]")
    exit_length: Annotated[float, Field(ge=0, le=1000)] = Field(
        default=20.0, description="straight after the arc, arc end to exit line [m]")
    margin: Annotated[float, Field(ge=0, le=5)] = Field(
        default=0.1, description="distance the tyre centres keep from the road edge beyond "
        "half the track (half a tyre width) [m]")
    footprint: Literal["track", "wheels"] = Field(
        default="track", description="what stays on the road in the hairpin [-]: track, the "
        "CG's lateral offset plus half the larger track and the margin (the car's yaw "
        "relative to the road left out); wheels, each tyre's centre, with the yaw, within "
        "the margin of the edge")

    @property
    def centre_radius(self) -> float:
        """Radius of the road's centre line on the arc [m]."""
        return self.inner_radius + self.width / 2


class Transcription(_Frozen):
    scheme: Literal["radau", "legendre"] = "radau"
    degree: Annotated[int, Field(ge=1, le=9)] = Field(
        default=4, description="collocation points per interval [-]")
    intervals: Annotated[int, Field(ge=2, le=5000)] = Field(
        default=40, description="collocation intervals N [-]")
    grading: Annotated[float, Field(ge=0, lt=1)] = Field(
        default=0.6,
        description="mesh grading a [-]: entry and exit intervals are (1-a)/(1+a) times the "
        "mid-turn ones (transcription.mesh.graded); 0 is a uniform mesh",
    )
    refine: bool = Field(
        default=False,
        description="adaptive mesh refinement (solve.refinement): split the intervals whose "
        "collocation defect exceeds refine_tol, or whose path limits are exceeded between the "
        "collocation points by more than 1e-3 of the limit, and re-solve",
    )
    refine_tol: Annotated[float, Field(gt=0, lt=1)] = Field(
        default=1e-5,
        description="largest allowed collocation defect of an interval between its "
        "collocation points, as a fraction of the state scales [-] (dimensionless: the "
        "state error per interval in units of R_ss, pi, beta_ss, V/R_ss, delta_max)",
    )
    refine_max_iter: Annotated[int, Field(ge=1, le=50)] = Field(
        default=6, description="largest number of re-meshes (each one a solve) [-]"
    )
    place: Optional[bool] = Field(
        default=None,
        description="place the mesh on the path limits: after the first solve, split the "
        "intervals whose path limits are exceeded between the collocation points by more than "
        "1e-3 of the limit and re-solve warm, until none is (solve.refinement.place) [-]; "
        "null means the manoeuvre's default: on for the free-speed manoeuvres, off for the "
        "U-turn",
    )
    place_splits: Annotated[int, Field(ge=0, le=16)] = Field(
        default=0,
        description="how many times the placement may split the mesh before it holds the "
        "limits on it instead [-]: a hold tightens the limits of each interval with an "
        "excess, at its collocation points, by that excess and re-solves the same NLP warm "
        "(solve.refinement); 0 holds them on the first mesh (the fastest answer that "
        "passes --verify); each split refines the mesh where the limits switch, closer to the "
        "mesh-converged time (docs/hairpin.md §5.1); 16 splits only, as the placement did "
        "before holds existed",
    )
    jump_weight: Optional[Annotated[float, Field(ge=0, le=1e-2)]] = Field(
        default=None,
        description="weight of the summed squared jumps of the scaled controls between "
        "neighbouring intervals, added to the objective (the time in units of its scale) [-]: "
        "no chattering controls, which cost iterations on fine meshes; null means the "
        "manoeuvre's own: 1e-5 at free speed (docs/hairpin.md §5.1), 0 for the U-turn",
    )
    quadrature: Optional[bool] = Field(default=None, description="integrate the states no row "
        "reads (free speed: s, t; U-turn: x, y) by the collocation quadrature, a smaller NLP of "
        "the same problem [-]; null: on at free speed, off for the U-turn and with fatrop")


class Solver(_Frozen):
    backend: Literal["ipopt", "fatrop"] = Field(
        default="ipopt",
        description="the NLP solver [-]: ipopt (the default), or fatrop, opt-in: it solves "
        "the same NLP in stage order (transcription.stages), faster on the U-turn at N = 40 "
        "but not robust on every mesh and free-speed problem (docs/performance.md); each "
        "takes its own options, solver.ipopt or solver.fatrop")
    max_iter: Annotated[int, Field(ge=1, le=100_000)] = Field(
        default=3000, description="iteration limit per attempt [-]")
    tol: Annotated[float, Field(gt=0, lt=1)] = Field(
        default=1e-10,
        description="convergence tolerance [-]; R_eff is a flat direction of the time "
        "objective: it is good to about 1e-6 relative at tol 1e-8 and to about 1e-8 at 1e-10",
    )
    max_wall_time: Annotated[float, Field(ge=1, le=86_400)] = Field(
        default=60.0,
        description="wall-time limit of one IPOPT attempt [s]; hitting it is the status "
        "Maximum_WallTime_Exceeded, not a crash; fatrop has no wall-time limit (an attempt "
        "ends at solver.max_iter), so with fatrop it only bounds the estimated build time",
    )
    print_level: Annotated[int, Field(ge=0, le=12)] = 0
    # any value here: config.ipopt.check / config.fatrop.check say why an option is refused
    ipopt: dict[str, Any] = Field(
        default_factory=dict,
        description="further IPOPT options (solver.backend ipopt): only the algorithmic ones "
        "of config.ipopt.ALLOWED (docs/input.md), each typed and bounded")
    fatrop: dict[str, Any] = Field(
        default_factory=dict,
        description="further fatrop options (solver.backend fatrop): only the algorithmic "
        "ones of config.fatrop.ALLOWED (docs/input.md), each typed and bounded")


class Problem(_Frozen):
    name: str
    description: str = ""
    vehicle: Vehicle
    tyre: Tyre
    road: Road = Field(default_factory=Road)
    manoeuvre: Annotated[Any, MANOEUVRE]
    transcription: Transcription = Field(default_factory=Transcription)
    solver: Solver = Field(default_factory=Solver)


UNIONS = {union.path: union for union in (MANOEUVRE, GRIP, LAW, COMBINED)}
"""The plug-in unions of the schema by key path: their members are registered by the layers
that own them (``ocp.MANOEUVRES``, ``models.tyres``), never imported from here."""


def register(path: str, *classes: type[BaseModel]) -> None:
    """Put YAML ``classes`` into the plug-in union at ``path`` (``"manoeuvre"``,
    ``"tyre.grip"``, ``"tyre.law"``, ``"tyre.combined"``), each under its ``type`` literal,
    and rebuild the schema so that ``parse`` takes them from now on."""
    _union(path).add(*classes)
    _rebuild()


def unregister(path: str, *tags: str) -> None:
    """Take the members ``tags`` out of the union at ``path`` again (a test's plug-in)."""
    union = _union(path)
    for tag in tags:
        union.remove(tag)
    _rebuild()


def members(path: str) -> dict[str, type[BaseModel]]:
    """The YAML classes of the plug-in union at ``path``: ``type`` -> class, in the order an
    error lists them."""
    return _union(path).members


def _union(path: str) -> PluginUnion:
    if path not in UNIONS:
        raise ArgumentError("path", path, f"must be one of {', '.join(map(repr, UNIONS))}")
    return UNIONS[path]


HOLDERS = (Tyre, Problem)
"""The models that hold a plug-in union, inner first: pydantic copies a nested model's built
schema into its owner's, so a new member needs the owner rebuilt after it (tests/
test_architecture.py checks that this lists every model with a plug-in union below it)."""


def _rebuild() -> None:
    for model in HOLDERS:
        model.model_rebuild(force=True)


def _is_union(annotation: Any) -> bool:
    return isinstance(annotation, PluginUnion) or \
        get_origin(_bare(annotation)) in (Union, types.UnionType)


def _members(annotation: Any) -> tuple:
    """The member types of a union (a plug-in union's registered classes), without their
    ``Annotated`` wrappers."""
    if isinstance(annotation, PluginUnion):
        return tuple(annotation.members.values())
    return tuple(_bare(m) for m in get_args(_bare(annotation)))


def _annotation(field: Any) -> Any:
    """What a field holds, for the schema's readers: its :class:`PluginUnion` if it is a
    plug-in field, else its annotation."""
    return union_of(list(field.metadata)) or field.annotation


def _bare(annotation: Any) -> Any:
    """``annotation`` without its ``Annotated`` wrappers."""
    while get_origin(annotation) is Annotated:
        annotation = get_args(annotation)[0]
    return annotation


def value_at(problem: Problem, path: str) -> Any:
    """The value at a dotted key path of a problem (``"vehicle.mass"`` -> 400.0)."""
    node: Any = problem
    for part in path.split("."):
        node = getattr(node, part)
    return node


def unit_of(path: str) -> str | None:
    """The SI unit documented for a dotted key path (``vehicle.mass`` -> ``kg``), or None
    (the unit is the bracketed part of the field's description)."""
    node: Any = Problem
    field = None
    for part in path.split("."):
        members = _members(node) if _is_union(node) else (_bare(node),)
        members = [m for m in members if isinstance(m, type) and issubclass(m, BaseModel)
                   and part in m.model_fields]
        if not members:
            return None
        field = members[0].model_fields[part]
        node = _annotation(field)
        while get_origin(node) is Annotated:
            node = get_args(node)[0]
    found = re.search(r"\[([^\]]+)\]", (field.description or "") if field else "")
    return found.group(1) if found else None
