"""Independent re-integration of a solved U-turn, and its limits checked between the nodes.

The collocated trajectory satisfies the *discretised* DAE at the collocation points. To check
it against the true dynamics, :func:`verify` integrates the model DAE (semi-explicit index 1:
the six states plus the algebraic a_y loop, ``docs/model.md`` §7) with SUNDIALS IDAS through
CasADi, at tight tolerances, **from the initial state only**, under the optimal control as the
transcription defines it: the steer rate held constant on each collocation interval. The
interval boundaries are always ``Result.mesh["t"]`` (the mesh need not be uniform).

The re-integrated trajectory is compared with the collocated one at every sample node of
``Result.trajectory``, and the path limits (slip, wheel load, steer, steer rate) are evaluated
on the re-integrated trajectory on a fine grid inside every interval.

:func:`simulate` is the one integrator: it takes any piecewise-constant steer rate, so the
same code serves the verification and an open-loop forward simulation under a fixed steering
input (``scripts/reproduce_paper.py``).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from . import vehicles
from .problem import G, Problem
from .result import Result
from .transcription import OCP_PARAMS
from .tyres import TyreModel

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
CONSTRAINT_TOL = 1e-3
"""Default allowed violation of a path limit between the nodes, relative to the limit (slip,
steer, steer rate) or to m g (wheel load) [-]."""
SUBSTEPS = 8
"""Default fine-grid points per collocation interval at which the limits are checked."""


# --- the integrator ----------------------------------------------------------------------

@dataclass(frozen=True)
class Simulation:
    """An open-loop simulation on a fine grid (SI units).

    ``t`` (n,) [s]; ``x`` (n, 6) states in ``vehicles.STATES`` order; ``delta_rate`` (n,)
    [rad/s] the steer rate held on the interval that ends at (or contains) the sample;
    ``ay`` (n,) [m/s^2]; ``alpha`` (n, 2) axle slips (front, rear) [rad]; ``Fz`` (n, 4) wheel
    loads in ``vehicles.WHEELS`` order [N]; ``interval`` (n,) the mesh interval of each sample
    (-1 for t = 0). ``success`` is False when IDAS failed; the arrays then stop at the last
    interval it completed and ``message`` says why.
    """

    t: np.ndarray
    x: np.ndarray
    delta_rate: np.ndarray
    ay: np.ndarray
    alpha: np.ndarray
    Fz: np.ndarray
    interval: np.ndarray
    success: bool
    message: str

    @property
    def course_angle(self) -> np.ndarray:
        """chi = psi + beta [rad]."""
        return self.x[:, 2] + self.x[:, 3]


@lru_cache(maxsize=64)
def _interval_integrator(model: vehicles.VehicleModel, grid: tuple) -> ca.Function:
    """IDAS over one interval in normalised time s in [0, 1], output at ``grid`` (s values).

    Parameters are [u, h, p]: the steer rate held on the interval [rad/s], the interval
    length [s] and the model parameters, so one integrator serves any (non-uniform) mesh.
    """
    x, z = ca.SX.sym("x", len(vehicles.STATES)), ca.SX.sym("z", len(vehicles.ALGEBRAICS))
    q = ca.SX.sym("q", 2 + model.f.size1_in(3))
    out = model.f(x=x, u=q[0], z=z, p=q[2:])
    dae = {"x": x, "z": z, "p": q, "ode": q[1] * out["xdot"], "alg": out["alg"]}
    return ca.integrator("reintegrate", "idas", dae, 0.0, list(grid),
                         {"abstol": ABSTOL, "reltol": RELTOL, "max_num_steps": MAX_STEPS})


def _grid(substeps: int, extra=()) -> tuple:
    """Sorted normalised output times in (0, 1]: a uniform fine grid and ``extra`` points."""
    s = np.r_[np.linspace(0.0, 1.0, substeps + 1)[1:], np.asarray(extra, float)]
    s = np.unique(np.round(s[(s > 0) & (s <= 1)], 12))
    return tuple(float(v) for v in s)


def simulate(model: vehicles.VehicleModel, p: np.ndarray, t_mesh, delta_rate, x0=None,
             substeps: int = SUBSTEPS, extra=()) -> Simulation:
    """Integrate the model DAE under a steer rate held constant on each mesh interval.

    Parameters
    ----------
    model : VehicleModel
        ``vehicles.build(name, tyre)``.
    p : array (n_p,)
        Model parameter vector (``model.param_values(problem)``).
    t_mesh : array (N + 1,)
        Interval boundaries [s], increasing, t_mesh[0] the start; need not be uniform.
    delta_rate : array (N,)
        Steer rate held on each interval [rad/s].
    x0 : array (6,), optional
        Initial state (default: straight running at the origin, all zeros).
    substeps : int
        Uniform output points per interval (the interval end included).
    extra : sequence of float
        Further output points, as fractions of an interval in (0, 1] (e.g. collocation points).

    Returns
    -------
    Simulation
        Samples at t_mesh[0] and at the output points of every interval. An IDAS failure is
        reported in ``success``/``message``, never raised.
    """
    t_mesh, rates = np.asarray(t_mesh, float), np.asarray(delta_rate, float)
    if t_mesh.ndim != 1 or rates.shape != (t_mesh.size - 1,) or np.any(np.diff(t_mesh) <= 0):
        raise ValueError("t_mesh must be increasing (N + 1,) and delta_rate (N,), got "
                         f"{t_mesh.shape} and {rates.shape}")
    grid = _grid(substeps, extra)
    F = _interval_integrator(model, grid)
    s = np.asarray(grid)
    p = np.asarray(p, float)
    xk = np.zeros(len(vehicles.STATES)) if x0 is None else np.asarray(x0, float)
    t, X, U, Z, K = [t_mesh[0]], [xk], [rates[0] if rates.size else 0.0], [0.0], [-1]
    zk, success, message = 0.0, True, "integrated"
    for k, (t0, t1) in enumerate(zip(t_mesh[:-1], t_mesh[1:])):
        try:
            step = F(x0=xk, z0=zk, p=np.r_[rates[k], t1 - t0, p])
        except RuntimeError as exc:  # IDAS gave up (e.g. the car spins): a status
            success = False
            message = f"IDAS failed on interval {k} (t = {t0:.4f} s): " \
                + (str(exc).strip().splitlines() or ["error"])[-1][:160]
            break
        xs, zs = np.asarray(step["xf"]), np.asarray(step["zf"]).ravel()
        t.extend(t0 + s * (t1 - t0))
        X.extend(xs.T)
        U.extend(np.full(s.size, rates[k]))
        Z.extend(zs)
        K.extend(np.full(s.size, k))
        xk, zk = xs[:, -1], float(zs[-1])
    X, Z = np.array(X), np.array(Z)
    if X.shape[0] > 1:  # a_y at t0 is not integrated: close the loop there (as IDAS does)
        Z[0] = float(vehicles.ay_solver(model)(Z[1], np.r_[X[0], U[0], p]))
    n = X.shape[0]
    out = model.f.map(n)(X.T, np.asarray(U)[None, :], Z[None, :], np.tile(p[:, None], (1, n)))
    o = dict(zip(model.f.name_out(), (np.asarray(v) for v in out)))
    return Simulation(np.array(t), X, np.array(U), o["ay"].ravel(), o["alpha"].T, o["Fz"].T,
                      np.array(K), success, message)


# --- the verification --------------------------------------------------------------------

@dataclass(frozen=True)
class Verification:
    """Evidence that a solved U-turn follows the true dynamics and keeps its limits.

    Deviations compare the re-integrated with the collocated trajectory at every sample node.
    Violations are the worst excess over a limit on the fine grid (0.0: none): slip
    max|alpha| - alpha_lim [rad], wheel load max(-F_z) [N], steer max|delta| - delta_max [rad],
    steer rate max|delta_rate| - delta_rate_max [rad/s]. Non-finite values mean "not measured".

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
    slip_violation: float = math.nan                 # [rad]
    wheel_load_violation: float = math.nan           # [N]
    steer_violation: float = math.nan                # [rad]
    steer_rate_violation: float = math.nan           # [rad/s]
    position_tol: float = POSITION_TOL               # [m]
    heading_tol: float = HEADING_TOL                 # [rad]
    constraint_tol: float = CONSTRAINT_TOL           # relative [-]
    grid_points: int = 0                             # fine-grid samples checked
    integrator: str = f"idas abstol={ABSTOL:g} reltol={RELTOL:g}"

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def as_dict(self) -> dict:
        """JSON-ready (non-finite floats become None; ``passed`` added)."""
        out = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
               for k, v in asdict(self).items()}
        out["passed"] = self.passed
        return out


