"""The one integrator: the model DAE (semi-explicit index 1: the states plus the algebraic
loop, ``docs/model.md`` §7) integrated with SUNDIALS IDAS through CasADi, at tight
tolerances, under controls held constant on each interval of a mesh (:func:`simulate`).

It takes any piecewise-constant control, so the same code serves the verification of a
solved turn (``verify``: the optimal control as the transcription defines it, on the road data
of the transcription, :func:`road_values`) and an open-loop forward simulation under a fixed
steering input (``analysis.paper``, ``scripts/reproduce_paper.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..config.errors import ArgumentError
from ..models.base import VehicleModel
from ..transcription import road_data

ABSTOL = 1e-10
"""IDAS absolute tolerance [SI units of each state]."""
RELTOL = 1e-10
"""IDAS relative tolerance [-]."""
MAX_STEPS = 200_000
"""IDAS step limit per interval."""
SUBSTEPS = 8
"""Default output points per mesh interval, its end included: the fine grid on which
``verify`` checks the limits."""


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
    fast, slow = lagged(model)
    x, t = ca.SX.sym("x", model.x.size), ca.SX.sym("t")
    z_fast, z_slow = ca.SX.sym("zf", len(fast)), ca.SX.sym("z", len(slow))
    parts = {**{i: z_fast[j] for j, i in enumerate(fast)},
             **{i: z_slow[j] for j, i in enumerate(slow)}}
    z = ca.vertcat(*[parts[i] for i in range(model.z.size)])
    nu, road = model.u.size, [e for e in model.p if e.road is not None]
    q = ca.SX.sym("q", nu + 1 + model.p.size + len(road) * len(road_tau))
    p = q[nu + 1:nu + 1 + model.p.size]
    if road:
        weights, r = road_data.basis_at(np.asarray(road_tau), t), q[nu + 1 + model.p.size:]
        n_tau = len(road_tau)
        value = {e.name: sum(weights[j] * r[i * n_tau + j] for j in range(n_tau))
                 for i, e in enumerate(road)}
        p = ca.vertcat(*[value[e.name] if e.road is not None else p[model.p.slice(e.name)]
                         for e in model.p])
    out = model.f(x=x, u=q[:nu], z=z, p=p)
    alg = out["alg"]
    ode = ca.vertcat(out["xdot"], *[alg[i] / SLIP_RATIO_LAG for i in fast])
    dae = {"x": ca.vertcat(x, z_fast), "z": z_slow, "t": t, "p": q, "ode": q[nu] * ode,
           "alg": ca.vertcat(*[alg[i] for i in slow])}
    return ca.integrator("reintegrate", "idas", dae, 0.0, list(grid),
                         {"abstol": ABSTOL, "reltol": RELTOL, "max_num_steps": MAX_STEPS})


SLIP_RATIO_LAG = 1e-4
"""The slip ratios' time constant in the re-integration [s] (times lambda m g / 4 over
kappa_peak and the tyre's slope dF_x/dkappa: some 14 microseconds at zero slip, 1.4 ms at the
stable-side margin): a model whose slip ratios are algebraics (``traits["slip_ratios"]``) is
re-integrated with each slip ratio as a state that follows its force balance,
d(kappa)/dt = (F_x,asked - F_x(kappa)) kappa_peak / (lambda m g / 4) / SLIP_RATIO_LAG, a
singular perturbation of the algebraic (the wheel's spin with a small inertia). Where the
drive or brakes ask a tyre for more than its peak, its wheel then spins up or locks, and
the re-integration goes on and shows it, where IDAS on the algebraic would stop at the fold
of F_x(kappa)."""


def lagged(model: VehicleModel) -> tuple[list[int], list[int]]:
    """(the indices in z of the algebraics re-integrated as lagged states, the others)."""
    names = model.traits.get("slip_ratios", ())
    fast = [model.z.index(name) for name in names]
    return fast, [i for i in range(model.z.size) if i not in fast]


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
    fast, slow = lagged(model)
    nx = model.x.size
    zk = np.zeros(model.z.size)
    if fast:  # the lagged algebraics start closed, as IDAS closes the others
        p0 = _sample_parameters(model, p, road_tau, road_at, np.zeros(1, int), np.zeros(1))[0]
        zk = model.solve_algebraic(zk, xk, uk, p0)
    t, X, U, Z, K = [t_mesh[0]], [xk], [uk], [np.zeros(model.z.size)], [-1]
    success, message = True, "integrated"
    for k, (t0, t1) in enumerate(zip(t_mesh[:-1], t_mesh[1:])):
        try:
            step = F(x0=np.r_[xk, zk[fast]], z0=zk[slow],
                     p=np.r_[rates[k], t1 - t0, p, road_at[k]])
        except RuntimeError as exc:  # IDAS gave up (e.g. the car spins): a status
            success = False
            message = f"IDAS failed on interval {k} (t = {t0:.4f} s): " \
                + (str(exc).strip().splitlines() or ["error"])[-1][:160]
            break
        xa, zs = np.asarray(step["xf"]), np.asarray(step["zf"])
        xs = xa[:nx]
        if fast:
            full = np.zeros((model.z.size, xa.shape[1]))
            full[fast], full[slow] = xa[nx:], zs
            zs = full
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
    n_tau = len(road_tau)
    for i, e in enumerate(road if road_tau else ()):
        rows[:, model.p.index(e.name)] = road_data.interpolated(
            road_tau, road_at[:, i * n_tau:(i + 1) * n_tau], k, local)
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
