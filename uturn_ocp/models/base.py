"""What a vehicle model is, and the constant-speed planar chassis both paper models share.

A :class:`VehicleModel` crosses into the transcription as one named CasADi Function
``f(x, u, z, p) -> (xdot, alg, h, h_scale, y)`` with named layouts for each argument and
output: ``alg == 0`` defines the algebraics, ``h`` are the path limits in units of their
scales (bounds in :attr:`VehicleModel.path_limits`), ``y`` the named outputs reported per
sample. The parameter layout maps every parameter to the YAML key its value comes from.

The constant-speed planar model (states x, y, psi, beta, r, delta; control delta_rate;
algebraic a_y) is assembled by :func:`constant_speed` from the blocks; a model file only says
how its wheel loads and tyre forces follow from the slip angles and a_y.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import casadi as ca
import numpy as np

from .blocks import SIDES, G, WHEELS, chassis, lateral_acceleration, slip_angles
from .layout import Entry, Layout
from .suspension import front_share
from .tyres import TyreModel, relaxation

STATES = Layout.of(
    Entry("x", "m", "CG position along the initial heading", nominal=10.0, pose=True,
          quadrature=True),
    Entry("y", "m", "CG position to the left of the initial heading", nominal=10.0, pose=True,
          quadrature=True),
    Entry("psi", "rad", "yaw angle", nominal=math.pi, pose=True),
    Entry("beta", "rad", "sideslip angle of the CG velocity", nominal=0.05, straight=True),
    Entry("r", "rad/s", "yaw rate", nominal=1.0, straight=True),
    Entry("delta", "rad", "road-wheel steer angle", limit="delta_max", label="steer",
          straight=True),
)
"""The planar chassis' states (a model adds its own after them: ``constant_speed``)."""
CONTROLS = Layout.of(Entry("delta_rate", "rad/s", "road-wheel steer rate", limit="delta_rate_max",
                           label="steer_rate"))
ALGEBRAICS = Layout.of(Entry("ay", "m/s^2", "body-lateral acceleration", nominal=G))
CHASSIS_PARAMS = Layout.of(
    Entry("m", "kg", "total mass", source="vehicle.mass"),
    Entry("Iz", "kg m^2", "yaw moment of inertia about the CG", source="vehicle.yaw_inertia"),
    Entry("L", "m", "wheelbase", source="vehicle.wheelbase"),
    Entry("wf", "-", "static front weight fraction", source="vehicle.weight_front"),
    Entry("h", "m", "CG height", source="vehicle.cg_height"),
    Entry("tf", "m", "front track", source="vehicle.track_front"),
    Entry("tr", "m", "rear track", source="vehicle.track_rear"),
    Entry("lambda_f", "-", "front share of the lateral load transfer (null: the "
          "suspension's steady split, else w_f)", source="vehicle.load_transfer_front",
          derive=front_share),
)
"""The rigid chassis every model shares (the free-speed models too)."""
STEER_PARAMS = Layout.of(
    Entry("delta_max", "rad", "road-wheel steer limit", source="vehicle.max_steer"),
    Entry("delta_rate_max", "rad/s", "road-wheel steer-rate limit",
          source="vehicle.max_steer_rate"),
)
"""The steer limits every model shares."""
VEHICLE_PARAMS = CHASSIS_PARAMS + Layout.of(
    Entry("V", "m/s", "the constant speed the chassis runs at", source="manoeuvre.speed"),
) + STEER_PARAMS
OUTPUTS = Layout.of(
    Entry("alpha_f", "rad", "front axle slip angle"),
    Entry("alpha_r", "rad", "rear axle slip angle"),
    *(Entry(f"Fz_{w}", "N", f"vertical load, {w} tyre") for w in WHEELS),
    *(Entry(f"Fy_{w}", "N", f"lateral force, {w} tyre") for w in WHEELS),
    *(Entry(f"D_{w}", "N", f"grip D(F_z), {w} tyre") for w in WHEELS),
)


