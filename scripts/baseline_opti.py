"""Baseline: the U-turn as a plain CasADi Opti script, the same equations on the same mesh.

Run:  OMP_NUM_THREADS=1 python scripts/baseline_opti.py [--model bicycle] [--json]

The tool's vehicle model Function (the same equations), direct collocation of the problem's
scheme and degree on the tool's graded mesh, the same bounds and objective (T / scale_T plus
the steer-rate regulariser), the tool's variable scales through Opti's ``set_linear_scale``
and its constraint scaling, and the tool's start point. Written the way a user writes an Opti
script: a loop over intervals and collocation points. Prints the construction time (model and
Opti), the solve call (nlpsol set-up at the first solve included), iterations, T and R_eff.
"""
from __future__ import annotations

import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from uturn_ocp.models import TyreModel, registry  # noqa: E402
from uturn_ocp.solve.backends.ipopt import LIGHT_MUMPS  # noqa: E402
from uturn_ocp.transcription.collocation import coefficients  # noqa: E402

from _baselines import main, limits, radius, reference  # noqa: E402


def build(problem, model_name: str, ref):
    model = registry.build(model_name, TyreModel.of(problem.tyre))  # timed: model included
    N, d = ref.intervals, ref.degree
    nx, nu, nz = model.x.size, model.u.size, model.z.size
    c = coefficients(d, ref.scheme)
    sx, su, sz, sT = ref.s_x, ref.s_u, ref.s_z, ref.values["scale_T"]
    lo_h, hi_h = model.h_bounds
    opti = ca.Opti()
    T = opti.variable()
    X = opti.variable(nx, N + 1)
    Xc = [opti.variable(nx, d) for _ in range(N)]
    U = opti.variable(nu, N)
    Z = [opti.variable(nz, d) for _ in range(N)]
    opti.set_linear_scale(T, sT)
    opti.set_linear_scale(X, ca.repmat(sx, 1, N + 1))
    opti.set_linear_scale(U, ca.repmat(su, 1, N))
    for k in range(N):
        opti.set_linear_scale(Xc[k], ca.repmat(sx, 1, d))
        opti.set_linear_scale(Z[k], ca.repmat(sz, 1, d))
    opti.subject_to(opti.bounded(ref.ocp.horizon.lower * sT, T, ref.ocp.horizon.upper * sT))
    x_lo, x_hi = limits(ref, model.x)
    u_lo, u_hi = limits(ref, model.u)
    for i in np.flatnonzero(np.isfinite(x_hi)):
        opti.subject_to(opti.bounded(x_lo[i], X[i, :], x_hi[i]))
        for k in range(N):
            opti.subject_to(opti.bounded(x_lo[i], Xc[k][i, :], x_hi[i]))
    for i in np.flatnonzero(np.isfinite(u_hi)):
        opti.subject_to(opti.bounded(u_lo[i], U[i, :], u_hi[i]))
    for name in ref.ocp.initial:
        opti.subject_to(X[model.x.index(name), 0] == 0)
    for name in ref.ocp.final:
        opti.subject_to(X[model.x.index(name), N] == 0)
    for k in range(N):
        h = T * ref.fractions[k]
        pts = [X[:, k]] + [Xc[k][:, j] for j in range(d)]
        for j in range(1, d + 1):
            out = model.f(x=pts[j], u=U[:, k], z=Z[k][:, j - 1], p=ref.p)
            slope = sum(c.C[r, j] * pts[r] for r in range(d + 1))
            opti.subject_to((slope - h * out["xdot"]) / sx == 0)
            opti.subject_to(out["alg"] / sz == 0)
            opti.subject_to(opti.bounded(lo_h, out["h"], hi_h))
        end = sum(c.D[r] * pts[r] for r in range(d + 1))
        opti.subject_to((X[:, k + 1] - end) / sx == 0)
    psi, beta = model.x.index("psi"), model.x.index("beta")
    opti.subject_to((X[psi, N] + X[beta, N] - ref.values["heading_change"]) / math.pi == 0)
    effort = sum(ref.fractions[k] * ca.sumsqr(U[:, k] / su) for k in range(N))
    opti.minimize(T / sT + ref.ocp.control_weight * effort)
    s = ref.start
    opti.set_initial(T, s["T"])
    opti.set_initial(X, s["X"].T)
    opti.set_initial(U, s["U"].T)
    for k in range(N):
        opti.set_initial(Xc[k], s["Xc"][k].T)
        opti.set_initial(Z[k], s["Z"][k].T)
    st = problem.solver
    opti.solver("ipopt", {"expand": True, "print_time": False},
                {"max_iter": st.max_iter, "tol": st.tol, "print_level": 0, "sb": "yes",
                 **LIGHT_MUMPS})
    y = model.x.index("y")
    return opti, T, ca.horzcat(X[y, :], *[x[y, :] for x in Xc])


def run(problem, model_name: str) -> dict:
    ref = reference(problem, model_name)  # the start and scales, before the clock
    began = time.perf_counter()
    opti, T, y = build(problem, model_name, ref)
    built = time.perf_counter()
    sol = opti.solve_limited()
    done = time.perf_counter()
    stats = opti.stats()
    return {"case": "opti", "model": model_name, "build": built - began,
            "solve": done - built, "total": done - began, "iterations": stats["iter_count"],
            "success": bool(stats["success"]), "T": float(sol.value(T)),
            "R_eff": radius(sol.value(y))}


if __name__ == "__main__":
    main(run, __doc__.splitlines()[0])
