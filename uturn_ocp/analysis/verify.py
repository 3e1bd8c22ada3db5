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

:func:`simulate` is the one integrator: it takes any piecewise-constant control, so the same
code serves the verification and an open-loop forward simulation under a fixed steering input
(``scripts/reproduce_paper.py``).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from ..config.errors import ArgumentError
from ..config.schema import Problem
from ..models import G, WHEELS
from ..models.base import WHEEL_LOAD, VehicleModel
from ..solve import nlp
from ..transcription import road_data
from ..transcription.collocation import lagrange
from ..transcription.error import LIMIT_TOL
from .results import Result

ABSTOL = 1e-10
"""IDAS absolute tolerance [SI units of each state]."""
RELTOL = 1e-10
"""IDAS relative tolerance [-]."""
MAX_STEPS = 200_000
"""IDAS step limit per interval."""

POSITION_TOL = 0.01
"""Default largest allowed position deviation [m] (1 cm over the whole manoeuvre)."""
HEADING_TOL = 1e-3
"""Default largest allowed yaw (psi) and final course-angle deviation [rad] (0.057 deg)."""
CONSTRAINT_TOL = LIMIT_TOL
"""Default allowed violation of a limit between the nodes, relative to the limit (slip, steer,
steer rate) or to m g (wheel load) [-]: the refinement's limit tolerance."""
SUBSTEPS = 8
"""Default fine-grid points per collocation interval at which the limits are checked."""


# --- the integrator ----------------------------------------------------------------------

@dataclass(frozen=True)
class Simulation:
    """An open-loop simulation on a fine grid (SI units).

    ``t`` (n,) [s]; ``columns``: every state, control (the value held on the interval that
    ends at or contains the sample), algebraic and model output by name, (n,) each; ``h``,
    ``h_scale`` (n, nh) the model's path limits in units of their scales, and the scales;
    ``interval`` (n,) the mesh interval of each sample (-1 for t = 0). ``success`` is False
    when IDAS failed; the arrays then stop at the last interval it completed and ``message``
    says why.
    """

    t: np.ndarray
    columns: dict
    h: np.ndarray
    h_scale: np.ndarray
    interval: np.ndarray
    success: bool
    message: str

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def course_angle(self) -> np.ndarray:
        """chi = psi + beta [rad]."""
        return self.columns["psi"] + self.columns["beta"]


@lru_cache(maxsize=64)
def _interval_integrator(model: VehicleModel, grid: tuple, road_tau: tuple = ()) -> ca.Function:
    """IDAS over one interval in normalised time s in [0, 1], output at ``grid`` (s values).

    Parameters are [u, h, p, r]: the controls held on the interval, the interval length [s],
    the model parameters and, for a model that reads road data (``Entry.road``), their values
    at the local times ``road_tau`` of the interval, which the DAE interpolates (the
    polynomial through them, as the transcription does): one integrator serves any
    (non-uniform) mesh and any road.
    """
    x, z, t = ca.SX.sym("x", model.x.size), ca.SX.sym("z", model.z.size), ca.SX.sym("t")
    nu, road = model.u.size, [e for e in model.p if e.road is not None]
    q = ca.SX.sym("q", nu + 1 + model.p.size + len(road) * len(road_tau))
    p = q[nu + 1:nu + 1 + model.p.size]
    if road:
        weights, r = road_data.basis(np.asarray(road_tau), t), q[nu + 1 + model.p.size:]
        n_tau = len(road_tau)
        value = {e.name: sum(weights[j] * r[i * n_tau + j] for j in range(n_tau))
                 for i, e in enumerate(road)}
        p = ca.vertcat(*[value[e.name] if e.road is not None else p[model.p.slice(e.name)]
                         for e in model.p])
    out = model.f(x=x, u=q[:nu], z=z, p=p)
    dae = {"x": x, "z": z, "t": t, "p": q, "ode": q[nu] * out["xdot"], "alg": out["alg"]}
    return ca.integrator("reintegrate", "idas", dae, 0.0, list(grid),
                         {"abstol": ABSTOL, "reltol": RELTOL, "max_num_steps": MAX_STEPS})


GRID_TOL = 1e-9
"""Output fractions of an interval closer than this are one point [-]: the collocation points'
fractions, computed on a non-uniform mesh as (t - t_k) / h_k, differ from interval to interval
by round-off (up to 1e-13 where h_k is small against t), and each distinct value would be an
output point of every interval."""


