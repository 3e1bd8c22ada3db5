"""The ``Result`` of one model's solve: the metrics a user reads, the sampled trajectory and
the state a warm start needs; :func:`result_of` makes one from a ``solve.Solution``."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..models import PAIR, WHEELS, TyreModel, limit_reached, registry
from ..models.registry import FREE_PAIR
from ..ocp import MANOEUVRES
from ..solve.nlp import Solution

METRICS = ("success", "status", "message", "final_time", "effective_radius", "width",
           "steady_state_radius", "steady_state_lateral_acceleration", "steady_state_limited_by",
           "max_lateral_acceleration", "min_wheel_load", "limited_by", "iterations",
           "intervals", "build_time", "solve_time", "heading_change", "attempts")
"""Keys of ``Result.metrics()`` (units: s, m, m/s^2, N)."""


@dataclass
class Result:
    """One model's optimal U-turn. Angles in rad, lengths in m, times in s, forces in N."""

    problem: str
    model: str
    success: bool
    status: str
    message: str
    final_time: float
    effective_radius: float            # (max y - min y) / 2
    width: float                       # max y - min y: the road the turn needs
    steady_state_radius: float         # V^2 / a_y,max of the model's own steady state
    steady_state_lateral_acceleration: float
    steady_state_limited_by: str
    max_lateral_acceleration: float
    min_wheel_load: float
    limited_by: str                    # grip | wheel_lift | steer_limit
    iterations: int
    intervals: int
    build_time: float
    solve_time: float
    heading_change: float              # the course-angle change the turn had to reach [rad]
    attempts: tuple = ("cold",)        # option sets tried, in order (solve.backends.KINDS)
    trajectory: dict = field(default_factory=dict, repr=False)
    mesh: dict = field(default_factory=dict, repr=False)  # t (N+1,) [s], each control (N,)
    warm: dict = field(default_factory=dict, repr=False)  # primal/dual for warm starts
    refinement: dict | None = None     # solve.refine history; None: no refinement
    starts: dict | None = None         # solve.solve_starts spread; None: one start
    grip_table: dict | None = None     # where the loads left a tabulated grip curve
    units: dict = field(default_factory=dict, repr=False)  # trajectory column -> SI unit
    manoeuvre: str = "uturn"           # ``manoeuvre.type`` of the problem
    road: object = field(default=None, repr=False)  # models.road.RoadGeometry (free speed)
    extra: dict = field(default_factory=dict)  # the manoeuvre's own metrics beyond METRICS
    sensitivities: object = field(default=None, repr=False)
    """analysis.sensitivity.Sensitivities when asked for (``solve --sensitivities``)."""
    fine: dict = field(default_factory=dict, repr=False)
    """The solution on a fine grid between the nodes, from the collocation polynomials
    (:func:`fine_sample`): the independent variable, states, algebraics and outputs, for
    figures that must not draw chords between sparse nodes (the g-g diagram)."""
    vehicle: dict = field(default_factory=dict, repr=False)
    """What the figures draw of the car [SI]: ``a``, ``b`` (CG to the front and rear axle),
    ``track_front``, ``track_rear``, ``max_steer``, ``max_steer_rate``."""

    @property
    def free_speed(self) -> bool:
        """Whether the manoeuvre it solved runs at free speed (its ``speed``, said once by the
        manoeuvre: ``ocp.MANOEUVRES``)."""
        return MANOEUVRES[self.manoeuvre].speed == "free"

    @classmethod
    def failure(cls, problem: str, model: str, status: str, message: str,
                heading_change: float, **known) -> "Result":
        """A Result with no solution: every solution metric nan (``known`` fills the rest)."""
        nan = float("nan")
        values = dict(final_time=nan, effective_radius=nan, width=nan, steady_state_radius=nan,
                      steady_state_lateral_acceleration=nan, steady_state_limited_by="unknown",
                      max_lateral_acceleration=nan, min_wheel_load=nan, limited_by="unknown",
                      iterations=-1, intervals=0, build_time=nan, solve_time=nan,
                      attempts=())
        values.update(known)
        return cls(problem=problem, model=model, success=False, status=status, message=message,
                   heading_change=heading_change, **values)

    def metrics(self) -> dict:
        """The metrics of :data:`METRICS` (plus ``refinement``/``starts`` when they ran, and
        the manoeuvre's own, ``extra``: for a free-speed run ``min_speed``, ``exit_speed``...),
        as plain Python values (nan stays nan: ``report.exports`` writes JSON)."""
        out = {}
        for key in METRICS:
            value = getattr(self, key)
            if isinstance(value, np.floating):
                value = float(value)
            elif isinstance(value, np.integer):
                value = int(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[key] = value
        for key in ("refinement", "starts", "grip_table"):  # only when they apply
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.sensitivities is not None:
            out.update(self.sensitivities.as_dict())
        if self.extra:
            out["manoeuvre"] = self.manoeuvre
            out.update(self.extra)
        return out

    @property
    def course_angle(self) -> np.ndarray:
        """chi = psi + beta [rad], the paper's angular position."""
        return self.trajectory["psi"] + self.trajectory["beta"]

    def grip_utilisation(self) -> dict:
        """|F_y| / D(F_z) per tyre [-] (a lifted tyre, D = 0, reads 0)."""
        out = {}
        for w in WHEELS:
            D = self.trajectory[f"D_{w}"]
            Fy = np.abs(self.trajectory[f"Fy_{w}"])
            out[w] = np.divide(Fy, D, out=np.zeros_like(Fy), where=D > 1e-9)
        return out


def result_of(solution: Solution) -> Result:
    """The Result of a solve: metrics from its sampled trajectory (a solve without a point is
    a failure Result that keeps the status, the steady state and the costs)."""
    s, problem = solution, solution.problem
    ss = s.steady
    heading = getattr(problem.manoeuvre, "heading_change", float("nan"))
    known = dict(steady_state_radius=ss.radius, steady_state_lateral_acceleration=ss.ay,
                 steady_state_limited_by=ss.limited_by, intervals=s.transcription.intervals,
                 build_time=s.build_time, solve_time=s.solve_time, attempts=s.attempts,
                 refinement=s.refinement, starts=s.starts, manoeuvre=problem.manoeuvre.type)
    if not s.has_point:
        return Result.failure(problem.name, s.model, s.status, s.message, heading,
                              iterations=s.iterations, **known)
    traj = s.trajectory()
    min_load = float(min(traj[f"Fz_{w}"].min() for w in WHEELS))
    steer = float(np.max(np.abs(traj["delta"]))) if "delta" in traj else 0.0
    limit = limit_reached(min_load, steer, problem.vehicle.mass, problem.vehicle.max_steer)
    size = dict(s.metrics())
    nan = float("nan")
    effective_radius, width = size.pop("effective_radius", nan), size.pop("width", nan)
    size.pop("final_time", None)
    return Result(problem=problem.name, model=s.model, success=s.success, status=s.status,
                  message=s.message, final_time=s.final_time,
                  effective_radius=effective_radius, width=width,
                  max_lateral_acceleration=float(np.max(np.abs(traj["ay"]))),
                  min_wheel_load=min_load, limited_by=limit or "grip",
                  iterations=s.iterations, heading_change=heading,
                  trajectory=traj, mesh=s.transcription.control_mesh(s.w, s.P), warm=s.warm,
                  grip_table=grip_table_range(problem, traj), units=units(s.transcription),
                  extra=size, road=road_of(s), fine=fine_sample(s), vehicle=vehicle_of(problem),
                  **known)


FINE_PER_INTERVAL = 8
"""Samples per collocation interval of :func:`fine_sample`."""


def fine_sample(solution: Solution, per_interval: int = FINE_PER_INTERVAL) -> dict:
    """The solution at ``per_interval`` evenly spaced points of every interval (and the end)
    from its collocation polynomials (``transcription.Polynomial``: states and algebraics
    interpolated, controls held), with the model outputs evaluated there: named columns
    like ``Transcription.sample``'s, without the controls, and ``interval``, the interval
    of each sample (the algebraics and outputs may jump between intervals, where the
    controls do)."""
    tr, poly = solution.transcription, solution.polynomial()
    h = np.diff(poly.t_mesh)
    local = np.arange(per_interval) / per_interval
    t = np.r_[(poly.t_mesh[:-1, None] + h[:, None] * local[None, :]).ravel(), poly.T]
    X, Z, U = poly.state(t), poly.algebraic(t), poly.control(t)
    model = tr.model
    interval = np.r_[np.repeat(np.arange(poly.intervals), per_interval), poly.intervals - 1]
    tau = np.r_[np.tile(local, poly.intervals), 1.0]
    out = model.evaluate(X, U, Z, tr.point_parameters(solution.P, interval, tau))
    return {tr.ocp.horizon.variable: t, "interval": interval, **model.x.columns(X),
            **model.z.columns(Z), **model.y.columns(out["y"])}


def road_of(solution: Solution):
    """The road the manoeuvre ran on (``manoeuvre.road(problem)``; None for a manoeuvre
    without one, the U-turn)."""
    manoeuvre = solution.transcription.ocp.manoeuvre
    return manoeuvre.road(solution.problem) if hasattr(manoeuvre, "road") else None


def vehicle_of(problem) -> dict:
    """The car's geometry and steering limits the figures draw (:attr:`Result.vehicle`)."""
    v = problem.vehicle
    return {"a": (1 - v.weight_front) * v.wheelbase, "b": v.weight_front * v.wheelbase,
            "track_front": v.track_front, "track_rear": v.track_rear,
            "max_steer": v.max_steer, "max_steer_rate": v.max_steer_rate}


def units(transcription) -> dict:
    """{trajectory column: SI unit} of a transcription's model: the independent variable
    (time t, or distance s), then its layouts' entries."""
    h, model = transcription.ocp.horizon, transcription.model
    return {h.variable: h.unit, **{e.name: e.unit for lay in (model.x, model.u, model.z, model.y)
                                   for e in lay}}


def grip_table_range(problem, trajectory: dict) -> dict | None:
    """Where a tabulated grip curve was used outside its data (None for a formula): the
    table's load range [N] and, per wheel, the smallest and largest load [N] and the time
    spent outside the range [s]; ``left`` says whether any wheel left it (the curve continues
    linearly with its end slopes there, an extrapolation the data does not support)."""
    grip = problem.tyre.grip
    data = TyreModel.of(problem.tyre).grip_curve.load_range(grip)
    if data is None:
        return None
    lo, hi = data
    t = np.asarray(trajectory["t"], float)
    wheels = {}
    for w in WHEELS:
        load = np.asarray(trajectory[f"Fz_{w}"], float)
        outside = (load < lo) | (load > hi)
        seconds = float(np.sum(np.diff(t)[outside[1:] | outside[:-1]]))
        wheels[w] = {"min_load": float(load.min()), "max_load": float(load.max()),
                     "seconds_outside": seconds}
    left = any(v["min_load"] < lo or v["max_load"] > hi for v in wheels.values())
    return {"range": [lo, hi], "left": left, "wheels": wheels}


def radius_ratio(results: dict) -> float | None:
    """R_eff(four_wheel) / R_eff(bicycle) when both solved, else None (``models.PAIR``)."""
    b, f = (results.get(name) for name in PAIR)
    if b is None or f is None or not (b.success and f.success):
        return None
    return f.effective_radius / b.effective_radius


def ratios(results: dict) -> dict:
    """``{model: {radius_to_bicycle, time_to_bicycle, radius_to_four_wheel,
    time_to_four_wheel}}`` for every solved model beside the pair (the roll model, say):
    its R_eff and T over those of the bicycle and of the quasi-static four-wheel model of its
    kind (``models.PAIR`` or ``FREE_PAIR``), each None where that model did not solve (and
    the radius ones at free speed, where there is no R_eff)."""
    out = {}
    for name, r in results.items():
        if name in PAIR + FREE_PAIR or not r.success:
            continue
        entry = {}
        for to, other in zip(("bicycle", "four_wheel"), registry.pair(registry.info(name).speed)):
            o = results.get(other)
            ok = o is not None and o.success
            entry[f"radius_to_{to}"] = (r.effective_radius / o.effective_radius
                                       if ok and np.isfinite(o.effective_radius) else None)
            entry[f"time_to_{to}"] = r.final_time / o.final_time if ok else None
        out[name] = entry
    return out
