"""Baseline: the U-turn in rockit (DirectCollocation), the same equations on the same mesh.

Run:  OMP_NUM_THREADS=1 python scripts/baseline_rockit.py [--model bicycle] [--json]

Needs rockit (``pip install -e ".[bench]"``, the rockit-meco package). The tool's vehicle
model Function (a_y as a rockit algebraic), direct collocation of the problem's scheme and
degree on the tool's graded mesh (rockit's FunctionGrid), the same bounds and objective, the
tool's variable scales (rockit's ``scale=``) and its start point as functions of time
(rockit fills the collocation points from them, so the start is close to, not exactly, the
tool's). Prints the construction time (model and rockit OCP), the solve call (transcription
and nlpsol set-up at the first solve included), iterations, T and R_eff.

Two rockit 0.6.7 details the script works around: ``set_initial`` with arrays fails for
DirectCollocation, so the start is given as interpolants of time; ``FunctionGrid`` wants the
grid as a column.
"""
from __future__ import annotations

import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import rockit  # noqa: E402

from uturn_ocp.models import TyreModel, registry  # noqa: E402
from uturn_ocp.solve.backends.ipopt import LIGHT_MUMPS  # noqa: E402
from uturn_ocp.transcription.collocation import coefficients  # noqa: E402

from _baselines import main, limits, radius, reference  # noqa: E402


def build(problem, model_name: str, ref):
    model = registry.build(model_name, TyreModel.of(problem.tyre))
    N, d = ref.intervals, ref.degree
    nx = model.x.size
    sT, s = ref.values["scale_T"], ref.start
    ocp = rockit.Ocp(T=rockit.FreeTime(s["T"]))
    xs = [ocp.state(scale=float(ref.s_x[i])) for i in range(nx)]
    us = [ocp.control(scale=float(ref.s_u[i])) for i in range(model.u.size)]
    zs = [ocp.algebraic(scale=float(ref.s_z[i])) for i in range(model.z.size)]
    x, u, z = ca.vertcat(*xs), ca.vertcat(*us), ca.vertcat(*zs)
    out = model.f(x=x, u=u, z=z, p=ref.p)
    for i in range(nx):
        ocp.set_der(xs[i], out["xdot"][i], scale=float(ref.s_x[i]) / s["T"])
    ocp.add_alg(out["alg"] / ref.s_z)
    lo_h, hi_h = model.h_bounds
    for i in range(lo_h.size):
        if np.isfinite(hi_h[i]):
            ocp.subject_to(lo_h[i] <= (out["h"][i] <= hi_h[i]), grid="integrator_roots")
        else:
            ocp.subject_to(out["h"][i] >= lo_h[i], grid="integrator_roots")
    x_lo, x_hi = limits(ref, model.x)
    for i in np.flatnonzero(np.isfinite(x_hi)):
        ocp.subject_to(x_lo[i] <= (x[i] <= x_hi[i]), grid="integrator_roots")
        ocp.subject_to(x_lo[i] <= (x[i] <= x_hi[i]))
    u_lo, u_hi = limits(ref, model.u)
    for i in np.flatnonzero(np.isfinite(u_hi)):
        ocp.subject_to(u_lo[i] <= (u[i] <= u_hi[i]))
    ocp.subject_to(ref.ocp.horizon.lower * sT <= (ocp.T <= ref.ocp.horizon.upper * sT))
    for name in ref.ocp.initial:
        ocp.subject_to(ocp.at_t0(x[model.x.index(name)]) == 0)
    for name in ref.ocp.final:
        ocp.subject_to(ocp.at_tf(x[model.x.index(name)]) == 0)
    psi, beta = model.x.index("psi"), model.x.index("beta")
    ocp.subject_to(ocp.at_tf(x[psi] + x[beta] - ref.values["heading_change"]) / math.pi == 0)
    effort = ocp.integral(ca.sumsqr(u / ref.s_u), grid="control") / ocp.T
    ocp.add_objective(ocp.T / sT + ref.ocp.control_weight * effort)
    # the tool's start point as functions of time (linear through all of its nodes)
    t_mesh = s["T"] * np.r_[0.0, np.cumsum(ref.fractions)]
    tau = coefficients(d, ref.scheme).tau[1:]
    t_c = (t_mesh[:-1, None] + s["T"] * ref.fractions[:, None] * tau[None, :]).ravel()
    t_all = np.r_[t_mesh, t_c]
    order = np.argsort(t_all, kind="stable")
    t_all, keep = np.unique(t_all[order], return_index=True)
    X_all = np.r_[s["X"], s["Xc"].reshape(-1, nx)][order][keep]
    for i in range(nx):
        ocp.set_initial(xs[i], ca.interpolant(f"x{i}", "linear", [t_all], X_all[:, i])(ocp.t))
    t_mid = (t_mesh[:-1] + t_mesh[1:]) / 2
    for i in range(model.u.size):
        ocp.set_initial(us[i], ca.interpolant(f"u{i}", "linear", [t_mid], s["U"][:, i])(ocp.t))
    Zc = s["Z"].reshape(-1, model.z.size)
    for i in range(model.z.size):
        ocp.set_initial(zs[i], ca.interpolant(f"z{i}", "linear", [t_c], Zc[:, i])(ocp.t))
    normalized = [float(v) for v in np.r_[0.0, np.cumsum(ref.fractions)]]
    grid = rockit.sampling_method.FunctionGrid(lambda n: [ca.DM(normalized)])
    ocp.method(rockit.DirectCollocation(N=N, M=1, degree=d, scheme=ref.scheme, grid=grid))
    st = problem.solver
    ocp.solver("ipopt", {"expand": True, "print_time": False,
                         "ipopt": {"max_iter": st.max_iter, "tol": st.tol, "print_level": 0,
                                   "sb": "yes", **LIGHT_MUMPS}})
    return ocp, x[model.x.index("y")]


def run(problem, model_name: str) -> dict:
    ref = reference(problem, model_name)  # the start and scales, before the clock
    began = time.perf_counter()
    ocp, y = build(problem, model_name, ref)
    built = time.perf_counter()
    sol = ocp.solve_limited()
    done = time.perf_counter()
    stats = ocp._method.opti.stats()
    _, y_nodes = sol.sample(y, grid="integrator")
    _, y_roots = sol.sample(y, grid="integrator_roots")
    return {"case": "rockit", "model": model_name, "build": built - began,
            "solve": done - built, "total": done - began, "iterations": stats["iter_count"],
            "success": bool(stats["success"]), "T": float(sol.value(ocp.T)),
            "R_eff": radius(np.r_[np.ravel(y_nodes), np.ravel(y_roots)])}


if __name__ == "__main__":
    main(run, __doc__.splitlines()[0])
