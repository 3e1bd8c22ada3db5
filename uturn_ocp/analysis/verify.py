"""Independent re-integration of a solved turn, and its limits checked between the nodes.

The collocated trajectory satisfies the *discretised* DAE at the collocation points. To check
it against the true dynamics, :func:`verify` integrates the model DAE (semi-explicit index 1:
the states plus the algebraic loop, ``docs/model.md`` §7) with SUNDIALS IDAS through CasADi,
at tight tolerances, **from the initial state only**, under the optimal control as the
transcription defines it: each control held constant on its collocation interval. The
interval boundaries are always ``Result.mesh["t"]`` (the mesh need not be uniform).

The re-integrated trajectory is compared with the collocated one at every sample node of
``Result.trajectory``, and the limits (the model's path limits, every tyre's load, and each
limited state and control) are evaluated on the re-integrated trajectory on a fine grid
inside every interval.

The integrator is :func:`.integrate.simulate`, which also serves an open-loop forward
simulation under a fixed steering input (``scripts/reproduce_paper.py``).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..config.errors import ArgumentError
from ..config.schema import Problem
from ..models import G, WHEELS
from ..models.base import WHEEL_LOAD, VehicleModel
from ..solve import nlp
from ..transcription.error import LIMIT_TOL
from .integrate import ABSTOL, GRID_TOL, RELTOL, SUBSTEPS, Simulation, road_values, simulate
from .results import Result

POSITION_TOL = 0.01
"""Default largest allowed position deviation [m] (1 cm over the whole manoeuvre)."""
HEADING_TOL = 1e-3
"""Default largest allowed yaw (psi) and final course-angle deviation [rad] (0.057 deg)."""
CONSTRAINT_TOL = LIMIT_TOL
"""Default allowed violation of a limit between the nodes, relative to the limit (slip, steer,
steer rate) or to m g (wheel load) [-]: the refinement's limit tolerance."""


# --- the verification --------------------------------------------------------------------

@dataclass(frozen=True)
class Verification:
    """Evidence that a solved turn follows the true dynamics and keeps its limits.

    Deviations compare the re-integrated with the collocated trajectory at every sample node.
    ``violations``: the worst excess over each limit on the fine grid (0.0: none), by limit
    name, in the limit's unit: ``slip`` max|alpha| - alpha_lim [rad], ``wheel_load``
    max(-F_z) [N], ``steer`` max|delta| - delta_max [rad], ``steer_rate`` max|delta_rate| -
    delta_rate_max [rad/s]. Non-finite values mean "not measured".

    ``status`` is 'passed', 'failed' (a deviation or violation above its tolerance, or the
    integrator failed) or 'not_verified' (no solution to check); ``reason`` says why in one line.
    """

    model: str
    status: str
    reason: str
    max_position_deviation: float = math.nan        # [m]
    time_of_max_position_deviation: float = math.nan  # [s]
    max_heading_deviation: float = math.nan          # |psi| gap [rad]
    final_course_angle_error: float = math.nan       # chi(T) re-integrated - heading_change [rad]
    max_time_deviation: float = math.nan             # |t| gap where time is a state [s]
    violations: dict = field(default_factory=dict)
    violations_at: dict = field(default_factory=dict)
    """Where each limit's worst excess is: t [s], or s [m] on a road."""
    position_tol: float = POSITION_TOL               # [m]
    heading_tol: float = HEADING_TOL                 # [rad]
    constraint_tol: float = CONSTRAINT_TOL           # relative [-]
    grid_points: int = 0                             # fine-grid samples checked
    integrator: str = f"idas abstol={ABSTOL:g} reltol={RELTOL:g}"

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def violation(self, name: str) -> float:
        """The excess over limit ``name`` (nan: not measured)."""
        return self.violations.get(name, math.nan)

    def as_dict(self) -> dict:
        """Plain values, each violation as ``<name>_violation``, and ``passed``."""
        out = asdict(self)
        out.update({f"{k}_violation": v for k, v in out.pop("violations").items()})
        out.update({f"{k}_violation_at": v for k, v in out.pop("violations_at").items()})
        out["passed"] = self.passed
        return out


