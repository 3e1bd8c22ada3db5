"""Measurement: the NLP backends against each other, one cold solve from the default start.

Run:  OMP_NUM_THREADS=1 python scripts/benchmark_backends.py [-N 40 -N 160] [--repeats 2]
                                                             [--backend fatrop]

For the default U-turn (problems/nvf.yaml: bicycle, four_wheel) and the free-speed hairpin
(problems/nvf_hairpin.yaml with transcription.place false, the single solve, and every state
collocated, the NLP fatrop solves: bicycle_free, four_wheel_free), at each N: per backend the
status, the iterations, the CPU time of the solve (process time, the build outside it; median
over the repeats, the backends interleaved), the build, and T with its relative difference to
IPOPT's. docs/performance.md quotes it.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.solve import nlp  # noqa: E402
from uturn_ocp.solve.backends import BACKENDS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = [("problems/nvf.yaml", {}, ("bicycle", "four_wheel")),
         ("problems/nvf_hairpin.yaml",
          {"transcription.place": False, "transcription.quadrature": False},
          ("bicycle_free", "four_wheel_free"))]


def timed(problem, model: str, N: int):
    nlp.built(problem, model, N)  # the build outside the timing
    start = time.process_time()
    result = nlp.solve(problem, model, N)
    return result, time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-N", "--intervals", type=int, action="append")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--backend", action="append",
                        help="backends beside ipopt (default: every other one)")
    args = parser.parse_args()
    others = args.backend or [b for b in BACKENDS if b != "ipopt"]
    print(f"load {os.getloadavg()[0]:.2f} at the start")
    for path, changes, models in CASES:
        base = uo.override(uo.load_problem(ROOT / path), changes) if changes \
            else uo.load_problem(ROOT / path)
        problems = {b: uo.override(base, {"solver.backend": b}) for b in ["ipopt", *others]}
        for N in args.intervals or [40, 160]:
            for model in models:
                runs = {b: [] for b in problems}
                for _ in range(args.repeats):
                    for b, p in problems.items():
                        runs[b].append(timed(p, model, N))
                T_ref = runs["ipopt"][-1][0].final_time
                for b, rs in runs.items():
                    r = rs[-1][0]
                    cpu = statistics.median(c for _, c in rs)
                    print(f"{Path(path).stem:<12} {model:<16} N={N:<4} {b:<7} {r.status:<28} "
                          f"{r.iterations:5d} it  cpu {cpu:8.3f} s  build {r.build_time:6.2f} s"
                          f"  T {r.final_time:.9f}  dT/T {(r.final_time - T_ref) / T_ref:+.1e}",
                          flush=True)
    print(f"load {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
