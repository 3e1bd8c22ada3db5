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

Then (``targets``; alone with ``--targets-only``) the targets of the free-speed engine, each
beside the old engine (MUMPS' automatic ordering and 1000 % workspace, no mesh placement,
no control-jump term) timed in the same run: ``solve nvf_hairpin.yaml --verify`` as a user
runs it, the certified answer per model (the default solve, its limits held on the first
mesh, and the placements that split the mesh 1, 2 or up to 16 times before they hold, each
verified, against the limit extrapolated from N = 80/160/320), the cost of N = 160 against
N = 40 (medians of the repeats, also without the control-jump term,
``transcription.jump_weight: 0``, and with every state collocated, ``transcription.quadrature:
false``, the default before s and t were integrated by quadrature), the
N = 320 solve (also without the control jumps, collocated, and with the opt-in
``solver.ipopt.residual_ratio_max: 1e-6``), ``--verify`` of every bundled free-speed problem
at its default, and the U-turn at N = 40 and 160 (also with the opt-in quadrature). Solve times
there are CPU seconds (OMP_NUM_THREADS=1: one thread), which a loaded machine disturbs less
than the wall clock.

Last (``roll``; alone with ``--roll-only``) the roll-and-pitch model (``four_wheel_roll_free``)
against ``four_wheel_free`` on nvf_roll_hairpin at the same fixed meshes (issue 22's target:
<= 3x the solve time), and the default solves of the three models.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.config import bundled_problems  # noqa: E402
from uturn_ocp.models.registry import FREE_PAIR  # noqa: E402
from uturn_ocp.report.tables import mesh_steps  # noqa: E402
from uturn_ocp.solve import nlp  # noqa: E402
from uturn_ocp.solve.precompile import precompile  # noqa: E402
from _baselines import solve_symbolic, symbolic  # noqa: E402
from benchmark import use_compiled  # noqa: E402

PROBLEMS = ("nvf_hairpin", "fs_ev_hairpin", "nvf_min_hairpin", "nvf_skidpad",
            "nvf_acceleration")
TARGET = 1.0
LOOSE_REFINEMENT = {"residual_ratio_max": 1e-6}
"""The opt-in looser linear solves for fine meshes (docs/hairpin.md §5.1), timed beside the
default at N = 320."""
SPLITS_ONLY = 16
"""``transcription.place_splits`` at which the placement only splits (as before holds)."""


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


OLD_ENGINE = {"solver.ipopt": {"mumps_pivot_order": 7, "mumps_mem_percent": 1000},
              "transcription.place": False, "transcription.jump_weight": 0.0,
              "transcription.quadrature": False}
"""The engine before issue 20, as problem settings: MUMPS' automatic ordering and IPOPT's
1000 % workspace, no mesh placement, no control-jump term, every state collocated (the
baseline timed beside the current engine)."""
NO_JUMPS = {"transcription.jump_weight": 0.0}
"""Today's engine without the control-jump term (docs/hairpin.md §5.1)."""
COLLOCATED = {"transcription.quadrature": False}
"""Today's free-speed engine with every state collocated (s and t too: the default before
they were integrated by quadrature, docs/hairpin.md §5.1)."""
QUADRATURE = {"transcription.quadrature": True}
"""The U-turn with x and y integrated by quadrature (opt-in there)."""


