"""The typed, documented problem schema: what a problem file may say, nothing about physics.

A problem is a frozen tree of pydantic models: ``vehicle`` (with ``aero``, ``powertrain`` and
``brakes`` for the free-speed manoeuvres), ``tyre`` (``grip`` curve and lateral-force ``law``),
``road``, ``manoeuvre`` (one of the ``type``s of ``config.manoeuvres``: ``uturn`` at constant
speed, the others at free speed), ``transcription`` and ``solver``. Every quantity is SI:
metres, kilograms, seconds, newtons, radians. Unknown keys, wrong types, nan and inf are
rejected (strict mode: a quoted ``"400"`` is not a mass, an integer ``400`` is). Whether the
values make a car the models can drive (a positive, concave grip curve over the loads it
reaches) is checked above this layer, by ``models.validity``. Every error names the key path,
the value and what is allowed (``config.messages``).
"""
from __future__ import annotations

import math
import re
import types
from typing import Annotated, Any, Literal, Optional, Union, get_args, get_origin

from pydantic import BaseModel, Field

from .frozen import _Frozen
from .manoeuvres import AnyManoeuvre
from .suspension import Suspension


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


class LinearLoadSensitivity(_Frozen):
    """D = F_z (mu_nom + k_mu (F_z - F_z,nom)/F_z,nom), Pacejka's PDY1/PDY2 form."""

    type: Literal["linear_load_sensitivity"]
    mu_nom: Annotated[float, Field(ge=0.01, le=5)] = Field(
        description="mu_nom, peak friction coefficient at F_z,nom [-]")
    k_mu: Annotated[float, Field(ge=-5, le=0)] = Field(
        description="k_mu, load sensitivity of mu per unit relative load [-]; <= 0 (concave D)"
    )
    fz_nom: Annotated[float, Field(ge=10, le=1e5)] = Field(
        description="F_z,nom, nominal tyre load [N]")
    longitudinal_ratio: Annotated[float, Field(gt=0.2, le=3)] = Field(
        default=1.0, description="mu_x / mu_y, longitudinal over lateral grip: the friction "
        "ellipse's D_x = ratio x D(F_z) (free-speed manoeuvres) [-]")


class GripTable(_Frozen):
    """Measured points (F_z, D) interpolated smoothly, monotonically and concavely."""

    type: Literal["table"]
    fz: list[float] = Field(min_length=3, description="vertical loads F_z [N], increasing")
    fy_max: list[float] = Field(min_length=3, description="peak lateral force D at each load [N]")
    longitudinal_ratio: Annotated[float, Field(gt=0.2, le=3)] = Field(
        default=1.0, description="mu_x / mu_y, longitudinal over lateral grip: the friction "
        "ellipse's D_x = ratio x D(F_z) (free-speed manoeuvres) [-]")


class MagicFormula(_Frozen):
    """F_y = D(F_z) sin(C atan(B alpha)) with B = tan(pi/(2C))/alpha_peak."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(default=1.45, description="C, shape factor [-]")
    alpha_peak: SteerAngle = Field(description="alpha_peak, slip angle of peak force [rad]")


class Dugoff(_Frozen):
    """The paper's lambda model with mu = D(F_z)/F_z and C_alpha = c_alpha F_z."""

    type: Literal["dugoff"]
    cornering_stiffness: Annotated[float, Field(ge=0.1, le=200)] = Field(
        description="c_alpha, cornering stiffness per unit load C_alpha/F_z [1/rad]"
    )
    slip_limit: SteerAngle = Field(description="largest allowed |alpha| [rad]")


class Ellipse(_Frozen):
    """Combined grip as the friction ellipse (F_x/D_x)^2 + (F_y/D)^2 <= 1 with D_x =
    longitudinal_ratio D(F_z); the lateral force is the pure-slip law's."""

    type: Literal["ellipse"]


class CombinedMagicFormula(_Frozen):
    """Combined slip by the magic formula's cosine weighting functions (Pacejka, Tyre and
    Vehicle Dynamics, ch. 4): F_x = G_xa F_x0(kappa), F_y = G_yk F_y0(alpha), with the slip
    ratio kappa of every tyre an algebraic variable. Free-speed manoeuvres; at constant speed
    there is no longitudinal force (kappa = 0, G_yk = 1) and it changes nothing."""

    type: Literal["magic_formula"]
    shape: Annotated[float, Field(gt=1, lt=2)] = Field(
        default=1.65, description="C_x, longitudinal shape factor of F_x0 = D_x sin(C_x atan("
        "B_x kappa)) [-]")
    kappa_peak: Annotated[float, Field(ge=0.02, le=0.5)] = Field(
        default=0.10, description="kappa_peak, slip ratio of the peak longitudinal force "
        "D_x = longitudinal_ratio D(F_z) (B_x = tan(pi/(2 C_x)) / kappa_peak); |kappa| <= "
        "kappa_peak, the stable side of the curve [-]")
    rbx1: Annotated[float, Field(ge=0, le=100)] = Field(
        default=13.0, description="r_Bx1, G_xa = cos(r_Cx1 atan(B_xa alpha)), B_xa = r_Bx1 "
        "cos(atan(r_Bx2 kappa)): how fast side slip takes longitudinal force [-]")
    rbx2: Annotated[float, Field(ge=0, le=100)] = Field(
        default=9.7, description="r_Bx2, its decrease with the slip ratio [-]")
    rcx1: Annotated[float, Field(gt=0, lt=2)] = Field(
        default=1.0, description="r_Cx1, shape of G_xa [-]")
    rby1: Annotated[float, Field(ge=0, le=100)] = Field(
        default=10.6, description="r_By1, G_yk = cos(r_Cy1 atan(B_yk kappa)), B_yk = r_By1 "
        "cos(atan(r_By2 alpha)): how fast the slip ratio takes side force [-]")
    rby2: Annotated[float, Field(ge=0, le=100)] = Field(
        default=7.8, description="r_By2, its decrease with the slip angle [-]")
    rcy1: Annotated[float, Field(gt=0, lt=2)] = Field(
        default=1.06, description="r_Cy1, shape of G_yk [-]")


class Tyre(_Frozen):
    grip: Annotated[Union[LinearLoadSensitivity, GripTable], Field(discriminator="type")]
    law: Annotated[Union[MagicFormula, Dugoff], Field(discriminator="type")] = Field(
        default_factory=lambda: MagicFormula(type="magic_formula", alpha_peak=math.radians(8))
    )
    combined: Annotated[Union[Ellipse, CombinedMagicFormula], Field(discriminator="type")] = \
        Field(default_factory=lambda: Ellipse(type="ellipse"),
              description="combined longitudinal and lateral grip at free speed [-]: ellipse "
              "(default) or magic_formula (needs tyre.law.type magic_formula)")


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
    manoeuvre: AnyManoeuvre
    transcription: Transcription = Field(default_factory=Transcription)
    solver: Solver = Field(default_factory=Solver)


def _is_union(annotation: Any) -> bool:
    return get_origin(_bare(annotation)) in (Union, types.UnionType)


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
        members = [_bare(m) for m in (get_args(_bare(node)) if _is_union(node) else (node,))]
        members = [m for m in members if isinstance(m, type) and issubclass(m, BaseModel)
                   and part in m.model_fields]
        if not members:
            return None
        field = members[0].model_fields[part]
        node = field.annotation
        while get_origin(node) is Annotated:
            node = get_args(node)[0]
    found = re.search(r"\[([^\]]+)\]", (field.description or "") if field else "")
    return found.group(1) if found else None
