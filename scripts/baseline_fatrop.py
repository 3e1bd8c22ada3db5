"""Measurement: the tool's NLP in stage order, solved by fatrop and by IPOPT, against the tool.

Run:  OMP_NUM_THREADS=1 python scripts/baseline_fatrop.py [--model bicycle] [-N 40]
                                [--repeats 3] [--set key=value ...] [problem.yaml]

fatrop (in the CasADi wheel) is an interior-point solver that factorises the KKT system of a
stage-wise NLP by a Riccati recursion instead of a general sparse LDL^T (MUMPS). The tool
lays out its own NLP that way (``transcription.stages``: the same interval Function, the same
equations, scales and bounds; per stage k the state is X_k with the horizon and the globals
repeated in every stage, the control is the interval's collocation states, control and
algebraics, the dynamics are the interval's continuity rows) and solves it with fatrop as a
backend (``solver.backend: fatrop``, ``solve.backends.fatrop``), from the same start point
and parameters.

IPOPT (the tool's cold option set) solves the same stage-wise NLP too: it shows what the
per-stage horizon alone changes for MUMPS (no dense column of T in the KKT matrix); it takes
nlpsol's own symbolic derivatives, as fatrop does. Prints, per solver, the build (the tool's
and fatrop's with the transcription's, which they share; the stage-wise IPOPT's is its layout
and nlpsol only), the median solve over the repeats (interleaved), the
iterations, the status and T, and T's relative difference to the tool's (the same optimum is
the condition for keeping a faster solver, issue 10). Figures of this machine, now;
docs/performance.md quotes them. The free-speed problems run too (``--set
transcription.place=false`` is the single solve; the placement re-solves whichever backend).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

os.environ.setdefault("OMP_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import yaml  # noqa: E402

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.models import registry  # noqa: E402
from uturn_ocp.solve import nlp  # noqa: E402
from uturn_ocp.solve.backends.ipopt import ipopt_options  # noqa: E402
from uturn_ocp.transcription.stages import stage_layout  # noqa: E402


def stagewise_ipopt(tr, problem, model: str):
    """IPOPT (the cold option set) on the stage layout of ``tr``, and the layout."""
    layout = stage_layout(tr)
    options = ipopt_options(problem.solver, "cold", registry.info(model).speed)
    return ca.nlpsol("stagewise", "ipopt", layout.nlp, options), layout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem", nargs="?", default=str(uo.default_path()))
    parser.add_argument("--model", default="bicycle")
    parser.add_argument("-N", "--intervals", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a problem value (YAML), e.g. transcription.place=false")
    args = parser.parse_args()
    changes = {k: yaml.safe_load(v) for k, v in (s.split("=", 1) for s in args.set)}
    problem = uo.override(uo.load_problem(args.problem), changes) if changes \
        else uo.load_problem(args.problem)
    on_fatrop = uo.override(problem, {"solver.backend": "fatrop"})
    tr = nlp.transcription(problem, args.model, args.intervals)
    P, w0 = nlp.default_start(problem, tr)
    start = time.perf_counter()
    ipopt, layout = stagewise_ipopt(tr, problem, args.model)
    ipopt_build = time.perf_counter() - start
    runs = {"tool (IPOPT)": [], "fatrop": [], "IPOPT, stage-wise": []}
    for _ in range(args.repeats + 1):  # interleaved; the first round builds
        for name, case in (("tool (IPOPT)", problem), ("fatrop", on_fatrop)):
            runs[name].append(nlp.solve(case, args.model, args.intervals))
        start = time.perf_counter()
        sol = ipopt(x0=layout.stage_point(w0), p=P, lbx=layout.lbx, ubx=layout.ubx,
                    lbg=layout.lbg, ubg=layout.ubg)
        seconds = time.perf_counter() - start
        stats = ipopt.stats()
        lam_x, lam_g = layout.multipliers(sol["lam_x"], sol["lam_g"])
        point = replace(runs["tool (IPOPT)"][-1], w=layout.point(sol["x"]), lam_x=lam_x,
                        lam_g=lam_g, status=stats["return_status"],
                        iterations=stats["iter_count"], solve_time=seconds)
        runs["IPOPT, stage-wise"].append(point)
    first = {"IPOPT, stage-wise": ipopt_build}
    tool = runs["tool (IPOPT)"][-1]
    T_tool = tool.final_time
    print(f"{args.model}, N = {tr.intervals}, median of {args.repeats}")
    for name, results in runs.items():
        last = results[-1]
        built = first.get(name, results[0].build_time)
        T = last.final_time
        print(f"  {name:<18} build {built:6.3f} s  solve "
              f"{statistics.median(r.solve_time for r in results[1:]):6.3f} s  "
              f"{last.iterations:4d} it  {last.status}  T {T:.9f} s  "
              f"dT/T {(T - T_tool) / T_tool:+.1e}")


if __name__ == "__main__":
    main()