def _excesses(model: VehicleModel, sim: Simulation, values: dict):
    """(name, excess (n, k) in the limit's unit, scale (n, k), parts) of each checked limit on
    the simulated grid: each path limit of the model, every tyre's load (a physical
    requirement whether or not the model constrains it) and each limited state, control and
    algebraic; ``values``: the NLP parameters by name (the limits)."""
    n = sim.t.size

    def block(excess, scale):
        excess = np.asarray(excess, float).reshape(n, -1)
        return excess, np.broadcast_to(np.asarray(scale, float).reshape(n, -1)
                                       if np.ndim(scale) else scale, excess.shape)

    for lim in model.path_limits:
        if lim.name == "wheel_load":
            continue
        sl = model.h.slice(lim.name)
        h, scale = sim.h[:, sl], sim.h_scale[:, sl]
        yield (lim.name, *block(np.maximum(h - lim.upper, lim.lower - h) * scale, scale),
               lim.parts)
    loads = np.column_stack([sim[f"Fz_{w}"] for w in WHEELS])
    yield ("wheel_load", *block(-loads, values["m"] * G), WHEEL_LOAD.parts)
    for layout in (model.x, model.u, model.z):
        for e in layout:
            if e.limit is not None:
                bound = values[e.limit]
                yield (e.label or e.name, *block(np.abs(sim[e.name]) - bound, bound), ())


def limit_excess(model: VehicleModel, sim: Simulation, values: dict) -> dict:
    """{limit name: (worst excess in the limit's unit, its scale, at, part)} on the simulated
    grid (the limits of ``_excesses``); ``at``: the worst sample's independent variable (t,
    or s on a road); ``part``: for a limit of several entries, which one
    (``PathLimit.parts``), else ''."""
    out = {}
    for name, excess, scale, parts in _excesses(model, sim, values):
        i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        part = parts[j] if len(parts) == excess.shape[1] > 1 else ""
        out[name] = (float(excess[i, j]), float(np.max(scale)), float(sim.t[i]), part)
    return out


def interval_excess(result: Result, problem: Problem, substeps: int = SUBSTEPS) -> np.ndarray:
    """The largest excess over any checked limit of the re-integrated ``result`` in each mesh
    interval, (N,), relative to the limit as :func:`verify` measures it (a value above
    ``CONSTRAINT_TOL`` fails the check there; 0 where every limit is kept; inf in the
    interval where IDAS failed, the ones after it unchecked, 0): the true dynamics' view of
    where the mesh needs refining (``solve.refinement.place``)."""
    return mesh_check(result, problem, substeps=substeps)[0]


def mesh_check(result: Result, problem: Problem, position_tol: float = POSITION_TOL,
               heading_tol: float = HEADING_TOL,
               substeps: int = SUBSTEPS) -> tuple[np.ndarray, bool]:
    """What one re-integration of ``result`` says of its mesh, for the free-speed mesh
    placement (``solve.refinement.place``): (the per-interval limit excess of
    :func:`interval_excess`, whether the re-integrated path drifts from the collocated one by
    more than ``position_tol`` [m] or ``heading_tol`` [rad] at a node, as :func:`verify`
    would fail it). Where IDAS fails, the interval it failed in has an infinite excess and
    the rest nothing; a model whose re-integration is no check (the combined-slip magic
    formula's fold, docs/hairpin.md §7) says nothing: zeros, no drift."""
    if result.intervals and _fold_hint(nlp.transcription(problem, result.model,
                                                          result.intervals).model):
        return np.zeros(result.intervals), False
    run = _run(result, problem, substeps)
    if run is None:
        raise ArgumentError("result", result.status, "must hold a solution to re-integrate")
    tr, model, values, sim = run[:4]
    out = np.zeros(tr.intervals)
    checked = sim.interval >= 0
    if not sim.success:
        out[min(int(sim.interval.max()) + 1, tr.intervals - 1)] = np.inf
        return out, False
    for _, excess, scale, _ in _excesses(model, sim, values):
        worst = np.max(excess / np.where(scale > 0, scale, 1.0), axis=1)
        np.maximum.at(out, sim.interval[checked], np.maximum(worst[checked], 0.0))
    position, heading, chi_error, _ = _deviations(result, problem, run)
    drifts = bool(position.max() > position_tol or heading > heading_tol
                  or abs(chi_error) > heading_tol)
    return out, drifts


def limit_units(model: VehicleModel) -> dict:
    """{limit name of :func:`limit_excess`: the unit its excess is in}."""
    out = {lim.name: lim.unit for lim in model.path_limits}
    out["wheel_load"] = WHEEL_LOAD.unit
    for layout in (model.x, model.u, model.z):
        out.update({e.label or e.name: e.unit for e in layout if e.limit is not None})
    return out