@dataclass(frozen=True)
class PathLimit:
    """A named block of ``h``: ``lower <= h <= upper`` in units of its scale (``h_scale``)."""

    name: str
    unit: str
    size: int
    lower: float
    upper: float
    description: str
    parts: tuple = ()
    """What each of the ``size`` entries is (empty: one entry, or not worth naming)."""
    relaxation: bool = False
    """The bound relaxes an exact condition (the drive/brake exclusion's complementarity)
    rather than limiting the car: the mesh placement never tightens it
    (``Transcription.bounds``)."""


TYRES = tuple(f"{w} tyre" for w in WHEELS)
"""The entries of a limit per tyre."""
SLIP = PathLimit("slip", "rad", 2, -1.0, 1.0, "axle slip angles within the slip limit",
                 ("front axle", "rear axle"))
WHEEL_LOAD = PathLimit("wheel_load", "N", 4, 0.0, np.inf, "no tyre pulls on the road", TYRES)


def slip_rows(tyre: TyreModel, alpha, Fz, q) -> tuple[PathLimit, object, object]:
    """(the slip limit, |alpha| / limit rows, the limit of each row [rad]) of the four tyres
    at the slip angles their forces see, ``alpha`` (4,) [rad] in ``WHEELS`` order (each
    axle's kinematic one for both its tyres, or each tyre's transient one with a relaxation
    length), at loads ``Fz`` (4,) [N]. An axle gives one row where its two tyres would give
    the same one: the same slip angle and, where the limit depends on the load
    (``ForceLaw.load_dependent_slip``), the same load expression (``ca.is_equal``: the
    bicycles), and the tyre not handed (a right wheel's limit is then its mirror image's);
    else one row per tyre. So no two constraint rows are identical (LICQ). Where both axles
    give one row and the law's limit is one number it is :data:`SLIP`, as it always was."""
    pairs = (("front axle", (0, 1)), ("rear axle", (2, 3)))

    def same(i, j):
        return (not tyre.handed and ca.is_equal(alpha[i], alpha[j], SAME_LOAD_DEPTH)
                and (not tyre.load_dependent_slip
                     or ca.is_equal(Fz[i], Fz[j], SAME_LOAD_DEPTH)))

    if not tyre.load_dependent_slip and all(same(*pair) for _, pair in pairs):
        limit = tyre.slip_limit(q)
        return SLIP, ca.vertcat(alpha[0], alpha[2]) / limit, ca.repmat(limit, 2, 1)
    rows, limits, parts = [], [], []
    for axle, pair in pairs:
        one = same(*pair)
        for i in pair[:1] if one else pair:
            limit = tyre.slip_limit(q, Fz[i], SIDES[i])
            rows.append(alpha[i] / limit)
            limits.append(limit)
            parts.append(axle if one else TYRES[i])
    limit = PathLimit("slip", "rad", len(rows), -1.0, 1.0, "slip angles within the slip limit "
                      "(at each tyre's load where it depends on it)", tuple(parts))
    return limit, ca.vertcat(*rows), ca.vertcat(*limits)


def relaxation_states(tyre: TyreModel) -> Layout:
    """The transient slip angles a relaxation length adds to a model's states (none
    without)."""
    return relaxation.STATES if tyre.relaxation is not None else Layout()


def tyre_slips(tyre: TyreModel, kinematic, x) -> tuple:
    """The slip angle each tyre's force sees (4,) [rad]: its axle's ``kinematic`` one, or with
    a relaxation length its transient one, the state ``alpha_t_<wheel>`` of ``x``."""
    if tyre.relaxation is None:
        return tuple(kinematic)
    return tuple(x[e.name] for e in relaxation.STATES.entries)


