"""What the free-speed manoeuvres share: distance s along the road as the independent variable
on a fixed horizon (the road length), time a state, minimum final time as the objective.

:class:`FreeSpeed` is the base of ``hairpin``, ``skidpad`` and ``acceleration``. It gives
the sign bounds (drive and brake forces >= 0), the road-edge constraint |n| <= n_max at every
collocation point and node, a mesh with nodes on the arc's ends, a start point from a
quasi-steady speed profile along the centre line, the scales, and the metrics of a solved
run (entry, minimum and exit speed, where braking starts, the trail-braking overlap, the
peak friction-ellipse use). docs/hairpin.md states the problems.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, ClassVar

import casadi as ca
import numpy as np

from ..config.errors import NO_VALUE, ProblemError
from ..config.schema import Problem
from ..models.base import VehicleModel
from ..models.blocks import G, WHEELS, downforce, drag, static_loads, wheel_shares
from ..models.free_steady import SteadyCircle, steady_circle
from ..models.layout import Entry, Layout
from ..models.road import RoadGeometry
from ..models.steady_state import SteadyState
from ..models.free_speed import STATES as CHASSIS_STATES, drive_front_share
from ..models.tyres import TyreModel, longitudinal_ratio
from .base import Horizon, Ocp, Start

CONTROL_WEIGHT = 1e-4
"""Weight of the mean squared scaled controls (steer rate, force rates) [-]: picks one of
near-equal optima without moving the time measurably."""
JUMP_WEIGHT = 1e-5
"""Weight of the summed squared jumps of the scaled controls between intervals [-]
(``Ocp.jump_weight``): no chattering controls on fine meshes (docs/hairpin.md §5.1)."""
BRAKING_FORCE = 100.0
"""A brake force above this is braking, in the metrics [N]."""
TURNING_ACCELERATION = 1.0
"""A lateral acceleration above this is turning, in the metrics [m/s^2] (about 0.1 g)."""
FINAL_TIME = Layout.of(Entry("tf", "s", "time at the exit line"))
STEER_MARGIN = 1.15
"""The start's path on the arc has at least this times the kinematic radius L / tan(delta_max)
[-] (outside the centre line if need be, as far as the road allows)."""
GUESS_GRIP = 0.7
"""Share of mu g the start's speed profile brakes and accelerates at [-]."""
ARC_DENSITY = 2.0
"""Mesh intervals per metre on the arc, relative to the straights [-]."""
STRAIGHT_CURVATURE = 1e-9
"""A piece of the road with |kappa| below this is straight, for the mesh [1/m]."""
TOP_SPEED = 40.0
"""Speed [m/s] of the downforce counted in the free-speed wheel-load bound."""


@dataclass(frozen=True)
class FreeGuess:
    """A quasi-steady run along the centre line: the speed ``V(s)`` [m/s], the lateral offset
    ``n(s)`` [m], the road, and the time at the end ``T`` [s]."""

    road: RoadGeometry
    V: Callable
    n: Callable
    T: float
    V_max: float
    circle: SteadyCircle | None = None
    radius: float = math.nan
    """Radius of the start's path on the arc [m] (nan: the centre line's)."""
    n_arc: float = 0.0
    """Lateral offset of the start's path on the arc [m] (outwards < 0 when the centre line
    is too tight for the steer lock)."""


def _mu(problem: Problem) -> float:
    """Grip coefficient D(F_z)/F_z at the mean static load, crudely, for the start [-]."""
    tyre = TyreModel.of(problem.tyre)
    values = {e.name: e.value(problem) for e in tyre.params}
    Nf, Nr = static_loads({"m": problem.vehicle.mass, "wf": problem.vehicle.weight_front})
    F = (Nf + Nr) / 2
    return float(tyre.grip(F, values)) / F


