"""The free-speed planar chassis in road coordinates, distance s the independent variable.

Speed V is a state; the drive force F_d and the brake force F_b are states (their rates are
the controls, bounded by the rise times), split over the wheels by the driven axle (an open
differential: equal forces left and right) and the fixed brake balance. Each tyre gives
F_x = d_i F_d - b_i F_b and the lateral force of the existing law at its own load; the
friction ellipse (F_x / (lambda D))^2 + (F_y / D)^2 <= 1 is a path limit written without
division. With the combined-slip magic formula (``tyre.combined``) the ellipse gives way to
each tyre's slip ratio as an algebraic variable, F_x = G_xa F_x0(kappa) and F_y = G_yk F_y0.
Loads carry the longitudinal transfer m a_x h / L, the downforce and (four-wheel
model) the lateral transfer; a_x, a_y are algebraic. docs/model.md §14 states every equation.

The time derivatives of the planar rigid body (V, beta, r) and of the curvilinear position
(s, n, xi) are divided by ds/dt, so every state derivative is d/ds; time t is a state.
:func:`free_speed` assembles the model from a load function; ``bicycle_free`` and
``four_wheel_free`` differ only in it, ``four_wheel_roll_free`` brings states of its own (the
suspension's roll and pitch), their rates, its parameters and its loads.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from .base import (CHASSIS_PARAMS, SLIP, STEER_PARAMS, TYRES, WHEEL_LOAD, PathLimit,
                   VehicleModel, relaxation_states, slip_rows, tyre_slips)
from .blocks import (G, WHEELS, downforce, drag, free_speed_loads, slip_angles,
                     tyre_force_sums, wheel_shares)
from .layout import Entry, Layout
from .tyres import TyreModel, longitudinal_ratio

STATES = Layout.of(
    Entry("s", "m", "distance along the road centre line (the independent variable)",
          quadrature=True),
    Entry("n", "m", "lateral offset of the CG from the centre line, to the left"),
    Entry("xi", "rad", "heading of the car relative to the road"),
    Entry("V", "m/s", "speed of the CG"),
    Entry("beta", "rad", "sideslip angle of the CG velocity"),
    Entry("r", "rad/s", "yaw rate"),
    Entry("delta", "rad", "road-wheel steer angle", limit="delta_max", label="steer"),
    Entry("F_drive", "N", "total drive force at the driven wheels", limit="F_drive_max",
          label="drive_force"),
    Entry("F_brake", "N", "total brake force at the four wheels", limit="F_brake_max",
          label="brake_force"),
    Entry("t", "s", "time since the entry line", quadrature=True),
)
CONTROLS = Layout.of(
    Entry("delta_rate", "rad/s", "road-wheel steer rate", limit="delta_rate_max",
          label="steer_rate"),
    Entry("F_drive_rate", "N/s", "rate of the drive force", limit="F_drive_rate_max",
          label="drive_rate"),
    Entry("F_brake_rate", "N/s", "rate of the brake force", limit="F_brake_rate_max",
          label="brake_rate"),
)
ALGEBRAICS = Layout.of(Entry("ax", "m/s^2", "body-longitudinal acceleration"),
                       Entry("ay", "m/s^2", "body-lateral acceleration"))
SLIP_RATIOS = Layout.of(*(Entry(f"kappa_{w}", "-", f"longitudinal slip ratio, {w} tyre",
                                limit="kappa_peak", label=f"slip_ratio_{w}") for w in WHEELS))
"""The extra algebraics of a combined-slip model with slip ratios (``CombinedModel.slip_ratios``:
the combined-slip magic formula): kappa of every tyre, within +-kappa_peak (the stable side of
F_x0)."""


def _powertrain(problem):
    return problem.vehicle.powertrain


def drive_front_share(problem) -> float:
    """Front share of the drive force: 0 (rear drive) or w_f (all four, by static load)."""
    return 0.0 if _powertrain(problem).driven == "rear" else problem.vehicle.weight_front


def drive_force_max(problem) -> float:
    """Largest total drive force: the per-wheel limit over the largest wheel share [N]."""
    front = drive_front_share(problem)
    largest_share = max(front, 1 - front) / 2
    return _powertrain(problem).max_drive_force / largest_share


VEHICLE = CHASSIS_PARAMS + STEER_PARAMS + Layout.of(
    Entry("mu_ratio", "-", "longitudinal over lateral grip mu_x/mu_y",
          source="tyre.grip.longitudinal_ratio", derive=longitudinal_ratio),
    Entry("CdA", "m^2", "drag area", source="vehicle.aero.drag_area"),
    Entry("ClA", "m^2", "downforce area", source="vehicle.aero.lift_area"),
    Entry("aero_front", "-", "front share of the downforce", source="vehicle.aero.balance_front"),
    Entry("rho", "kg/m^3", "air density", source="vehicle.aero.air_density"),
    Entry("h_cp", "m", "height of the aerodynamic centre of pressure (null: the CG height)",
          source="vehicle.aero.cp_height", derive=lambda p: p.vehicle.aero_cp_height),
    Entry("c_rr", "-", "rolling-resistance coefficient", source="vehicle.rolling_resistance"),
    Entry("P_max", "W", "largest drive power", source="vehicle.powertrain.max_power"),
    Entry("drive_front", "-", "front share of the drive force",
          source="vehicle.powertrain.driven", derive=drive_front_share),
    Entry("F_drive_max", "N", "largest total drive force",
          source="vehicle.powertrain.max_drive_force", derive=drive_force_max),
    Entry("F_drive_rate_max", "N/s", "drive-force rate limit: F_drive_max / rise time",
          source="vehicle.powertrain.rise_time",
          derive=lambda p: drive_force_max(p) / p.vehicle.powertrain.rise_time),
    Entry("brake_front", "-", "front share of the brake force",
          source="vehicle.brakes.balance_front"),
    Entry("F_brake_max", "N", "largest total brake force", source="vehicle.brakes.max_force"),
    Entry("F_brake_rate_max", "N/s", "brake-force rate limit: F_brake_max / rise time",
          source="vehicle.brakes.rise_time",
          derive=lambda p: p.vehicle.brakes.max_force / p.vehicle.brakes.rise_time),
)
ROAD = Layout.of(
    Entry("kappa", "1/m", "road curvature at the point (road data, per collocation point)",
          road="curvature"),
)
PARAMS = VEHICLE + ROAD
"""The free-speed models' own parameters (the tyre's follow)."""

OUTPUTS = Layout.of(
    Entry("alpha_f", "rad", "front axle slip angle"),
    Entry("alpha_r", "rad", "rear axle slip angle"),
    *(Entry(f"Fz_{w}", "N", f"vertical load, {w} tyre") for w in WHEELS),
    *(Entry(f"Fx_{w}", "N", f"longitudinal force, {w} tyre") for w in WHEELS),
    *(Entry(f"Fy_{w}", "N", f"lateral force, {w} tyre") for w in WHEELS),
    *(Entry(f"D_{w}", "N", f"grip D(F_z), {w} tyre") for w in WHEELS),
    *(Entry(f"grip_{w}", "-", f"friction-ellipse use sqrt((F_x/D_x)^2 + (F_y/D)^2), {w} tyre")
      for w in WHEELS),
    Entry("kappa_road", "1/m", "road curvature at s"),
    Entry("power", "W", "drive power F_drive V"),
    Entry("a_t", "m/s^2", "acceleration along the path dV/dt"),
    Entry("a_n", "m/s^2", "acceleration normal to the path V (beta' + r)"),
)

ELLIPSE = PathLimit("ellipse", "-", 4, -np.inf, 0.0,
                    "friction ellipse F_x^2 + (lambda F_y)^2 - (lambda D)^2 <= 0 per tyre, "
                    "in units of (lambda m g / 4)^2", TYRES)
POWER = PathLimit("power", "W", 1, -np.inf, 1.0, "drive power F_drive V <= P_max")
EXCLUSIVE_TOL = 1e-3
"""Drive and brake exclusion, relaxed: (F_d / F_d,max) (F_b / F_b,max) <= this [-]."""
EXCLUSIVE = PathLimit("exclusive", "-", 1, -np.inf, EXCLUSIVE_TOL,
                      "drive and brake not at once: (F_d/F_d,max)(F_b/F_b,max) small",
                      relaxation=True)
V_MIN = 0.5
"""Smallest speed [m/s]: the spatial form divides by V."""
SPEED = PathLimit("speed", "m/s", 1, V_MIN, np.inf, "V >= V_MIN (dt/ds = 1/(V cos))")
STABLE_MARGIN = 0.01
"""The least slope of a tyre's combined F_x(kappa) over its pure-slip stiffness [-]: short of
the fold where the slope is 0 (there F_x = G_xa F_x0(kappa) has no solution for a slightly
larger force, so an open-loop re-integration cannot follow the tyre)."""
STABLE_SIDE = PathLimit("stable_side", "-", 4, STABLE_MARGIN, np.inf, "each tyre on the stable "
                        "side of its combined F_x(kappa): dF_x/dkappa / K_x >= STABLE_MARGIN",
                        TYRES)
LIMITS = (SLIP, ELLIPSE, WHEEL_LOAD, POWER, EXCLUSIVE, SPEED)


def body_forces(delta, beta, V, Fx, Fy, q):
    """(F_X, F_Y, M_z) on the body [N, N m]: the tyres' forces and yaw moment
    (``blocks.tyre_force_sums``, the steered front track's moment included) and the
    resistance (drag and rolling resistance) along the velocity, against it."""
    FX, FY, Mz = tyre_force_sums(delta, Fx, Fy, q)
    resist = drag(V, q) + q["c_rr"] * (q["m"] * G + downforce(V, q))
    return FX - resist * ca.cos(beta), FY - resist * ca.sin(beta), Mz


def spatial(xdot_time: dict, V, course, n, kappa) -> tuple[dict, object]:
    """d/ds of every state from its d/dt: divided by ds/dt = V cos(xi + beta) / (1 - n kappa);
    s' = 1, t' = dt/ds. Returns (derivatives, dt/ds)."""
    dt_ds = (1 - n * kappa) / (V * ca.cos(course))
    out = {name: value * dt_ds for name, value in xdot_time.items()}
    out["s"], out["t"] = 1.0, dt_ds
    return out, dt_ds


def tyre_forces(tyre: TyreModel, alpha, Fz, Fx, kappa, q: dict, gamma=(0.0,) * 4):
    """Lateral forces (4,) of the tyres at slip angles ``alpha`` (4,), slip ratios ``kappa``
    and loads ``Fz``, and the residuals [N] of the longitudinal forces ``Fx`` the drive and
    brakes ask of them: the pure-slip forces F_y0(alpha) and the longitudinal grips
    D_x = lambda D(F_z) combined by ``tyre.combined`` (``CombinedModel.forces``: the friction
    ellipse keeps F_y0 and has no residual, ``kappa`` empty, the ellipse a path limit; the
    combined-slip magic formula weights F_y0, and its residuals fix the slip ratios). Each
    tyre's camber ``gamma`` [rad] (4,) enters its pure-slip force (``ForceLaw.force``), and
    each its side where the tyre is handed (``TyreModel.force``)."""
    Fy0 = tyre.forces(alpha, Fz, q, gamma)
    D_x = [q["mu_ratio"] * tyre.grip(Fz[i], q) for i in range(4)]
    return tyre.combined_forces(alpha, kappa, Fx, Fy0, D_x, q, Fz)


def stable_side_rows(tyre: TyreModel, residual, kappa, Fz, q: dict, per=(1.0,) * 4):
    """(dF_x/dkappa / K_x, 1) (4,): each tyre's slope of its combined F_x(kappa) at its slip
    angle (``residual`` = F_x,asked - F_x(kappa) (4,), ``kappa`` the symbols it is
    differentiated by, each ``per`` slip ratio), over its pure-slip stiffness K_x at its load
    ``Fz``; at least STABLE_MARGIN keeps the tyre on the stable side of its combined curve,
    short of the fold where F_x(kappa) peaks."""
    slope = [-ca.jacobian(residual[i], kappa[i]) / per[i] for i in range(4)]
    K = [tyre.combined.slip_stiffness(Fz[i], q) for i in range(4)]
    return ca.vertcat(*[slope[i] / K[i] for i in range(4)]), ca.DM.ones(4, 1)


def free_speed(name: str, tyre: TyreModel, lateral: bool,
               path_limits: tuple[PathLimit, ...] = LIMITS, states: Layout = Layout(),
               rates: Callable | None = None, params: Layout = Layout(),
               loads: Callable | None = None, traits: dict | None = None,
               cambers: Callable | None = None) -> VehicleModel:
    """The free-speed model with (``lateral``: four-wheel) or without the lateral load
    transfer. Every other term is shared, so the two isolate the paper's effect. With a
    combined-slip model that has slip ratios (``tyre.combined.slip_ratios``: the combined-slip
    magic formula) they are algebraics and the friction ellipse is not a path limit.

    A model with states of its own (load transfer timed by the suspension, say) declares
    them in ``states`` (after the chassis', each with its nominal scale and start value),
    their time derivatives in ``rates(x, ax, ay, q) -> {state: d/dt}`` (made d/ds here as
    every other state's), its parameters in ``params`` (after the chassis', before the
    tyre's), its wheel loads in ``loads(ax, ay, V, beta, x, q) -> Fz`` (4,) [N] (default:
    ``blocks.free_speed_loads``), its wheels' cambers in ``cambers(x, q)`` (4,) [rad]
    (default: none) and what the core may ask of it in ``traits`` (added to ``speed`` and
    ``lateral``; ``slip_ratios``, the names of the slip-ratio algebraics, which the
    re-integration lags: ``analysis.integrate.SLIP_RATIO_LAG``).
    """
    combined = tyre.combined.slip_ratios
    params = PARAMS + params + tyre.params + tyre.combined_params
    algebraics = ALGEBRAICS + SLIP_RATIOS if combined else ALGEBRAICS
    if combined:
        path_limits = tuple(lim for lim in path_limits if lim is not ELLIPSE)
    if combined and tyre.combined.stable_side:
        path_limits += (STABLE_SIDE,)
    layout = STATES + states + relaxation_states(tyre)
    x, xs = layout.symbols("x")
    u, us = CONTROLS.symbols("u")
    z, zs = algebraics.symbols("z")
    p, q = params.symbols("p")
    V, beta, r, delta, n, xi = (xs[k] for k in ("V", "beta", "r", "delta", "n", "xi"))
    ax, ay = zs["ax"], zs["ay"]
    m = q["m"]
    Fz = (loads(ax, ay, V, beta, xs, q) if loads is not None
          else free_speed_loads(ax, ay, V, beta, q, lateral))
    alpha_f, alpha_r = slip_angles(xs, {**q, "V": V})
    Fx = wheel_shares(q["drive_front"]) * xs["F_drive"] \
        - wheel_shares(q["brake_front"]) * xs["F_brake"]
    slip_ratios = [zs[e.name] for e in SLIP_RATIOS] if combined else []
    gamma = cambers(xs, q) if cambers is not None else (0.0,) * 4
    kinematic = (alpha_f, alpha_f, alpha_r, alpha_r)
    alpha = tyre_slips(tyre, kinematic, xs)
    Fy, slip_residual = tyre_forces(tyre, alpha, Fz, Fx, slip_ratios, q, gamma)
    D = ca.vertcat(*[tyre.grip(Fz[i], q) for i in range(4)])
    FX, FY, Mz = body_forces(delta, beta, V, Fx, Fy, q)
    kappa = q["kappa"]
    course = xi + beta
    ds_dt = V * ca.cos(course) / (1 - n * kappa)
    a_t = ax * ca.cos(beta) + ay * ca.sin(beta)
    a_n = ay * ca.cos(beta) - ax * ca.sin(beta)
    per_time = {"n": V * ca.sin(course), "xi": r - kappa * ds_dt, "V": a_t,
                "beta": a_n / V - r, "r": Mz / q["Iz"], "delta": us["delta_rate"],
                "F_drive": us["F_drive_rate"], "F_brake": us["F_brake_rate"]}
    if states:
        per_time.update(rates(xs, ax, ay, q))
    if tyre.relaxation is not None:
        per_time.update(tyre.relaxation.rates(kinematic, alpha, V, beta, r, Fz, q))
    per_s, _ = spatial(per_time, V, course, n, kappa)
    xdot = layout.stack(per_s)
    lam = q["mu_ratio"]
    ref = lam * m * G / 4
    # the slip-ratio residuals in units of (lambda m g / 4), times kappa_peak: the
    # transcription divides each algebraic equation by its variable's scale
    alg = ca.vertcat(ax - FX / m, ay - FY / m,
                     slip_residual * (q["kappa_peak"] / ref if combined else 1.0))
    slip, slip_h, slip_scale = slip_rows(tyre, alpha, Fz, q)
    path_limits = tuple(slip if lim is SLIP else lim for lim in path_limits)
    limits = {
        "slip": (slip_h, slip_scale),
        "ellipse": ((Fx * Fx + lam * lam * (Fy * Fy - D * D)) / (ref * ref), 1.0),
        "wheel_load": (Fz / (m * G), m * G),
        "power": (xs["F_drive"] * V / q["P_max"], q["P_max"]),
        "exclusive": (xs["F_drive"] * xs["F_brake"] / (q["F_drive_max"] * q["F_brake_max"]),
                      1.0),
        "speed": (V, 1.0),
    }
    if STABLE_SIDE in path_limits:
        limits["stable_side"] = stable_side_rows(tyre, slip_residual, slip_ratios, Fz, q)
    h = ca.vertcat(*[limits[lim.name][0] for lim in path_limits])
    h_scale = ca.vertcat(*[limits[lim.name][1] if lim is slip else
                           ca.repmat(limits[lim.name][1], lim.size, 1) for lim in path_limits])
    D_safe = ca.fmax(D, 1e-6)
    grip = ca.sqrt((Fx / (lam * D_safe)) ** 2 + (Fy / D_safe) ** 2)
    y = ca.vertcat(alpha_f, alpha_r, Fz, Fx, Fy, D, grip, kappa, xs["F_drive"] * V, a_t, a_n)
    f = ca.Function(name, [x, u, z, p], [xdot, alg, h, h_scale, y],
                    ["x", "u", "z", "p"], ["xdot", "alg", "h", "h_scale", "y"])
    assert not f.has_free()
    slip_names = tuple(e.name for e in SLIP_RATIOS) if combined else ()
    return VehicleModel(name, tyre, layout, CONTROLS, algebraics, params, OUTPUTS,
                        tuple(path_limits), f,
                        traits={"speed": "free", "lateral": lateral, "slip_ratios": slip_names,
                                **(traits or {})})

