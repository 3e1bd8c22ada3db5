"""Compile the solvers of a problem's NLPs into the compiled cache ahead of time.

    python -m uturn_ocp.solve.precompile [PROBLEM.yaml ...] [--model M] [--intervals N ...]

Compiles, for each problem (default: the bundled NVF problem), each model (default: the
paper's two) and each mesh size (default: the problem's ``transcription.intervals``), the
IPOPT solver into the cache (``solve.compiled``), unless it is there already. Solves use
them with ``UTURN_OCP_COMPILED=1``. Exit code 0 if every solver is in the cache afterwards,
1 otherwise (the reason is printed).
"""
from __future__ import annotations

import argparse
import sys

from ..config import load
from ..models import PAIR, registry
from ..transcription import Structure
from . import compiled, nlp


def precompile(problem, models=PAIR, intervals=(None,), announce: bool = True) -> dict:
    """{(model, N): (library path, None if it is in the cache else the reason it is not)}."""
    out = {}
    for model in models:
        registry.info(model)
        for n in intervals:
            structure = nlp.check_resources(Structure.of(problem, model, n),
                                            problem.solver.max_wall_time)
            tr = nlp._transcription(structure)[0]
            path = compiled.library_path(structure, tr)
            reason = None
            if not path.is_file():
                solver = nlp.in_memory(structure, {"print_time": False,
                                                   "ipopt.print_level": 0,
                                                   "ipopt.sb": "yes"}, "ipopt")
                reason = compiled.compile_solver(solver, path,
                                                 nlp.MEMORY_SHARE * nlp.available_memory(),
                                                 announce)
            out[model, structure.method.intervals] = (path, reason)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uturn_ocp.solve.precompile",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", help="problem files (default: the bundled one)")
    parser.add_argument("--model", action="append", choices=registry.names(),
                        help="a model (repeatable; default: bicycle and four_wheel)")
    parser.add_argument("--intervals", type=int, action="append",
                        help="a mesh size N (repeatable; default: the problem's)")
    args = parser.parse_args(argv)
    ok = True
    for source in args.problems or [None]:
        problem = load(source)
        done = precompile(problem, tuple(args.model or PAIR), tuple(args.intervals or [None]))
        for (model, n), (path, reason) in done.items():
            ok &= reason is None
            print(f"{problem.name} {model} N={n}: {reason or path}")
    if not compiled.enabled():
        print(f"(solves use the compiled solvers with {compiled.ENV}=1)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