class FreeSpeed:
    """The shared part of a free-speed manoeuvre (subclasses are frozen dataclasses)."""

    speed: ClassVar[str] = "free"
    name: ClassVar[str] = "free"
    branches: ClassVar[bool] = False
    """No known branches of optima: a re-mesh starts warm from the moved solution alone."""
    place_mesh: ClassVar[bool] = True
    """The default mesh is placed on the path limits after the first solve
    (``transcription.place`` null: solve.refinement.place), so it keeps them between the
    collocation points as ``--verify`` checks."""
    quadrature_states: ClassVar[bool] = True
    """s and t by quadrature (``transcription.quadrature`` null; docs/hairpin.md §5.1)."""

    # --- pieces of the Ocp ------------------------------------------------------------------
    def free_ocp(self, model: VehicleModel, **specific) -> Ocp:
        """The Ocp with what every free-speed manoeuvre shares (the road horizon, the signs,
        the footprint on the road at every point and node, minimum final time, the control
        weights, merged subexpressions) and its ``specific`` fields: parameters, globals,
        initial, terminal, initial_constraints."""
        return Ocp(model=model, horizon=self.horizon(), final={}, signs=self.signs(model),
                   path=self.on_road, nodes=self.on_road, objective=self.objective,
                   control_weight=CONTROL_WEIGHT, jump_weight=JUMP_WEIGHT, manoeuvre=self,
                   merge_subexpressions=True, **specific)

    @staticmethod
    def horizon() -> Horizon:
        return Horizon(free=False, length="road_length", variable="s", unit="m")

    @staticmethod
    def signs(model: VehicleModel) -> dict:
        return {k: (0.0, np.inf) for k in ("F_drive", "F_brake") if k in model.x}

    def road(self, problem: Problem) -> RoadGeometry:
        """The manoeuvre's road for ``problem`` (each manoeuvre builds its own)."""
        raise NotImplementedError

    @staticmethod
    def n_max(problem: Problem) -> float:
        """Largest |n| of the CG with the footprint (half the larger track, margin) [m]."""
        road, v = problem.road, problem.vehicle
        return road.width / 2 - max(v.track_front, v.track_rear) / 2 - road.margin

    def road_parameters(self) -> Layout:
        return Layout.of(
            Entry("road_length", "m", "road length, entry line to exit line", source="road",
                  derive=lambda p: self.road(p).length),
            Entry("n_max", "m", "largest |n| with the footprint on the road", source="road.width",
                  derive=lambda p: self.road(p).n_max),
            Entry("wheel_n_max", "m", "largest |n| of a tyre centre: w/2 - margin",
                  source="road.width",
                  derive=lambda p: p.road.width / 2 - p.road.margin))

    footprint: ClassVar[str] = "track"
    """What stays on the road (``road.footprint``; the hairpin takes it from the problem)."""

    def on_road(self, x, g, q):
        """|n| <= n_max (``track``), or (``wheels``, a car) every tyre centre within
        ``w/2 - margin`` of the centre line: n_i = n + v_i - kappa u_i^2 / 2 with the tyre's
        body position (x_i, y_i) turned by xi, u_i = x_i cos xi - y_i sin xi along the road
        and v_i = x_i sin xi + y_i cos xi across it (the arc's curvature to second order in
        the car's size, exact on the straights)."""
        if self.footprint != "wheels" or "xi" not in x or "beta" not in x:
            return [(x["n"] / q["n_max"], -1.0, 1.0)]
        a, b = (1 - q["wf"]) * q["L"], q["wf"] * q["L"]
        kappa = q["kappa"]
        out = []
        for x_i, half in ((a, q["tf"] / 2), (-b, q["tr"] / 2)):
            for y_i in (half, -half):
                u = x_i * ca.cos(x["xi"]) - y_i * ca.sin(x["xi"])
                v = x_i * ca.sin(x["xi"]) + y_i * ca.cos(x["xi"])
                out.append(((x["n"] + v - kappa * u * u / 2) / q["wheel_n_max"], -1.0, 1.0))
        return out

    @staticmethod
    def final_time(x, g, q):
        return [(x["t"] / q["scale_tf"] - g["tf"], 0.0, 0.0)]

    @staticmethod
    def objective(T_scaled, g):
        return g["tf"]

    # --- numbers for one problem ------------------------------------------------------------
    def fractions(self, problem: Problem, intervals: int) -> np.ndarray:
        """Interval lengths as fractions of the road [-]: nodes where the curvature jumps,
        the curved pieces ARC_DENSITY times denser than the straights, uniform on each piece
        (``transcription.grading`` is the U-turn's: grading the straights towards the arc
        measured worse, docs/validation.md §5). A road of more pieces than half the
        intervals (a smoothed line from a file) gets the same density without nodes on the
        jumps: the intervals equidistribute it."""
        road = self.road(problem)
        pieces = [(length, ARC_DENSITY if abs(k) > STRAIGHT_CURVATURE else 1.0)
                  for length, k in road.pieces]
        if len(pieces) > intervals // 2:
            return _equidistributed(pieces, intervals)
        weight = np.array([length * w for length, w in pieces])
        counts = np.maximum(1, np.floor(intervals * weight / weight.sum())).astype(int)
        while counts.sum() < intervals:  # hand out the rest where intervals are longest
            counts[np.argmax(weight / counts)] += 1
        while counts.sum() > intervals:
            counts[np.argmax(counts)] -= 1
        f = np.concatenate([np.full(c, length / c) for (length, _), c in zip(pieces, counts)])
        return f / f.sum()

    # --- what a problem must satisfy -------------------------------------------------------
    def check(self, problem: Problem) -> None:
        """A free-speed manoeuvre needs a powertrain, brakes and a road wider than the car:
        a ProblemError otherwise."""
        for key in ("powertrain", "brakes"):
            if getattr(problem.vehicle, key) is None:
                raise ProblemError(f"vehicle.{key}", NO_VALUE,
                                   f"required key is missing (manoeuvre.type {self.name!r} "
                                   "is at free speed)")
        self.check_width(problem)

    @staticmethod
    def check_width(problem: Problem) -> None:
        v, road = problem.vehicle, problem.road
        need = max(v.track_front, v.track_rear) + 2 * road.margin
        if road.width <= need:
            raise ProblemError("road.width", road.width,
                               f"must be > {need:.4g} m, the car's footprint (the larger track "
                               f"{max(v.track_front, v.track_rear):.4g} m plus twice "
                               f"road.margin {road.margin:.4g} m)")

    @staticmethod
    def max_wheel_load(problem: Problem) -> float:
        """Largest load a tyre can reach [N]: the whole car and its downforce at
        TOP_SPEED on one tyre (longitudinal and lateral transfer together)."""
        v = problem.vehicle
        a = v.aero
        return v.mass * G + 0.5 * a.air_density * a.lift_area * TOP_SPEED ** 2

    def reference(self, problem: Problem, model: VehicleModel):
        """(SteadyState, FreeGuess): the steady circle on the arc's centre line (nan for a
        straight or the point mass) and the start's speed profile."""
        road = self.road(problem)
        radius = self.circle_radius(road)
        R_kin = problem.vehicle.wheelbase / math.tan(problem.vehicle.max_steer)
        if road.arc_angle > 0 and radius < STEER_MARGIN * R_kin:  # too tight for the lock
            radius = min(STEER_MARGIN * R_kin, road.centre_radius + 0.9 * road.n_max)
        circle = self.circle(problem, model, radius)
        guess = self.guess(problem, road, circle, radius)
        return _steady_state(circle), guess

    @staticmethod
    def circle_radius(road: RoadGeometry) -> float:
        return road.centre_radius

    @staticmethod
    def circle(problem, model, radius) -> SteadyCircle | None:
        if model.traits.get("speed") != "free" or "beta" not in model.x or radius <= 0:
            return None
        found = steady_circle(problem, model, radius)
        return found if found.success else None

    def entry_speed(self, problem: Problem) -> float:
        return problem.manoeuvre.entry_speed

    def guess(self, problem: Problem, road: RoadGeometry, circle,
              radius: float | None = None) -> FreeGuess:
        """A forward-backward speed profile along the centre line (on the arc a circle of
        ``radius``, outside the centre line when that is too tight for the steer lock): the
        arc, and the steer ramps either side of it, at the steady circle's speed (or 0.8 mu g
        lateral); from the entry speed, accelerating at GUESS_GRIP mu g (or the power limit)
        and braking at GUESS_GRIP mu g in between."""
        radius = road.centre_radius if radius is None else radius
        v = problem.vehicle
        mu = _mu(problem)
        a = GUESS_GRIP * mu * G
        V_e = self.entry_speed(problem)
        grid = np.linspace(0.0, road.length, 2001)
        limit = np.full(grid.size, 60.0)
        if road.arc_angle > 0:
            V_arc = circle.V if circle is not None else math.sqrt(0.8 * mu * G * radius)
            delta = circle.delta if circle is not None else math.atan(v.wheelbase / radius)
            ramp = V_arc * abs(delta) / v.max_steer_rate
            on = (grid >= road.arc_start - ramp) & (grid <= road.arc_end + ramp)
            limit[on] = V_arc
        power = v.powertrain.max_power / v.mass if v.powertrain is not None else np.inf
        fwd = np.empty_like(grid)
        fwd[0] = min(V_e, limit[0])
        ds = np.diff(grid)
        for i, h in enumerate(ds):
            accel = min(a, power / fwd[i])
            fwd[i + 1] = min(math.sqrt(fwd[i] ** 2 + 2 * accel * h), limit[i + 1])
        back = fwd.copy()
        for i in range(grid.size - 2, -1, -1):
            back[i] = min(back[i], math.sqrt(back[i + 1] ** 2 + 2 * a * ds[i]))
        speed = back

        def V(s):
            return np.interp(np.asarray(s, float), grid, speed)

        T = float(np.sum(ds * 0.5 * (1 / speed[1:] + 1 / speed[:-1])))
        return FreeGuess(road, V, lambda s: 0 * np.asarray(s, float), T, float(speed.max()),
                         circle, radius, road.centre_radius - radius)

    def scales(self, problem: Problem, guess: FreeGuess) -> dict:
        road = guess.road
        V = guess.V_max
        r = V * road.kappa if road.kappa > 0 else 1.0
        return {"scale_s": road.length, "scale_n": max(road.n_max, 0.1), "scale_xi": 0.3,
                "scale_V": V, "scale_beta": 0.05, "scale_r": max(r, 0.5), "scale_t": guess.T,
                "scale_ax": G, "scale_ay": G, "scale_tf": guess.T}

    def start(self, problem: Problem, guess: FreeGuess) -> Start:
        """The quasi-steady run ``guess`` as a start point (s the independent variable): on
        the arc the steady circle's sideslip and steer (kinematic without one), ramped in
        before the arc and out after it at the steer-rate limit."""
        road, v = guess.road, problem.vehicle
        m, L = v.mass, v.wheelbase
        q = {"rho": v.aero.air_density, "CdA": v.aero.drag_area, "ClA": v.aero.lift_area}
        grid = np.linspace(0, road.length, 4001)
        vg = guess.V(grid)
        t_grid = np.r_[0, np.cumsum(np.diff(grid) * 0.5 * (1 / vg[1:] + 1 / vg[:-1]))]
        dV2 = np.gradient(vg ** 2, grid)
        circle = guess.circle
        radius = guess.radius if math.isfinite(guess.radius) else road.centre_radius
        delta_arc = circle.delta if circle is not None else float(np.arctan(L / radius))
        beta_arc = circle.beta if circle is not None else 0.0
        F_arc = circle.F_drive if circle is not None else 0.0
        V_arc = float(guess.V(np.array([0.5 * (road.arc_start + road.arc_end)]))[0])
        ramp = max(V_arc * abs(delta_arc) / v.max_steer_rate, 1e-3)  # [m]

        def weight(s):
            """0 on the straights, 1 on the arc, ramped over ``ramp`` metres each side."""
            s = np.asarray(s, float)
            if road.arc_angle <= 0:
                return 0 * s
            if road.entry <= 0 and road.exit <= 0:
                return 1 + 0 * s
            up = np.clip((s - road.arc_start + ramp) / ramp, 0, 1) if road.entry > 0 else 1
            down = np.clip((road.arc_end + ramp - s) / ramp, 0, 1) if road.exit > 0 else 1
            return np.minimum(up, down)

        def along(s):
            s = np.asarray(s, float)
            V = guess.V(s)
            a_t = np.interp(s, grid, dV2 / 2)
            resist = drag(V, q) + v.rolling_resistance * (m * G + downforce(V, q))
            w = weight(s)
            F = m * a_t + np.maximum(resist, w * F_arc)
            return V, a_t, F, (w / radius if road.arc_angle > 0 else 0 * w), w

        def states(s):
            V, a_t, F, k, w = along(s)
            return {"s": np.asarray(s, float), "n": guess.n(s) + w * guess.n_arc, "xi": 0 * V,
                    "V": V,
                    "beta": w * beta_arc, "r": V * k, "delta": w * delta_arc,
                    "F_drive": np.maximum(F, 0), "F_brake": np.maximum(-F, 0),
                    "t": np.interp(s, grid, t_grid)}

        def algebraics(s):
            V, a_t, F, k, w = along(s)
            return {"ax": a_t, "ay": V * V * k, **slip_ratios(problem, F)}

        controls = start_controls(along, states, grid, t_grid, m)
        return Start(road.length, states, algebraics, controls, {"tf": guess.T})

    # --- reading a solution -----------------------------------------------------------------
    @staticmethod
    def metric_weights(trajectory: dict) -> dict:
        """The differentiable metric as a linear functional of the solution (what
        ``analysis.sensitivity`` differentiates): ``final_time``, the time state at the exit
        line (the last sample)."""
        e = np.zeros(np.asarray(trajectory["t"]).size)
        e[-1] = 1.0
        return {"final_time": {"t": e}, "ties": ()}

    def metrics(self, trajectory: dict) -> dict:
        """What a free-speed run did: ``final_time`` [s], ``entry_speed``, ``min_speed``,
        ``exit_speed`` [m/s], ``braking_start``/``braking_end`` (distance where the brake
        force first exceeds / last exceeds BRAKING_FORCE) [m], ``arc_start`` [m],
        ``trail_braking_time`` (time braking while |a_y| > TURNING_ACCELERATION) [s],
        ``peak_grip_use`` (largest friction-ellipse use of any tyre) [-], ``max_power`` [W]."""
        t, s, V = (np.asarray(trajectory[k], float) for k in ("t", "s", "V"))
        out = {"final_time": float(t[-1]), "entry_speed": float(V[0]),
               "min_speed": float(V.min()), "exit_speed": float(V[-1]),
               "distance_of_min_speed": float(s[np.argmin(V)])}
        kappa = np.asarray(trajectory.get("kappa_road", 0 * s), float)
        on_arc = np.flatnonzero(kappa > 0)
        out["arc_start"] = float(s[on_arc[0] - 1]) if on_arc.size else math.nan
        brake = np.asarray(trajectory.get("F_brake", trajectory.get("F_lon", 0 * s)), float)
        braking = brake > BRAKING_FORCE if "F_brake" in trajectory else -brake > BRAKING_FORCE
        where = np.flatnonzero(braking)
        out["braking_start"] = float(s[where[0]]) if where.size else math.nan
        out["braking_end"] = float(s[where[-1]]) if where.size else math.nan
        turning = np.abs(np.asarray(trajectory["ay"], float)) > TURNING_ACCELERATION
        both = (braking & turning).astype(float)
        out["trail_braking_time"] = float(np.sum(np.diff(t) * 0.5 * (both[1:] + both[:-1])))
        grips = [np.asarray(trajectory[f"grip_{w}"], float) for w in WHEELS
                 if f"grip_{w}" in trajectory] or [np.asarray(trajectory.get("grip", [np.nan]))]
        out["peak_grip_use"] = float(max(np.max(g) for g in grips))
        out["max_power"] = float(np.max(trajectory.get("power", [np.nan])))
        return out


