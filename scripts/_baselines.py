"""What the baseline scripts share with the tool: the problem's numbers, not its NLP.

``reference(problem, model)`` gives the model Function (the same equations), the tool's
variable scales, mesh fractions and start point in physical units, so that a baseline
transcribes the same problem on the same mesh from the same start; ``radius`` measures a
solution the way the tool does (half the lateral extent of every node). ``symbolic`` and
``solve_symbolic`` are the tool's own NLP on nlpsol's symbolic derivatives, the benchmarks'
baseline for the derivatives assembled per interval.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

import uturn_ocp as uo
from uturn_ocp.models import registry
from uturn_ocp.solve import nlp
from uturn_ocp.solve.backends.ipopt import ipopt_options
from uturn_ocp.transcription import Structure


@dataclass
class Reference:
    model: object            # models.VehicleModel: f(x, u, z, p) and its layouts
    ocp: object              # ocp.Ocp: boundary values, signs, control weight
    p: np.ndarray            # numeric model parameters
    values: dict             # the tool's NLP parameters by name (scales, heading_change, ...)
    s_x: np.ndarray
    s_u: np.ndarray
    s_z: np.ndarray
    fractions: np.ndarray    # interval lengths / T (the tool's graded mesh)
    start: dict              # physical start: T, X (N+1, nx), Xc (N, d, nx), U (N, nu), Z
    scheme: str
    degree: int
    intervals: int


def reference(problem, model: str, intervals: int | None = None) -> Reference:
    tr = nlp.transcription(problem, model, intervals)
    if tr.ocp.globals.size or not tr.ocp.horizon.free:
        raise SystemExit("the baselines transcribe the time objective (free horizon) only")
    P, w0 = nlp.default_start(problem, tr)
    s_x, s_u, s_z = tr.scale_values(P)
    return Reference(tr.model, tr.ocp, tr.model_parameters(P), tr.values(P), s_x, s_u, s_z,
                     tr.fractions(P), tr.nodes(w0, P), tr.method.scheme, tr.method.degree,
                     tr.intervals)


def limits(ref: Reference, layout) -> tuple[np.ndarray, np.ndarray]:
    """Physical bounds of each variable of ``layout``: +-limit for a limited one."""
    lo = np.array([-ref.values[e.limit] if e.limit else -np.inf for e in layout])
    return lo, -lo


def radius(y: np.ndarray) -> float:
    y = np.asarray(y, float).ravel()
    return float((y.max() - y.min()) / 2)


def symbolic(problem, model: str, kind: str = "cold"):
    """The tool's NLP with IPOPT on nlpsol's own symbolic derivatives of the whole SX graph
    (the build before ``transcription.derivatives``): (transcription, solver, build seconds:
    a fresh transcription and nlpsol)."""
    began = time.perf_counter()
    tr = Structure.of(problem, model).build()  # its own, not the tool's cached one
    options = ipopt_options(problem.solver, kind, registry.info(model).speed)
    solver = ca.nlpsol(f"symbolic_{model}", "ipopt", tr.nlp, options)
    return tr, solver, time.perf_counter() - began


def solve_symbolic(problem, tr, solver) -> tuple[float, int, dict]:
    """One solve of ``symbolic``'s solver from the tool's default start: (seconds,
    iterations, the solution sampled as ``Transcription.sample`` gives it)."""
    P, w0 = nlp.default_start(problem, tr)
    began = time.perf_counter()
    sol = solver(x0=w0, p=P, lbx=tr.lbw, ubx=tr.ubw, lbg=tr.lbg, ubg=tr.ubg)
    seconds = time.perf_counter() - began
    return seconds, int(solver.stats()["iter_count"]), tr.sample(np.asarray(sol["x"]).ravel(), P)


def main(run, description: str) -> None:
    """A baseline script's command line: ``run(problem, model) -> dict`` on the bundled
    problem, ``--model`` (default bicycle), ``--json`` for one JSON line."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--model", default="bicycle")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    out = run(uo.load_problem(), args.model)
    print(json.dumps(out) if args.json else out)
