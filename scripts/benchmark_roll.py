"""Issue 22's targets: the model with roll against the quasi-static four-wheel model, the same
car (problems/nvf_roll.yaml) on the same mesh, cold solves from the default start (one start,
the build cached), interleaved A B A B ..., medians; iterations do not depend on the load.

Target: the roll model solves the U-turn in <= 3x the quasi-static model's time.

Run:  OMP_NUM_THREADS=1 python scripts/benchmark_roll.py [--repeats 3] [--intervals 40 160]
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

ROOT = Path(__file__).resolve().parents[1]
PAIR = ("four_wheel", "four_wheel_roll")
TARGET = 3.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--intervals", type=int, nargs="+", default=[40, 160])
    parser.add_argument("--problem", type=Path, default=ROOT / "problems" / "nvf_roll.yaml")
    args = parser.parse_args(argv)
    problem = uo.load_problem(args.problem)
    print(f"load average {os.getloadavg()[0]:.2f}; {args.repeats} interleaved cold solves")
    print(f"{'N':>5} {'model':<16} {'solve [s]':>10} {'iterations':>10} {'T [s]':>10}")
    for N in args.intervals:
        times = {m: [] for m in PAIR}
        last = {}
        for m in PAIR:
            nlp.built(problem, m, N)
        for _ in range(args.repeats):
            for m in PAIR:
                start = time.perf_counter()
                last[m] = nlp.solve(problem, m, N)
                times[m].append(time.perf_counter() - start)
        for m in PAIR:
            s = last[m]
            print(f"{N:>5} {m:<16} {statistics.median(times[m]):>10.3f} {s.iterations:>10} "
                  f"{s.final_time:>10.5f}" + ("" if s.success else f"  ({s.status})"))
        ratio = statistics.median(times[PAIR[1]]) / statistics.median(times[PAIR[0]])
        verdict = "met" if ratio <= TARGET else "missed"
        print(f"{N:>5} time ratio roll / quasi-static {ratio:.2f} (target <= {TARGET:g}: "
              f"{verdict}), iterations {last[PAIR[1]].iterations} / {last[PAIR[0]].iterations}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