def _grid(substeps: int, extra=()) -> tuple:
    """Sorted normalised output times in (0, 1]: a uniform fine grid and ``extra`` points, those
    within ``GRID_TOL`` of each other merged."""
    s = np.r_[np.linspace(0.0, 1.0, substeps + 1)[1:], np.asarray(extra, float)]
    s = np.sort(s[(s > 0) & (s <= 1)])
    keep = np.r_[True, np.diff(s) > GRID_TOL] if s.size else np.zeros(0, bool)
    return tuple(float(v) for v in np.round(s[keep], 12))


def simulate(model: VehicleModel, p: np.ndarray, t_mesh, controls: dict, x0: dict | None = None,
             substeps: int = SUBSTEPS, extra=(), road=None) -> Simulation:
    """Integrate the model DAE under controls held constant on each mesh interval.

    Parameters
    ----------
    model : VehicleModel
        ``models.build(name, tyre)``.
    p : array (n_p,)
        Model parameter vector (``model.param_values(problem)``).
    t_mesh : array (N + 1,)
        Interval boundaries [s], increasing, t_mesh[0] the start; need not be uniform.
    controls : dict
        Each control by name, (N,): the value held on each interval (e.g. ``delta_rate``
        [rad/s]); every control of the model.
    x0 : dict, optional
        Initial state by name (missing states 0; default: straight running at the origin).
    substeps : int
        Uniform output points per interval (the interval end included).
    extra : sequence of float
        Further output points, as fractions of an interval in (0, 1] (e.g. collocation points).
    road : (tau (d,), values (N, n d)), optional
        For a model that reads road data (``Entry.road``, n entries): their values at the
        local times ``tau`` of every interval, entry after entry (the transcription's, as
        :func:`road_values` gives them); interpolated in between.

    Returns
    -------
    Simulation
        Samples at t_mesh[0] and at the output points of every interval. An IDAS failure is
        reported in ``success``/``message``, never raised.
    """
    t_mesh = np.asarray(t_mesh, float)
    N = t_mesh.size - 1
    rates = model.u.rows({name: np.asarray(controls[name], float) for name in model.u.names}) \
        if N > 0 else np.zeros((0, model.u.size))
    if t_mesh.ndim != 1 or rates.shape != (N, model.u.size) or np.any(np.diff(t_mesh) <= 0):
        raise ArgumentError("t_mesh", t_mesh.shape, "must be increasing (N + 1,) with every "
                            f"control (N,), got controls {rates.shape}")
    grid = _grid(substeps, extra)
    road_tau, road_at = (tuple(float(v) for v in road[0]), np.asarray(road[1], float)) \
        if road is not None else ((), np.zeros((N, 0)))
    F = _interval_integrator(model, grid, road_tau)
    s = np.asarray(grid)
    p = np.asarray(p, float)
    xk = model.x.pack(x0 or {}, default=0.0)
    uk = rates[0] if N else np.zeros(model.u.size)
    t, X, U, Z, K = [t_mesh[0]], [xk], [uk], [np.zeros(model.z.size)], [-1]
    zk, success, message = np.zeros(model.z.size), True, "integrated"
    for k, (t0, t1) in enumerate(zip(t_mesh[:-1], t_mesh[1:])):
        try:
            step = F(x0=xk, z0=zk, p=np.r_[rates[k], t1 - t0, p, road_at[k]])
        except RuntimeError as exc:  # IDAS gave up (e.g. the car spins): a status
            success = False
            message = f"IDAS failed on interval {k} (t = {t0:.4f} s): " \
                + (str(exc).strip().splitlines() or ["error"])[-1][:160]
            break
        xs, zs = np.asarray(step["xf"]), np.asarray(step["zf"])
        t.extend(t0 + s * (t1 - t0))
        X.extend(xs.T)
        U.extend(np.repeat(rates[k][None, :], s.size, axis=0))
        Z.extend(zs.T)
        K.extend(np.full(s.size, k))
        xk, zk = xs[:, -1], zs[:, -1]
    X, U, Z = np.array(X), np.array(U), np.array(Z)
    local = np.r_[0.0, np.tile(s, (len(K) - 1) // max(s.size, 1))]
    p_rows = _sample_parameters(model, p, road_tau, road_at, np.maximum(np.array(K), 0), local)
    if X.shape[0] > 1:  # z at t0 is not integrated: close the loop there (as IDAS does)
        Z[0] = model.solve_algebraic(Z[1], X[0], U[0], p_rows[0])
    out = model.evaluate(X, U, Z, p_rows)
    columns = {**model.x.columns(X), **model.u.columns(U), **model.z.columns(Z),
               **model.y.columns(out["y"])}
    return Simulation(np.array(t), columns, out["h"], out["h_scale"], np.array(K), success,
                      message)


def _sample_parameters(model: VehicleModel, p: np.ndarray, road_tau: tuple, road_at: np.ndarray,
                       k: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(n, n_p): ``p`` at every sample, its road entries interpolated in interval ``k`` at
    local time ``local`` from ``road_at`` (the integrator's own interpolation)."""
    rows = np.tile(np.asarray(p, float), (k.size, 1))
    road = [e for e in model.p if e.road is not None]
    if road and road_tau:
        weights = lagrange(np.asarray(road_tau), local)  # (n, d)
        n_tau = len(road_tau)
        for i, e in enumerate(road):
            values = road_at[k][:, i * n_tau:(i + 1) * n_tau]
            rows[:, model.p.index(e.name)] = np.einsum("nd,nd->n", weights, values)
    return rows


def road_values(tr, P: np.ndarray):
    """(tau, values) of :func:`simulate`'s ``road`` for transcription ``tr`` at ``P`` (None
    for a model that reads no road data)."""
    found = [e for e in tr.model.p if e.road is not None]
    if not found:
        return None
    v, d = tr.values(P), tr.method.degree
    return tr.colloc.tau[1:], np.hstack([np.asarray(v[road_data.block(e)], float).reshape(-1, d)
                                         for e in found])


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
    run = _run(result, problem, substeps)
    if run is None:
        raise ArgumentError("result", result.status, "must hold a solution to re-integrate")
    tr, model, values, sim = run[:4]
    out = np.zeros(tr.intervals)
    checked = sim.interval >= 0
    if not sim.success:
        out[min(int(sim.interval.max()) + 1, tr.intervals - 1)] = np.inf
    for _, excess, scale, _ in _excesses(model, sim, values):
        worst = np.max(excess / np.where(scale > 0, scale, 1.0), axis=1)
        np.maximum.at(out, sim.interval[checked], np.maximum(worst[checked], 0.0))
    return out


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
    if model.tyre.combined_kind == "ellipse" or model.traits.get("speed") != "free":
        return ""
    return ("; with the combined-slip magic formula a tyre at its longitudinal limit sits at "
            "the fold of F_x(kappa), where the algebraic equation has no solution nearby "
            "(docs/hairpin.md §7)")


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
    traj, variable = result.trajectory, tr.ocp.horizon.variable
    if not sim.success:
        return Verification(result.model, "failed", f"re-integration failed: {sim.message}"
                            + _fold_hint(model), grid_points=sim.t.size, **tols)
    # every node is a grid point of its interval (to GRID_TOL): find the nearest by time
    idx = np.clip(np.searchsorted(sim.t, t_nodes), 1, sim.t.size - 1)
    idx = np.where(np.abs(sim.t[idx - 1] - t_nodes) <= np.abs(sim.t[idx] - t_nodes), idx - 1, idx)
    assert np.allclose(sim.t[idx], t_nodes, rtol=0, atol=2 * GRID_TOL * max(1.0, t_mesh[-1]))
    time_gap = math.nan
    if variable == "s":  # road coordinates: positions on the road, heading relative to it
        road = tr.ocp.manoeuvre.road(problem)
        x_sim, y_sim = road.xy(sim["s"][idx], sim["n"][idx])
        x_col, y_col = road.xy(traj["s"], traj["n"])
        position = np.hypot(x_sim - x_col, y_sim - y_col)
        heading = float(np.max(np.abs(sim["xi"][idx] - traj["xi"])))
        chi_error = 0.0  # no course-angle target: the exit state is free
        time_gap = float(np.max(np.abs(sim["t"][idx] - traj["t"])))
    else:
        gap = {name: sim[name][idx] - traj[name] for name in ("x", "y", "psi")}
        position = np.hypot(gap["x"], gap["y"])
        heading = float(np.max(np.abs(gap["psi"])))
        chi_error = float(sim.course_angle[-1] - result.heading_change)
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
    sim = simulate(model, p, t_mesh, {name: mesh[name] for name in model.u.names}, x0,
                   substeps=substeps, extra=s_nodes[k_nodes >= 0], road=road_values(tr, P))
    return tr, model, values, sim, t_mesh, t_nodes


def _locate(t: np.ndarray, t_mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval index k (-1 for the start) and fraction s in (0, 1] of each time in the mesh."""
    k = np.clip(np.searchsorted(t_mesh, t, side="left") - 1, -1, t_mesh.size - 2)
    h = np.diff(t_mesh)
    s = np.where(k >= 0, (t - t_mesh[np.maximum(k, 0)]) / h[np.maximum(k, 0)], 0.0)
    return k, s


def verify_all(results: dict, problem: Problem, **options) -> dict:
    """{model name: Verification} for every Result in ``results`` (options as :func:`verify`)."""
    return {name: verify(r, problem, **options) for name, r in results.items()}
