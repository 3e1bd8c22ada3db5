"""Cold build and solve of the free-speed problems, and the speed of a warm-started sweep.

Run:  OMP_NUM_THREADS=1 python scripts/benchmark_hairpin.py [--repeats 3] [--compiled]

For each bundled free-speed problem and model: the in-memory build time (NLP + IPOPT set-up,
from an empty cache), the median cold solve time over the repeats (each from the default
start, the build cached), the iterations and the time per iteration, and the baseline timed
in the same run, interleaved: the same NLP on nlpsol's own symbolic derivatives of the whole
graph (the build before ``transcription.derivatives`` assembled them per interval), its
build and median solve, and the ratios. With ``--compiled``, the default hairpin from the
compiled cache against in memory (``UTURN_OCP_COMPILED``). Then a 7-point sweep of the entry speed (12 to 18
m/s) of the default hairpin, both models, in one process, with the one-way warm chain
(``--strategy continuation``) and the default ``best``: seconds per point. The issue's
target is a cold solve of the default hairpin <= 1 s per model; timings are of this machine,
now: read them as figures, not as pass/fail.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.config import bundled_problems  # noqa: E402
from uturn_ocp.models.registry import FREE_PAIR  # noqa: E402
from uturn_ocp.solve import nlp  # noqa: E402
from uturn_ocp.solve.precompile import precompile  # noqa: E402
from _baselines import solve_symbolic, symbolic  # noqa: E402
from benchmark import use_compiled  # noqa: E402

PROBLEMS = ("nvf_hairpin", "fs_ev_hairpin", "nvf_min_hairpin", "nvf_skidpad",
            "nvf_acceleration")
TARGET = 1.0


def compiled_cache(problem, repeats: int) -> None:
    """The default hairpin from the compiled cache against in memory, interleaved: build
    (from an empty in-process cache) and cold solve, medians; the libraries are compiled
    first where missing (tens of seconds per model, once)."""
    done = precompile(problem, FREE_PAIR)
    missing = {m: why for (m, _), (_, why) in done.items() if why}
    if missing:
        print(f"\ncompiled cache unavailable ({missing}); skipped")
        return
    print(f"\ncompiled cache, nvf_hairpin, median of {repeats}, interleaved with in memory:")
    for model in FREE_PAIR:
        builds, solves = {False: [], True: []}, {False: [], True: []}
        for _ in range(repeats):
            for on in (False, True):
                nlp.forget_builds()
                with use_compiled(on):
                    start = time.perf_counter()
                    built = nlp.built(problem, model)
                    builds[on].append(time.perf_counter() - start)
                    assert (built.library is not None) == on, "compiled library missing"
                    solves[on].append(nlp.solve(problem, model))
        for on, label in ((False, "in memory"), (True, "compiled")):
            solve = statistics.median(r.solve_time for r in solves[on])
            base = statistics.median(r.solve_time for r in solves[False])
            r = solves[on][0]
            print(f"  {model:<16} {label:<10} build {statistics.median(builds[on]):6.3f} s  "
                  f"solve {solve:6.3f} s ({solve / base:4.2f} x)  {r.iterations} it  "
                  f"T {r.final_time:.6f} s  target {TARGET:.1f} s: "
                  f"{'met' if solve <= TARGET else 'NOT met'}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--compiled", action="store_true",
                        help="also the default hairpin from the compiled cache (needs gcc)")
    args = parser.parse_args()
    paths = {p.stem: p for p in bundled_problems()}
    print(f"OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}, repeats={args.repeats}")
    print(f"{'problem':<18}{'model':<17}{'build s':>9}{'solve s':>9}{'iters':>7}"
          f"{'ms/iter':>9}{'T [s]':>9}{'ok':>4}{'base build':>11}{'base solve':>11}"
          f"{'base it':>8}{'dT':>9}{'build x':>8}{'solve x':>8}")
    for name in PROBLEMS:
        problem = uo.load_problem(paths[name])
        for model in FREE_PAIR:
            nlp.forget_builds()
            start = time.perf_counter()
            nlp.built(problem, model)
            build = time.perf_counter() - start
            tr, solver, base_build = symbolic(problem, model)
            runs, base = [], []
            for _ in range(args.repeats):  # interleaved: the same load on both
                runs.append(nlp.solve(problem, model))
                seconds, iterations, sample = solve_symbolic(problem, tr, solver)
                base.append((seconds, iterations, float(sample["t"][-1])))
            solve = statistics.median(r.solve_time for r in runs)
            baseline = statistics.median(b[0] for b in base)
            ok = all(r.success for r in runs)
            its, T = runs[0].iterations, runs[0].final_time
            print(f"{name:<18}{model:<17}{build:>9.3f}{solve:>9.3f}{its:>7}"
                  f"{1e3 * solve / max(its, 1):>9.2f}{T:>9.4f}{'y' if ok else 'n':>4}"
                  f"{base_build:>11.3f}{baseline:>11.3f}{base[0][1]:>8}"
                  f"{T - base[0][2]:>9.1e}{build / base_build:>8.2f}{solve / baseline:>8.2f}",
                  flush=True)
    problem = uo.load_problem(paths["nvf_hairpin"])
    if args.compiled:
        compiled_cache(problem, args.repeats)
    axis = uo.Axis.linspace("manoeuvre.entry_speed", 12.0, 18.0, 7)
    for strategy in ("continuation", "best"):
        start = time.perf_counter()
        sweep = uo.run_sweep(problem, [axis], models=FREE_PAIR, progress=False,
                             strategy=strategy)
        wall = time.perf_counter() - start
        print(f"\nsweep manoeuvre.entry_speed = 12..18 m/s, 7 points x 2 models, one process, "
              f"--strategy {strategy}: {wall:.1f} s ({wall / len(sweep.rows):.2f} s per point "
              f"and model, {len(sweep.failed)} failed)")
    for row in sweep.rows:
        print(f"  {row['model']:<16} V_e = {row['manoeuvre.entry_speed']:5.1f} m/s: "
              f"T = {row['final_time']:.4f} s ({row['status']})")
    print(f"\ntarget: cold solve of nvf_hairpin <= {TARGET:.1f} s per model")


if __name__ == "__main__":
    main()