def verify(result: Result, problem: Problem, position_tol: float = POSITION_TOL,
           heading_tol: float = HEADING_TOL, constraint_tol: float = CONSTRAINT_TOL,
           substeps: int = SUBSTEPS) -> Verification:
    """Re-integrate ``result`` from its initial state and check it (see the module docstring).

    Parameters
    ----------
    result : Result
        A solve of ``problem`` (any N, uniform or not).
    problem : Problem
        The problem it solved (gives the tyre structure of the model).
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
    if position_tol <= 0 or heading_tol <= 0 or constraint_tol < 0 or substeps < 1:
        raise ValueError("tolerances must be > 0 (constraint_tol >= 0) and substeps >= 1")
    tols = dict(position_tol=position_tol, heading_tol=heading_tol,
                constraint_tol=constraint_tol)
    traj, mesh = result.trajectory, result.mesh
    if not traj or not mesh or "P" not in result.warm:
        return Verification(result.model, "not_verified",
                            f"no solution to re-integrate (solver status {result.status})",
                            **tols)
    model = vehicles.build(result.model, TyreModel.of(problem.tyre))
    n_p = model.f.size1_in(3)
    P = np.asarray(result.warm["P"], float)
    p = P[:n_p]
    t_mesh, rates = np.asarray(mesh["t"], float), np.asarray(mesh["delta_rate"], float)
    t_nodes = np.asarray(traj["t"], float)
    k_nodes, s_nodes = _locate(t_nodes, t_mesh)
    sim = simulate(model, p, t_mesh, rates, substeps=substeps, extra=s_nodes[k_nodes >= 0])
    if not sim.success:
        return Verification(result.model, "failed", f"re-integration failed: {sim.message}",
                            grid_points=sim.t.size, **tols)
    # every node is a grid point of its interval: find it by time
    idx = np.searchsorted(sim.t, t_nodes - 1e-12 * max(1.0, t_mesh[-1]))
    idx = np.minimum(idx, sim.t.size - 1)
    assert np.allclose(sim.t[idx], t_nodes, rtol=0, atol=1e-9 * max(1.0, t_mesh[-1]))
    collocated = np.column_stack([traj[name] for name in vehicles.STATES])
    gap = sim.x[idx] - collocated
    position = np.hypot(gap[:, 0], gap[:, 1])
    worst = int(np.argmax(position))
    heading = float(np.max(np.abs(gap[:, 2])))
    chi_error = float(sim.course_angle[-1] - result.heading_change)

    q = dict(zip(model.param_names, p))
    slip_lim = float(model.tyre.slip_limit(q))
    delta_max = float(P[n_p + OCP_PARAMS.index("delta_max")])
    rate_max = float(P[n_p + OCP_PARAMS.index("delta_rate_max")])
    mg = float(q["m"]) * G
    violations = {
        "slip_violation": (float(np.max(np.abs(sim.alpha))) - slip_lim, slip_lim),
        "wheel_load_violation": (float(np.max(-sim.Fz)), mg),
        "steer_violation": (float(np.max(np.abs(sim.x[:, 5]))) - delta_max, delta_max),
        "steer_rate_violation": (float(np.max(np.abs(rates))) - rate_max, rate_max),
    }
    values = {k: max(v, 0.0) for k, (v, _) in violations.items()}
    failures = []
    if position[worst] > position_tol:
        failures.append(f"position deviation {position[worst] * 100:.3g} cm at "
                        f"t = {t_nodes[worst]:.3f} s > {position_tol * 100:.3g} cm")
    if heading > heading_tol:
        failures.append(f"heading deviation {heading:.3g} rad > {heading_tol:.3g} rad")
    if abs(chi_error) > heading_tol:
        failures.append(f"final course-angle error {chi_error:.3g} rad > {heading_tol:.3g} rad")
    for name, (excess, scale) in violations.items():
        if excess > constraint_tol * scale:
            failures.append(f"{name.replace('_', ' ')} {excess:.3g} > {constraint_tol:g} x limit")
    status = "failed" if failures else "passed"
    reason = "; ".join(failures) if failures else (
        f"re-integration within {position_tol * 100:.3g} cm and {heading_tol:.3g} rad; "
        "limits kept between the nodes")
    return Verification(result.model, status, reason, float(position[worst]),
                        float(t_nodes[worst]), heading, chi_error, **values, **tols,
                        grid_points=int(sim.t.size))


def _locate(t: np.ndarray, t_mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval index k (-1 for the start) and fraction s in (0, 1] of each time in the mesh."""
    k = np.clip(np.searchsorted(t_mesh, t, side="left") - 1, -1, t_mesh.size - 2)
    h = np.diff(t_mesh)
    s = np.where(k >= 0, (t - t_mesh[np.maximum(k, 0)]) / h[np.maximum(k, 0)], 0.0)
    return k, s


def verify_all(results: dict, problem: Problem, **options) -> dict:
    """{model name: Verification} for every Result in ``results`` (options as :func:`verify`)."""
    return {name: verify(r, problem, **options) for name, r in results.items()}