def _equidistributed(pieces: list[tuple[float, float]], intervals: int) -> np.ndarray:
    """Fractions of ``intervals`` intervals of equal weight (length x density) over the
    pieces (length [m], density [-])."""
    lengths = np.array([length for length, _ in pieces])
    edges = np.r_[0.0, np.cumsum(lengths)]
    work = np.r_[0.0, np.cumsum([length * w for length, w in pieces])]
    nodes = np.interp(np.linspace(0.0, work[-1], intervals + 1), work, edges)
    f = np.diff(nodes)
    return f / f.sum()


def start_controls(along, states, grid, t_grid, mass: float):
    """``controls(s_mesh)`` of a quasi-steady start: the rates of its steer and forces between
    the mesh nodes (``states``), and the point mass's forces at each interval's middle
    (``along(s)`` -> V, a_t, F, kappa, ...); ``t_grid`` the time at the distances ``grid``."""
    def controls(s_mesh):
        V, _, F, k = along(0.5 * (s_mesh[:-1] + s_mesh[1:]))[:4]
        dt = np.diff(np.interp(s_mesh, grid, t_grid))
        x = states(s_mesh)
        rates = {name: np.diff(x[src]) / dt for name, src in
                 (("delta_rate", "delta"), ("F_drive_rate", "F_drive"),
                  ("F_brake_rate", "F_brake"))}
        return {**rates, "F_lon": F, "F_lat": mass * V * V * k}
    return controls


