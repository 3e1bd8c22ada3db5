"""The cost of ``solve --sensitivities`` against the solve it follows.

Run:  OMP_NUM_THREADS=1 python scripts/benchmark_sensitivity.py [PROBLEM ...] [--repeat 3]

For each problem (default: the bundled NVF U-turn and hairpin) and each model of its pair, in
one process: the default solve (every start of the default strategy; its IPOPT time, the
baseline), then the sensitivities of that solution, the first call (it builds the KKT
Functions and times the LU orders) and ``--repeat`` more calls on the same solution (the
median: a sweep's worker pays the first call once per NLP structure). Prints a markdown
table with the ratio to the solve; docs/sensitivities.md quotes it. The issue's target is a
ratio under 20 %.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import uturn_ocp as uo  # noqa: E402
from uturn_ocp import workflows  # noqa: E402
from uturn_ocp.analysis import sensitivity  # noqa: E402
from uturn_ocp.solve import strategies  # noqa: E402

DEFAULT = ("problems/nvf.yaml", "problems/nvf_hairpin.yaml")


def measure(problem, model: str, repeat: int) -> dict:
    solution = strategies.solve_starts(problem, model, strategies.DEFAULT_STARTS, None)
    began = time.perf_counter()
    first = sensitivity.of(solution)
    first_time = time.perf_counter() - began
    again = []
    for _ in range(repeat):
        began = time.perf_counter()
        sensitivity.of(solution)
        again.append(time.perf_counter() - began)
    median = statistics.median(again)
    return {"solve": solution.solve_time, "first": first_time, "again": median,
            "weak": first.checks["weakly_active"], "ratio": median / solution.solve_time}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", default=list(DEFAULT))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print("| problem, model | IPOPT time of the solve (all starts) | sensitivities, first call "
          "| again (median) | again / solve | weakly active |")
    print("|---|---|---|---|---|---|")
    for path in args.problems:
        problem = uo.load_problem(path)
        for model in workflows.default_models(problem):
            m = measure(problem, model, args.repeat)
            print(f"| `{problem.name}`, {model} | {m['solve']:.3f} s | {m['first']:.3f} s "
                  f"| {m['again']:.3f} s | {m['ratio']:.0%} | {m['weak']} |", flush=True)


if __name__ == "__main__":
    main()