def _cli(args: list[str]) -> tuple[float, int, str]:
    """(wall [s], exit code, output) of ``python -m uturn_ocp`` with ``args``, as an
    installed package runs: with its bytecode cached (PYTHONDONTWRITEBYTECODE dropped, which
    would compile every module again at each start, 0.2 s)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "uturn_ocp", *args], capture_output=True,
                          text=True, env=env)
    return time.perf_counter() - start, proc.returncode, proc.stdout + proc.stderr


def _sets(settings: dict) -> list[str]:
    out = []
    for key, value in settings.items():
        if isinstance(value, dict):
            out += [a for k, v in value.items() for a in ("--set", f"{key}.{k}={v}")]
        else:
            out += ["--set", f"{key}={str(value).lower()}"]
    return out


def _timed_solve(problem, model: str, N: int) -> tuple[float, int, float]:
    """(CPU seconds, iterations, T) of one cold solve at N (no placement), build cached."""
    nlp.transcription(problem, model, N)
    nlp.built(problem, model, N)
    start = time.process_time()
    r = nlp.solve(problem, model, N)
    return time.process_time() - start, r.iterations, r.final_time


def targets(paths: dict, repeats: int) -> None:
    """The issue-20 targets, each beside the old engine (``OLD_ENGINE``) in the same run; the
    U-turn's solves, a second or two each, ``repeats`` times interleaved (median and least)."""
    hairpin = paths["nvf_hairpin"]
    print("\n== targets (issue 20); old = MUMPS auto ordering and 1000 % workspace, no "
          "mesh placement, no control jumps, timed in the same run")
    runs = (("now", []), ("splits only", _sets({"transcription.place_splits": SPLITS_ONLY})),
            ("old", _sets(OLD_ENGINE)))
    for label, extra in runs:
        wall, code, out = _cli(["solve", str(hairpin), "--verify", *extra])
        print(f"solve nvf_hairpin.yaml --verify ({label}): wall {wall:.1f} s, exit {code} "
              f"({'passes' if code == 0 else 'fails'}; target: passes, <= 3 s)", flush=True)
    problem = uo.load_problem(hairpin)
    old, lone_problem = uo.override(problem, OLD_ENGINE), uo.override(problem, NO_JUMPS)
    coll_problem = uo.override(problem, COLLOCATED)
    for model in FREE_PAIR:  # certified: verify passes, T within 0.1 % of the converged limit
        fixed = uo.override(problem, {"transcription.place": False})
        levels = {N: _timed_solve(fixed, model, N)[2] for N in (80, 160, 320)}
        d1, d2 = levels[80] - levels[160], levels[160] - levels[320]
        order = math.log2(d1 / d2) if d1 * d2 > 0 else math.nan
        limit = levels[320] - d2 / (2 ** order - 1) if order > 0 else levels[320]
        print(f"{model}: the fixed-mesh levels "
              f"{', '.join(f'{N}: {T:.6f}' for N, T in levels.items())} s, limit "
              f"{limit:.6f} s ({'order ' + format(order, '.2f') if order > 0 else 'no order: the finest level'})",
              flush=True)
        for splits in (0, 1, 2, SPLITS_ONLY):
            placed = uo.override(problem, {"transcription.place_splits": splits})
            start = time.perf_counter()
            r = uo.solve_models(placed, [model])[model]
            check = uo.verify(r, problem)
            wall = time.perf_counter() - start
            gap = (r.final_time - limit) / limit
            steps = r.refinement["steps"]
            print(f"  place_splits {splits:>2}: {wall:.1f} s wall (solve, placement over "
                  f"{mesh_steps(r.refinement)}, "
                  f"{' + '.join(str(st['iterations']) for st in steps)} iterations, verify "
                  f"{check.status}); T {r.final_time:.6f} s: {100 * gap:+.3f} % (certified: "
                  "passes, within 0.1 %, <= 10 s)", flush=True)
    for model in ("four_wheel_free", "bicycle_free"):
        labels = ("now", "no jumps", "old", "collocated")
        rows = {label: {40: [], 160: []} for label in labels}
        for _ in range(repeats):  # interleaved: the same load on each
            for label, p in zip(labels, (problem, lone_problem, old, coll_problem)):
                for N in (40, 160):
                    rows[label][N].append(_timed_solve(p, model, N))
        (now, lone, base, coll) = ({N: (statistics.median(r[0] for r in runs), runs[0][1])
                                    for N, runs in rows[label].items()} for label in labels)
        print(f"hairpin {model}, cold, N = 160 against N = 40 (CPU, medians of {repeats}): "
              f"{now[160][0]:.2f} / {now[40][0]:.2f} s = {now[160][0] / now[40][0]:.2f}x, "
              f"iterations {now[160][1]} / {now[40][1]} = {now[160][1] / now[40][1]:.2f}x "
              f"(without the control jumps: {lone[160][0]:.2f} / {lone[40][0]:.2f} s = "
              f"{lone[160][0] / lone[40][0]:.2f}x, {lone[160][1]} / {lone[40][1]} iterations; "
              f"old: {base[160][0]:.2f} / {base[40][0]:.2f} s = "
              f"{base[160][0] / base[40][0]:.2f}x, {base[160][1]} / {base[40][1]} iterations; "
              f"N = 160 now {now[160][0] / base[160][0]:.2f}x the old time; with "
              f"every state collocated: {coll[160][0]:.2f} / {coll[40][0]:.2f} s = "
              f"{coll[160][0] / coll[40][0]:.2f}x, {coll[160][1]} / {coll[40][1]} iterations; "
              "target <= 4.5x, <= 1.3x)", flush=True)
    seconds, iterations, T = _timed_solve(problem, "four_wheel_free", 320)
    print(f"hairpin four_wheel_free N = 320: {seconds:.1f} s CPU, {iterations} iterations, "
          f"T {T:.6f} s (target: solves, <= 30 s)", flush=True)
    s0, i0, T0 = _timed_solve(lone_problem, "four_wheel_free", 320)
    print(f"  without the control jumps: {s0:.1f} s CPU ({seconds / s0:.2f}x), {i0} iterations, "
          f"T {T0:.6f} s", flush=True)
    s1, i1, T1 = _timed_solve(coll_problem, "four_wheel_free", 320)
    print(f"  with every state collocated: {s1:.1f} s CPU ({s1 / seconds:.2f}x), {i1} "
          f"iterations, T {T1:.6f} s", flush=True)
    loose = uo.override(problem, {"solver.ipopt": LOOSE_REFINEMENT})
    s2, i2, T2 = _timed_solve(loose, "four_wheel_free", 320)
    print(f"  with solver.ipopt {LOOSE_REFINEMENT}: {s2:.1f} s CPU ({s2 / seconds:.2f}x), "
          f"{i2} iterations, T {T2:.6f} s", flush=True)
    for name in PROBLEMS[1:]:
        p = uo.load_problem(paths[name])
        results, checks = uo.solve_and_verify(p)
        print(f"{name}: default mesh --verify: " + ", ".join(
            f"{m} {c.status} (N = {results[m].intervals})" for m, c in checks.items()),
            flush=True)
    uturn(repeats)