def excess_message(name: str, value: float, scale: float, unit: str, tol: float, where: str,
                   part: str = "") -> str:
    """A failed limit check in words: the excess and what was allowed, both in the limit's
    ``unit`` (``tol`` x ``scale``, the limit's size: m g for the loads)."""
    unit = "" if unit == "-" else " " + unit
    return (f"{name.replace('_', ' ')} limit exceeded by {value:.3g}{unit} at {where}"
            + (f", {part}" if part else "")
            + f" (allowed {tol * scale:.3g}{unit} = {tol:g} x {scale:.3g}{unit})")


def _fold_hint(model: VehicleModel) -> str:
    """Why a model with slip ratios as algebraics is hard to re-integrate (or nothing)."""
    if not model.tyre.combined.slip_ratios or model.traits.get("speed") != "free":
        return ""
    return ("; with slip ratios (a combined-slip model) a tyre at its longitudinal limit sits "
            "at the fold of F_x(kappa): the re-integration follows each slip ratio through a "
            "fast lag, and a tyre asked for more than its combined peak spins up or locks "
            "there, its slip ratio running away (docs/hairpin.md §7)")


def verify(result: Result, problem: Problem, position_tol: float = POSITION_TOL,
           heading_tol: float = HEADING_TOL, constraint_tol: float = CONSTRAINT_TOL,
           substeps: int = SUBSTEPS) -> Verification:
    """Re-integrate ``result`` from its initial state and check it (see the module docstring).

    Parameters
    ----------
    result : Result
        A solve of ``problem`` (any N, uniform or not).
    problem : Problem
        The problem it solved (gives the model's structure and the NLP's layout).
    position_tol : float
        Largest allowed position deviation at any sample node [m].
    heading_tol : float
        Largest allowed yaw deviation at any node and course-angle error at the end [rad].
    constraint_tol : float
        Allowed limit violation on the fine grid, relative to the limit (m g for loads) [-].
    substeps : int
        Fine-grid points per interval at which the limits are evaluated.

    Returns
    -------
    Verification
        'not_verified' when ``result`` holds no solution; never raises for a bad solve.
    """
    if not (position_tol > 0 and heading_tol > 0 and constraint_tol >= 0 and substeps >= 1):
        raise ArgumentError("position_tol", (position_tol, heading_tol, constraint_tol, substeps),
                            "tolerances must be > 0 (`constraint_tol` >= 0) and `substeps` >= 1")
    tols = dict(position_tol=position_tol, heading_tol=heading_tol,
                constraint_tol=constraint_tol)
    run = _run(result, problem, substeps)
    if run is None:
        return Verification(result.model, "not_verified",
                            f"no solution to re-integrate (solver status {result.status})",
                            **tols)
    tr, model, values, sim, t_mesh, t_nodes = run
    variable = tr.ocp.horizon.variable
    if not sim.success:
        return Verification(result.model, "failed", f"re-integration failed: {sim.message}"
                            + _fold_hint(model), grid_points=sim.t.size, **tols)
    position, heading, chi_error, time_gap = _deviations(result, problem, run)
    worst = int(np.argmax(position))

    excess = limit_excess(model, sim, values)

    def at(value: float) -> str:
        """Where along the manoeuvre: t [s], or s [m] on a road."""
        return f"{variable} = {value:.3f} {tr.ocp.horizon.unit}"

    failures = []
    if position[worst] > position_tol:
        failures.append(f"position deviation {position[worst] * 100:.3g} cm at "
                        f"{at(t_nodes[worst])} > {position_tol * 100:.3g} cm")
    if heading > heading_tol:
        failures.append(f"heading deviation {heading:.3g} rad > {heading_tol:.3g} rad")
    if abs(chi_error) > heading_tol:
        failures.append(f"final course-angle error {chi_error:.3g} rad > {heading_tol:.3g} rad")
    units = limit_units(model)
    for name, (value, scale, where, part) in excess.items():
        if value > constraint_tol * scale:
            failures.append(excess_message(name, value, scale, units.get(name, "-"),
                                           constraint_tol, at(where), part))
    status = "failed" if failures else "passed"
    reason = "; ".join(failures) + _fold_hint(model) if failures else (
        f"re-integration within {position_tol * 100:.3g} cm and {heading_tol:.3g} rad; "
        "limits kept between the nodes")
    return Verification(result.model, status, reason, float(position[worst]),
                        float(t_nodes[worst]), heading, chi_error, time_gap,
                        {k: max(v, 0.0) for k, (v, *_) in excess.items()},
                        {k: where for k, (_, _, where, _) in excess.items()}, **tols,
                        grid_points=int(sim.t.size))