SAME_LOAD_DEPTH = 8
"""How deep two slip or load expressions are compared to find them the same
(``ca.is_equal``)."""


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """A built model: the named Function ``f`` and the layouts of its vectors."""

    name: str
    tyre: TyreModel
    x: Layout
    u: Layout
    z: Layout
    p: Layout
    y: Layout
    path_limits: tuple[PathLimit, ...]
    f: ca.Function = field(repr=False)
    traits: dict = field(default_factory=lambda: {"speed": "constant"})
    """What the model is: ``speed`` constant (the paper's U-turn) or free (road coordinates,
    distance as the independent variable); free-speed models add ``lateral`` (transfer)."""

    def param_values(self, problem) -> np.ndarray:
        """The numeric parameter vector p of ``problem`` (each entry from its YAML source)."""
        return self.p.values(problem)

    @property
    def h(self) -> Layout:
        """The layout of ``h``: a block per path limit."""
        return Layout(tuple(Entry(lim.name, lim.unit, lim.description, size=lim.size)
                            for lim in self.path_limits))

    @property
    def h_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of ``h`` (scaled) [-]."""
        lo = np.concatenate([np.full(lim.size, lim.lower) for lim in self.path_limits] or [[]])
        hi = np.concatenate([np.full(lim.size, lim.upper) for lim in self.path_limits] or [[]])
        return lo, hi

    @cached_property
    def algebraic_solver(self) -> ca.Function:
        """Newton's method on the algebraic loop: ``(z guess, [x, u, p]) -> z`` with
        ``alg(x, u, z, p) = 0``, for states where z is not a decision variable. Where it does
        not converge (a combined-slip force beyond the tyre's peak has no slip ratio) it
        returns its last iterate instead of raising: the caller checks the residual
        (``evaluate``'s ``alg``)."""
        x, u, z = (ca.SX.sym(n, lay.size) for n, lay in (("x", self.x), ("u", self.u),
                                                          ("z", self.z)))
        p = ca.SX.sym("p", self.p.size)
        residual = self.f(x=x, u=u, z=z, p=p)["alg"]
        return ca.rootfinder(f"{self.name}_algebraic", "newton",
                             ca.Function("alg", [z, ca.vertcat(x, u, p)], [residual]),
                             {"error_on_fail": False})

    def solve_algebraic(self, z_guess, x, u, p) -> np.ndarray:
        """z (nz,) closing the algebraic loop at one sample, Newton from ``z_guess``."""
        return np.asarray(self.algebraic_solver(z_guess, np.r_[x, u, p])).ravel()

    @cached_property
    def _maps(self) -> dict:
        return {}

    def evaluate(self, X, U, Z, p) -> dict:
        """Every output of ``f`` at n samples: ``X`` (n, nx), ``U`` (n, nu), ``Z`` (n, nz)
        and the parameter vector ``p`` (n_p,), or one per sample (n, n_p) where the road data
        differ from point to point; returns {output name: (n, size) array}."""
        X, U, Z = (np.atleast_2d(np.asarray(a, float)) for a in (X, U, Z))
        n = X.shape[0]
        if n not in self._maps:
            self._maps[n] = self.f.map(n)
        p = np.asarray(p, float)
        P = np.tile(p[:, None], (1, n)) if p.ndim == 1 else p.T
        out = self._maps[n](X.T, U.T, Z.T, P)
        return {name: np.asarray(v).T for name, v in zip(self.f.name_out(), out)}


def constant_speed(name: str, tyre: TyreModel, wheel_forces: Callable,
                   path_limits: tuple[PathLimit, ...], states: Layout = Layout(),
                   rates: Callable | None = None, params: Layout = Layout(),
                   outputs: Layout = Layout(),
                   output_values: Callable | None = None) -> VehicleModel:
    """The constant-speed planar model on the wheel loads and tyre forces of one model.

    ``wheel_forces(tyre, alpha, ay, q, x) -> (Fz, Fy)``, each (4,) in ``WHEELS`` order [N],
    ``alpha`` (4,) the slip angle each tyre's force sees (its axle's kinematic one, or with a
    relaxation length, ``tyre.relaxation``, its transient one, a state whose lag this adds),
    ``x`` every state by name; ``path_limits`` chooses among :data:`SLIP` and
    :data:`WHEEL_LOAD`. A model with states of its own (load transfer with timing, say)
    declares them in ``states`` (after the planar ones, each with its nominal scale and start
    value), their time derivatives in ``rates(x, ay, q) -> {state: derivative}``, and its own
    parameters in ``params``; the steady state, the starts and the scales follow from the
    declarations. Its own outputs (after the shared ``OUTPUTS``) are ``outputs``, with their
    values ``output_values(x, ay, q) -> {output: expression}``.
    """
    layout = STATES + states + relaxation_states(tyre)
    params = VEHICLE_PARAMS + params + tyre.params
    x, xs = layout.symbols("x")
    u, us = CONTROLS.symbols("u")
    z, zs = ALGEBRAICS.symbols("z")
    p, q = params.symbols("p")
    alpha_f, alpha_r = slip_angles(xs, q)
    kinematic = (alpha_f, alpha_f, alpha_r, alpha_r)
    alpha = tyre_slips(tyre, kinematic, xs)
    Fz, Fy = wheel_forces(tyre, alpha, zs["ay"], q, xs)
    Fyf, Fyr = Fy[0] + Fy[1], Fy[2] + Fy[3]
    own = rates(xs, zs["ay"], q) if states else {}
    if tyre.relaxation is not None:
        own.update(tyre.relaxation.rates(kinematic, alpha, q["V"], xs["beta"], xs["r"], Fz, q))
    xdot = layout.stack({**chassis(xs, us, Fy, q), **own})
    alg = zs["ay"] - lateral_acceleration(xs["delta"], Fyf, Fyr, q)
    D = ca.vertcat(*[tyre.grip(Fz[i], q) for i in range(4)])
    slip, slip_h, slip_scale = slip_rows(tyre, alpha, Fz, q)
    path_limits = tuple(slip if lim is SLIP else lim for lim in path_limits)
    limits = {"slip": (slip_h, slip_scale),
              "wheel_load": (Fz / (q["m"] * G), ca.repmat(q["m"] * G, 4, 1))}
    h = ca.vertcat(*[limits[lim.name][0] for lim in path_limits])
    h_scale = ca.vertcat(*[limits[lim.name][1] for lim in path_limits])
    own_y = output_values(xs, zs["ay"], q) if outputs else {}
    y = ca.vertcat(alpha_f, alpha_r, Fz, Fy, D, *[own_y[name] for name in outputs.names])
    f = ca.Function(name, [x, u, z, p], [xdot, alg, h, h_scale, y],
                    ["x", "u", "z", "p"], ["xdot", "alg", "h", "h_scale", "y"])
    assert not f.has_free()
    return VehicleModel(name, tyre, layout, CONTROLS, ALGEBRAICS, params, OUTPUTS + outputs,
                        tuple(path_limits), f)


WHEEL_LIFT_TOL = 1e-3
"""A tyre whose load is below this fraction of m g has lifted [-]."""
STEER_LIMIT_TOL = 1e-6
"""A steer angle within this fraction of delta_max is at the steer limit [-]."""


def limit_reached(min_wheel_load: float, max_abs_steer: float, mass: float,
                  max_steer: float) -> str | None:
    """What bounds a turn other than grip: ``"wheel_lift"`` (the lightest tyre at ~0 N),
    ``"steer_limit"`` (|delta| at delta_max), or None (grip). One diagnosis for the steady
    state and the optimal turn."""
    if min_wheel_load <= WHEEL_LIFT_TOL * mass * G:
        return "wheel_lift"
    if max_abs_steer >= max_steer * (1 - STEER_LIMIT_TOL):
        return "steer_limit"
    return None