def uturn(repeats: int) -> None:
    """The U-turn target: the four-wheel NVF U-turn cold at N = 40 and 160, ``repeats`` times
    interleaved with the old engine and with ``transcription.quadrature`` (a second or two
    each: the median and the least)."""
    nvf = uo.load_problem()
    old_uturn = uo.override(nvf, {"solver.ipopt": OLD_ENGINE["solver.ipopt"]})
    quad_uturn = uo.override(nvf, QUADRATURE)
    for N in (40, 160):
        now, base, quad = [], [], []
        for _ in range(repeats):
            now.append(_timed_solve(nvf, "four_wheel", N))
            base.append(_timed_solve(old_uturn, "four_wheel", N))
            quad.append(_timed_solve(quad_uturn, "four_wheel", N))
        t_now, t_base, t_quad = (statistics.median(r[0] for r in runs)
                                 for runs in (now, base, quad))
        print(f"U-turn four_wheel N = {N}: {t_now:.2f} s CPU (median of {repeats}, least "
              f"{min(r[0] for r in now):.2f} s), {now[0][1]} iterations (old {t_base:.2f} s, "
              f"{base[0][1]} iterations: {t_now / t_base:.2f}x; with transcription.quadrature "
              f"{t_quad:.2f} s, {quad[0][1]} iterations, T {quad[0][2]:.6f} against "
              f"{now[0][2]:.6f} s; target: no slower at N = 40, <= 1.5 s at N = 160)",
              flush=True)


ROLL_PAIR = ("four_wheel_free", "four_wheel_roll_free")
"""The quasi-static four-wheel model and its twin with the load transfer timed by the
suspension's roll and pitch (issue 22), timed on nvf_roll_hairpin."""


def roll(paths: dict, repeats: int) -> None:
    """The issue-22 target on nvf_roll_hairpin: the roll-and-pitch model's cold solve against
    four_wheel_free's at the same mesh (uniform-density fixed meshes of N = 40 and 80, no
    placement: CPU seconds, medians of ``repeats``, interleaved; target <= 3x), and the
    default solve as a user runs it (its mesh placed: wall seconds, the placed N)."""
    problem = uo.load_problem(paths["nvf_roll_hairpin"])
    fixed = uo.override(problem, {"transcription.place": False})
    load = os.getloadavg()
    print(f"\n== nvf_roll_hairpin (issue 22), load average {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f} on {os.cpu_count()} cores, OMP_NUM_THREADS="
          f"{os.environ['OMP_NUM_THREADS']}")
    for N in (40, 80):
        runs = {m: [] for m in ROLL_PAIR}
        for _ in range(repeats):
            for model in ROLL_PAIR:
                runs[model].append(_timed_solve(fixed, model, N))
        cpu = {m: statistics.median(r[0] for r in runs[m]) for m in ROLL_PAIR}
        base, timed = (runs[m][0] for m in ROLL_PAIR)
        print(f"N = {N}: {ROLL_PAIR[0]} {cpu[ROLL_PAIR[0]]:.2f} s CPU, {base[1]} iterations, "
              f"T {base[2]:.6f} s; {ROLL_PAIR[1]} {cpu[ROLL_PAIR[1]]:.2f} s CPU, {timed[1]} "
              f"iterations, T {timed[2]:.6f} s: {cpu[ROLL_PAIR[1]] / cpu[ROLL_PAIR[0]]:.2f}x "
              "(target <= 3x)", flush=True)
    for model in ("bicycle_free",) + ROLL_PAIR:
        start = time.perf_counter()
        r = uo.solve_models(problem, [model])[model]
        wall = time.perf_counter() - start
        print(f"default (placed) {model}: T {r.final_time:.6f} s on N = {r.intervals}, "
              f"{r.iterations} iterations in the last solve, {wall:.1f} s wall", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--compiled", action="store_true",
                        help="also the default hairpin from the compiled cache (needs gcc)")
    parser.add_argument("--targets-only", action="store_true",
                        help="only the issue-20 targets against the old engine")
    parser.add_argument("--roll-only", action="store_true",
                        help="only the roll-and-pitch model against four_wheel_free (issue 22)")
    args = parser.parse_args()
    if args.targets_only:
        targets({p.stem: p for p in bundled_problems()}, args.repeats)
        return
    if args.roll_only:
        roll({p.stem: p for p in bundled_problems()}, args.repeats)
        return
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
    targets(paths, args.repeats)
    roll(paths, args.repeats)


if __name__ == "__main__":
    main()
