"""Measurement: the tool's U-turn NLP in stage order, solved by fatrop and by IPOPT, against the tool.

Run:  OMP_NUM_THREADS=1 python scripts/baseline_fatrop.py [--model bicycle] [-N 40]
                                                          [--repeats 3] [problem.yaml]

fatrop (in the CasADi wheel) is an interior-point solver that factorises the KKT system of a
stage-wise NLP by a Riccati recursion instead of a general sparse LDL^T (MUMPS). This script
lays out the tool's own NLP that way: the same interval Function (the same equations,
scales and bounds), the same start point and parameters; per stage k the state is (X_k, T_k),
the horizon repeated in every stage (T_{k+1} = T_k, since a global variable would couple all
stages), the control is the interval's collocation states, control and algebraics, and the
stage's constraints are its collocation, algebraic and path rows and its node rows. The
dynamics are the interval's continuity rows, whose coefficient of X_{k+1} is the identity.

IPOPT (the tool's cold option set) solves the same stage-wise NLP too: it shows what the
per-stage horizon alone changes for MUMPS (no dense column of T in the KKT matrix). Both take
nlpsol's own symbolic derivatives. Prints, per solver, the build, the median solve over the
repeats (interleaved), the iterations, the status and T, and T's relative difference to the
tool's (the same optimum is the condition for
keeping a faster solver, issue 10). Figures of this machine, now; docs/performance.md quotes
them.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import dataclass

os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.solve import nlp  # noqa: E402


@dataclass
class Stagewise:
    """The tool's NLP ``tr`` in stage order: the NLP, its bounds, the default start and
    parameters, fatrop's structure options, and ``where``: the index in the tool's w of each
    stage-wise variable (every copy of T at T's)."""
    nlp: dict
    bounds: dict
    x0: np.ndarray
    P: np.ndarray
    structure: dict
    where: np.ndarray

    def tool_point(self, v) -> np.ndarray:
        """The tool's w of a stage-wise solution ``v`` (T from the first stage)."""
        _, first = np.unique(self.where, return_index=True)  # w's indices, sorted
        return np.asarray(v, float).ravel()[first]


def stagewise(tr, problem) -> Stagewise:
    """The stage-wise layout of ``tr`` (see the module docstring), from ``problem``'s
    default start."""
    ocp, m = tr.ocp, tr.model
    if not ocp.horizon.free or ocp.globals.size:
        raise SystemExit("the stage-wise layout here is the U-turn's time objective only")
    N, d = tr.intervals, tr.method.degree
    nx, nu, nz = m.x.size, m.u.size, m.z.size
    P, w0 = nlp.default_start(problem, tr)
    Psym, q = tr.P.symbols("P")
    data = tr.interval_data(Psym)  # per interval: its mesh fraction (and road data)
    s_x = ca.vertcat(*[q[n] for n in ocp.scaled_by(m.x)])
    nk = tr.interval.size1_out(0)
    lo_k, hi_k = tr.lbg[:nk], tr.ubg[:nk]
    idx = tr.index
    w, lbw, ubw, x0, g, lbg, ubg, ng, at = [], [], [], [], [], [], [], [], []

    def variable(name, n, where):
        v = ca.SX.sym(name, n)
        w.append(v)
        at.append(np.atleast_1d(where))
        lbw.append(tr.lbw[where])
        ubw.append(tr.ubw[where])
        x0.append(w0[where])
        return v

    def rows(expr, lo, hi):
        g.append(expr)
        lbg.append(np.broadcast_to(lo, expr.numel()))
        ubg.append(np.broadcast_to(hi, expr.numel()))
        return expr.numel()

    def constraints(cs):
        return sum(rows(e, lo, hi) for e, lo, hi in cs)

    X, T, stage = [], [], []
    for k in range(N + 1):
        X.append(variable(f"X{k}", nx, idx["X"][k]))
        T.append(variable(f"T{k}", 1, idx["T"]))
        if k < N:
            stage.append((variable(f"Xc{k}", d * nx, idx["Xc"][k].ravel()),
                          variable(f"U{k}", nu, idx["U"][k]),
                          variable(f"Z{k}", d * nz, idx["Z"][k].ravel())))
    effort = 0
    for k in range(N):
        Xc, U, Z = stage[k]
        g_k, e_k = tr.interval(X[k], X[k + 1], Xc, U, Z, T[k], ca.SX(0, 1), data[:, k], Psym)
        effort += e_k
        rows(g_k[nk - nx:], lo_k[nk - nx:], hi_k[nk - nx:])  # dynamics: continuity
        rows(T[k + 1] - T[k], 0, 0)                              # and the repeated horizon
        n = rows(g_k[:nk - nx], lo_k[:nk - nx], hi_k[:nk - nx])
        x = m.x.split(X[k] * s_x)
        n += constraints(ocp.nodes(x, {}, q))
        if k == 0:
            n += constraints(ocp.initial_constraints(x, {}, q))
        ng.append(n)
    x = m.x.split(X[N] * s_x)
    ng.append(constraints(ocp.terminal(x, {}, q)) + constraints(ocp.nodes(x, {}, q)))
    objective = ocp.objective(T[N], {}) + ocp.control_weight * effort
    lbg, ubg = np.concatenate(lbg).astype(float), np.concatenate(ubg).astype(float)
    problem_nlp = {"x": ca.vertcat(*w), "p": Psym, "f": objective, "g": ca.vertcat(*g)}
    structure = {"structure_detection": "manual", "N": N, "nx": [nx + 1] * (N + 1),
                 "nu": [d * nx + nu + d * nz] * N + [0], "ng": ng,
                 "equality": list(map(bool, lbg == ubg))}
    bounds = dict(lbx=np.concatenate(lbw), ubx=np.concatenate(ubw), lbg=lbg, ubg=ubg)
    return Stagewise(problem_nlp, bounds, np.concatenate(x0), P, structure,
                     np.concatenate(at).astype(int))


def fatrop_solver(layout: Stagewise, problem) -> ca.Function:
    """fatrop on ``layout``, the problem's tolerance and iteration limit."""
    return ca.nlpsol("stagewise", "fatrop", layout.nlp, {
        **layout.structure, "expand": True, "print_time": False,
        "fatrop": {"print_level": 0, "tol": problem.solver.tol,
                   "max_iter": problem.solver.max_iter}})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem", nargs="?", default=str(uo.default_path()))
    parser.add_argument("--model", default="bicycle")
    parser.add_argument("-N", "--intervals", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    problem = uo.load_problem(args.problem)
    tr = nlp.transcription(problem, args.model, args.intervals)
    layout = stagewise(tr, problem)
    start = time.perf_counter()
    solvers = {"fatrop": (fatrop_solver(layout, problem), time.perf_counter() - start)}
    start = time.perf_counter()
    ipopt = ca.nlpsol("stagewise", "ipopt", layout.nlp, nlp.ipopt_options(problem.solver))
    solvers["IPOPT, stage-wise"] = (ipopt, time.perf_counter() - start)
    tool = [nlp.solve(problem, args.model, args.intervals)]
    times, last = {name: [] for name in solvers}, {}
    for _ in range(args.repeats):  # interleaved with the tool's solve
        for name, (solver, _) in solvers.items():
            start = time.perf_counter()
            sol = solver(x0=layout.x0, p=layout.P, **layout.bounds)
            times[name].append(time.perf_counter() - start)
            last[name] = sol, solver.stats()
        tool.append(nlp.solve(problem, args.model, args.intervals))
    T_tool = tool[-1].final_time
    print(f"{args.model}, N = {tr.intervals}, median of {args.repeats}")
    print(f"  {'tool (IPOPT)':<18} build {tool[0].build_time:6.3f} s  solve "
          f"{statistics.median(r.solve_time for r in tool[1:]):6.3f} s  "
          f"{tool[-1].iterations:4d} it  {tool[-1].status}  T {T_tool:.9f} s")
    for name, (solver, built) in solvers.items():
        sol, stats = last[name]
        T = tr.horizon(layout.P, layout.tool_point(sol["x"]))
        print(f"  {name:<18} build {built:6.3f} s  solve {statistics.median(times[name]):6.3f} s"
              f"  {stats.get('iter_count'):4d} it  {stats.get('return_status')}  "
              f"T {T:.9f} s  dT/T {(T - T_tool) / T_tool:+.1e}")


if __name__ == "__main__":
    main()