_last_run: dict = {}
"""The last re-integration of :func:`_run`, by what determines it: the mesh placement's last
check (:func:`mesh_check`) and ``verify`` of the same solution in the same process
(``workflows.solve_and_verify``) integrate once."""


def _run(result: Result, problem: Problem, substeps: int):
    """(transcription, model, parameters by name, simulation, t_mesh, t_nodes) of ``result``
    re-integrated from its initial state under its controls, the nodes among the output
    points; None when it holds no solution."""
    traj, mesh = result.trajectory, result.mesh
    if not traj or not mesh or "P" not in result.warm:
        return None
    tr = nlp.transcription(problem, result.model, result.intervals)
    model = tr.model
    P = np.asarray(result.warm["P"], float)
    p, values = tr.point_parameters(P, [0], [0.0])[0], tr.values(P)
    variable = tr.ocp.horizon.variable  # t, or s on a road (time then a state)
    t_mesh = np.asarray(mesh[variable], float)
    t_nodes = np.asarray(traj[variable], float)
    k_nodes, s_nodes = _locate(t_nodes, t_mesh)
    x0 = {name: traj[name][0] for name in model.x.names}
    controls = {name: np.asarray(mesh[name], float) for name in model.u.names}
    key = (id(tr), substeps, P.tobytes(), t_mesh.tobytes(), t_nodes.tobytes(),
           tuple(float(v) for v in x0.values()), tuple(u.tobytes() for u in controls.values()))
    if _last_run.get("key") != key:
        _last_run.clear()  # a failed integration below leaves nothing behind
        sim = simulate(model, p, t_mesh, controls, x0, substeps=substeps,
                       extra=s_nodes[k_nodes >= 0], road=road_values(tr, P))
        _last_run.update(key=key, sim=sim, transcription=tr)  # tr kept: its id stays its
    return tr, model, values, _last_run["sim"], t_mesh, t_nodes


def _deviations(result: Result, problem: Problem, run) -> tuple[np.ndarray, float, float,
                                                                 float]:
    """(position deviation at every sample node [m], largest heading deviation [rad], final
    course-angle error [rad], largest time deviation [s] on a road, else nan) of the
    re-integration ``run`` (of :func:`_run`, a successful one) from the collocated
    trajectory."""
    tr, _, _, sim, t_mesh, t_nodes = run
    traj = result.trajectory
    # every node is a grid point of its interval (to GRID_TOL): find the nearest by time
    idx = np.clip(np.searchsorted(sim.t, t_nodes), 1, sim.t.size - 1)
    idx = np.where(np.abs(sim.t[idx - 1] - t_nodes) <= np.abs(sim.t[idx] - t_nodes), idx - 1, idx)
    assert np.allclose(sim.t[idx], t_nodes, rtol=0, atol=2 * GRID_TOL * max(1.0, t_mesh[-1]))
    if tr.ocp.horizon.variable == "s":  # road coordinates: positions on the road, heading
        road = tr.ocp.manoeuvre.road(problem)  # relative to it
        x_sim, y_sim = road.xy(sim["s"][idx], sim["n"][idx])
        x_col, y_col = road.xy(traj["s"], traj["n"])
        return (np.hypot(x_sim - x_col, y_sim - y_col),
                float(np.max(np.abs(sim["xi"][idx] - traj["xi"]))),
                0.0,  # no course-angle target: the exit state is free
                float(np.max(np.abs(sim["t"][idx] - traj["t"]))))
    gap = {name: sim[name][idx] - traj[name] for name in ("x", "y", "psi")}
    return (np.hypot(gap["x"], gap["y"]), float(np.max(np.abs(gap["psi"]))),
            float(sim.course_angle[-1] - result.heading_change), math.nan)


def _locate(t: np.ndarray, t_mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval index k (-1 for the start) and fraction s in (0, 1] of each time in the mesh."""
    k = np.clip(np.searchsorted(t_mesh, t, side="left") - 1, -1, t_mesh.size - 2)
    h = np.diff(t_mesh)
    s = np.where(k >= 0, (t - t_mesh[np.maximum(k, 0)]) / h[np.maximum(k, 0)], 0.0)
    return k, s