def slip_ratios(problem: Problem, F) -> dict:
    """``{kappa_<wheel>: (n,)}`` of a start with total longitudinal force ``F`` (n,) [N]: each
    tyre's share of the drive (F > 0) or brake force at its static load, on the combined-slip
    model's pure longitudinal curve (``CombinedModel.start_slip_ratio``; zeros with the
    friction ellipse, whose models have no slip ratios) [-]."""
    F = np.asarray(F, float)
    tyre = TyreModel.of(problem.tyre)
    if not tyre.combined.slip_ratios:
        return {f"kappa_{w}": 0 * F for w in WHEELS}
    v = problem.vehicle
    values = {e.name: e.value(problem) for e in tyre.params}
    combined = {e.name: e.value(problem) for e in tyre.combined_params}
    loads = static_loads({"m": v.mass, "wf": v.weight_front})
    drive = np.asarray(wheel_shares(drive_front_share(problem))).ravel()
    brake = np.asarray(wheel_shares(v.brakes.balance_front)).ravel()
    out = {}
    for i, w in enumerate(WHEELS):
        D_x = longitudinal_ratio(problem) * float(tyre.grip(loads[0 if i < 2 else 1],
                                                                        values))
        share = np.where(F >= 0, drive[i], brake[i])
        out[f"kappa_{w}"] = tyre.combined.start_slip_ratio(share * F, D_x, combined)
    return out


def _steady_state(circle: SteadyCircle | None) -> SteadyState:
    """The steady circle in the form the results read (nan when there is none)."""
    if circle is None:
        nan = math.nan
        return SteadyState(False, nan, nan, nan, nan, nan, (nan, nan), (nan,) * 4, "none")
    return SteadyState(True, circle.V ** 2 / circle.radius, circle.radius, circle.beta,
                       circle.V / circle.radius, circle.delta, (math.nan, math.nan), circle.Fz,
                       circle.limited_by)


def own_states(model: VehicleModel) -> tuple[str, ...]:
    """The model's states beyond the chassis' (``models.free_speed.STATES``; the roll and
    pitch, say): 0 at an entry line (:func:`initial_values`), periodic on the skidpad."""
    return tuple(n for n in model.x.names if n not in CHASSIS_STATES.names)


def initial_values(model: VehicleModel, names) -> dict:
    """``{state: 0}`` for those of ``names`` the model has and its own (:func:`own_states`):
    the car crosses an entry line settled (no roll or pitch), as the U-turn starts."""
    return {k: 0.0 for k in tuple(names) + own_states(model) if k in model.x}
