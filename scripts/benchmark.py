"""Every speed target of issue 10, as figures and as ratios to baselines timed in the same run.

Run:  OMP_NUM_THREADS=1 python scripts/benchmark.py [--repeats 5] [--quick]
                                                    [--no-compiled] [--no-growth]

Sections (every case interleaved with the ones it is compared with, A B A B ..., medians):

1. build per model at the problem's mesh: the in-memory build (transcription, derivatives
   assembled per interval, nlpsol), the compiled cache (transcription + load of the
   compiled library, ``solve.compiled``) and the baseline, the same NLP on nlpsol's own
   symbolic derivatives (the build before ``transcription.derivatives``);
2. cold solve per model (the IPOPT call): in memory (the baseline), compiled, on nlpsol's
   own derivatives, the cold option set with mu_init 1e-3 (measured, not adopted), and
   fatrop on the same NLP in stage order (scripts/baseline_fatrop.py; measured, not shipped);
3. warm re-solve of a sweep step (400 -> 405 kg, warm from the 400 kg optimum);
4. ``python -m uturn_ocp solve`` end to end (both models, wall time of the process), in
   memory and with ``UTURN_OCP_COMPILED=1``, each with the default (the models side by side
   in forked processes) and with ``--jobs 1`` (one after the other, the baseline), beside
   the bare ``import uturn_ocp``;
5. growth: cold solve time at N = 20 .. 320 (in memory), the fitted exponent;
6. side by side, each run a fresh process, build + solve: this tool (in memory and
   compiled), a plain CasADi Opti script (scripts/baseline_opti.py) and rockit
   (scripts/baseline_rockit.py; skipped with a message if rockit is not installed), with
   T and R_eff of each against the tool's.

The compiled cases need the libraries in the cache; they are compiled first if missing
(tens of seconds per model, once). Timings are of this machine, now: figures, not
pass/fail; the targets are printed beside them with the factor by which each is met or
missed.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.cli import usable_cores  # noqa: E402
from uturn_ocp.solve import compiled, nlp  # noqa: E402
from uturn_ocp.solve.precompile import precompile  # noqa: E402
from _baselines import radius, solve_symbolic, symbolic  # noqa: E402

HERE = Path(__file__).resolve().parent
TARGETS = {"build": 0.1, "cold": 0.060, "warm": 0.020, "end_to_end": 0.8, "exponent": 1.0,
           "rockit": 20.0, "opti": 5.0}
GROWTH = (20, 40, 80, 160, 320)


def med(xs) -> float:
    return statistics.median(xs)


def verdict(value: float, target: float, larger_is_better: bool = False) -> str:
    met = value >= target if larger_is_better else value <= target
    factor = (target / value if larger_is_better else value / target) if value else 0.0
    return "met" if met else f"NOT met ({factor:.2f}x off)"


class use_compiled:
    """Context: the compiled cache on or off for the solves inside."""

    def __init__(self, on: bool):
        self.on = on

    def __enter__(self):
        self.saved = os.environ.get(compiled.ENV)
        os.environ[compiled.ENV] = "1" if self.on else "0"

    def __exit__(self, *exc):
        if self.saved is None:
            os.environ.pop(compiled.ENV, None)
        else:
            os.environ[compiled.ENV] = self.saved


def interleave(cases: dict, repeats: int) -> dict:
    """{name: [result of each repeat]}: every case once per round, rounds ``repeats`` times."""
    out = {k: [] for k in cases}
    for _ in range(repeats):
        for name, fn in cases.items():
            out[name].append(fn())
    return out


# --- 1-3: in this process ---------------------------------------------------------------------

def build_case(problem, model, on: bool):
    def run():
        nlp.forget_builds()
        with use_compiled(on):
            began = time.perf_counter()
            b = nlp.built(problem, model)
            elapsed = time.perf_counter() - began
        assert (b.library is not None) == on, "compiled library missing"
        return elapsed
    return run


def solve_case(problem, model, on: bool):
    def run():
        with use_compiled(on):
            s = nlp.solve(problem, model)
        return s
    return run


def warm_case(problem, heavier, model, on: bool):
    with use_compiled(on):
        first = nlp.solve(problem, model)

    def run():
        with use_compiled(on):
            return nlp.solve(heavier, model, warm=first.warm)
    return run


@dataclass
class Baseline:
    """A solve of the symbolic-derivative baseline, read like a Solution here."""
    solve_time: float
    iterations: int
    final_time: float
    radius: float

    def metrics(self) -> dict:
        return {"effective_radius": self.radius}


def symbolic_solve_case(problem, model):
    tr, solver, _ = symbolic(problem, model)

    def run():
        seconds, iterations, sample = solve_symbolic(problem, tr, solver)
        return Baseline(seconds, iterations, float(sample["t"][-1]), radius(sample["y"]))
    return run


def fatrop_solve_case(problem, model):
    """fatrop (``solver.backend: fatrop``, opt-in) on the same NLP from the same start,
    measured beside IPOPT (docs/performance.md §5)."""
    on_fatrop = uo.override(problem, {"solver.backend": "fatrop"})
    nlp.built(on_fatrop, model)

    def run():
        r = nlp.solve(on_fatrop, model)
        return Baseline(r.solve_time, r.iterations, r.final_time,
                        r.metrics().get("effective_radius", float("nan")))
    return run


def in_process(problem, repeats: int, with_compiled: bool) -> None:
    modes = {"in memory": False} | ({"compiled": True} if with_compiled else {})
    print("\n1. build per model at the default mesh (N = "
          f"{problem.transcription.intervals}, {problem.transcription.scheme} "
          f"{problem.transcription.degree}); median of {repeats}; baseline: 'symbolic', the "
          "same NLP on nlpsol's own derivatives (the build before they were assembled per "
          "interval)")
    for model in uo.MODELS:
        cases = {"symbolic": lambda model=model: symbolic(problem, model)[2]}
        cases.update({k: build_case(problem, model, on) for k, on in modes.items()})
        runs = interleave(cases, repeats)
        base = med(runs["symbolic"])
        for k in cases:
            t = med(runs[k])
            print(f"   {model:<11}{k:<10}{t:8.3f} s  ratio {t / base:6.3f}   target "
                  f"{TARGETS['build']} s: {verdict(t, TARGETS['build'])}")
    nlp.forget_builds()

    candidate = uo.override(problem, {"solver.ipopt": {"mu_init": 1e-3}})
    print(f"\n2. cold solve per model (IPOPT call); median of {repeats}; baseline: in memory; "
          "'symbolic' is the same NLP on nlpsol's own derivatives; 'mu_init 1e-3' is the "
          "option tried and not adopted; 'fatrop' the same NLP in stage order, solved by "
          "fatrop (measured, not shipped: docs/performance.md)")
    for model in uo.MODELS:
        cases = {f"{k}": solve_case(problem, model, on) for k, on in modes.items()}
        cases["symbolic"] = symbolic_solve_case(problem, model)
        cases["mu_init 1e-3"] = solve_case(candidate, model, False)
        cases["fatrop"] = fatrop_solve_case(problem, model)
        runs = interleave(cases, repeats)
        base = med(s.solve_time for s in runs["in memory"])
        ref = runs["in memory"][0]
        for k, sols in runs.items():
            t = med(s.solve_time for s in sols)
            dT = abs(sols[0].final_time / ref.final_time - 1)
            dR = abs(sols[0].metrics()["effective_radius"] / ref.metrics()["effective_radius"]
                     - 1)
            print(f"   {model:<11}{k:<17}{t:8.3f} s {sols[0].iterations:4d} it  ratio "
                  f"{t / base:5.2f}  dT {dT:.0e} dR {dR:.0e}   target "
                  f"{TARGETS['cold'] * 1e3:.0f} ms: {verdict(t, TARGETS['cold'])}")

    heavier = uo.override(problem, {"vehicle.mass": problem.vehicle.mass + 5.0})
    print(f"\n3. warm re-solve, a sweep step ({problem.vehicle.mass:g} -> "
          f"{heavier.vehicle.mass:g} kg, warm from the lighter optimum); median of {repeats}")
    for model in uo.MODELS:
        runs = interleave({k: warm_case(problem, heavier, model, on)
                           for k, on in modes.items()}, repeats)
        base = med(s.solve_time for s in runs["in memory"])
        cold = nlp.solve(heavier, model)
        for k, sols in runs.items():
            t = med(s.solve_time for s in sols)
            dT = abs(sols[0].final_time / cold.final_time - 1)
            print(f"   {model:<11}{k:<10}{t:8.3f} s {sols[0].iterations:4d} it  ratio "
                  f"{t / base:5.2f}  dT vs cold {dT:.0e}   target "
                  f"{TARGETS['warm'] * 1e3:.0f} ms: {verdict(t, TARGETS['warm'])}")


# --- 4: end to end ------------------------------------------------------------------------------

def wall(cmd, env=None) -> float:
    began = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - began


def end_to_end(repeats: int, with_compiled: bool) -> None:
    base_env = dict(os.environ, OMP_NUM_THREADS="1")
    base_env.pop(compiled.ENV, None)
    solve = [sys.executable, "-m", "uturn_ocp", "solve"]
    one = [*solve, "--jobs", "1"]  # the baseline: the models one after the other
    cases = {"import uturn_ocp": lambda: wall([sys.executable, "-c", "import uturn_ocp"],
                                              base_env),
             "solve --jobs 1, in memory": lambda: wall(one, base_env),
             "solve, in memory": lambda: wall(solve, base_env)}
    if with_compiled:
        env = dict(base_env, **{compiled.ENV: "1"})
        cases["solve --jobs 1, compiled"] = lambda: wall(one, env)
        cases["solve, compiled"] = lambda: wall(solve, env)
    runs = interleave(cases, repeats)
    base = med(runs["solve --jobs 1, in memory"])
    print(f"\n4. python -m uturn_ocp solve (both models, bundled problem), wall time; "
          f"median of {repeats}; the default solves the models side by side (one forked "
          f"process each, {usable_cores()} cores usable), --jobs 1 one after the other")
    for k, ts in runs.items():
        t = med(ts)
        tail = "" if k.startswith("import") else \
            f"   target {TARGETS['end_to_end']} s: {verdict(t, TARGETS['end_to_end'])}"
        print(f"   {k:<27}{t:8.3f} s  ratio {t / base:5.2f}{tail}")


# --- 5: growth ------------------------------------------------------------------------------------

def growth(problem, repeats: int, grid) -> None:
    print(f"\n5. growth of the cold solve time in N (in memory; median of {repeats}, "
          "interleaved over N)")
    for model in uo.MODELS:
        for n in grid:
            nlp.built(problem, model, n)  # builds outside the timing
        runs = interleave({n: (lambda n=n: nlp.solve(problem, model, n)) for n in grid},
                          repeats)
        t = np.array([med(s.solve_time for s in runs[n]) for n in grid])
        it = np.array([runs[n][0].iterations for n in grid])
        for n, ti, i in zip(grid, t, it):
            print(f"   {model:<11}N = {n:<4}{ti:8.3f} s {i:4d} it {1e3 * ti / i:7.2f} ms/it")
        x = np.log(np.array(grid, float))
        e = np.polyfit(x, np.log(t), 1)[0]
        e_it = np.polyfit(x, np.log(t / it), 1)[0]
        print(f"   {model:<11}exponent {e:.2f} (per iteration {e_it:.2f})   target <= 1: "
              f"{verdict(e, TARGETS['exponent'])}")
        nlp.forget_builds()


# --- 6: side by side, fresh processes ------------------------------------------------------------

def one_tool(model: str, on: bool) -> dict:
    """Build + solve of the tool in this (fresh) process, the start computed first like the
    baselines do."""
    problem = uo.load_problem()
    with use_compiled(on):
        tr = nlp.transcription(problem, model)
        man = tr.ocp.manoeuvre
        man.reference(problem, tr.model)
        nlp.forget_builds()
        began = time.perf_counter()
        b = nlp.built(problem, model)
        built = time.perf_counter()
        s = nlp.solve(problem, model)
        done = time.perf_counter()
    return {"case": "tool, compiled" if on else "tool", "model": model,
            "build": built - began, "solve": done - built, "total": done - began,
            "iterations": s.iterations, "success": s.success, "T": s.final_time,
            "R_eff": s.metrics()["effective_radius"], "library": b.library}


def fresh(args) -> dict:
    out = subprocess.run([sys.executable, *args], check=True, capture_output=True, text=True,
                         env=dict(os.environ, OMP_NUM_THREADS="1"), cwd=HERE)
    return json.loads(out.stdout.strip().splitlines()[-1])


def side_by_side(repeats: int, with_compiled: bool) -> None:
    have_rockit = importlib.util.find_spec("rockit") is not None
    print(f"\n6. side by side, build + solve, each run a fresh process; median of {repeats}"
          + ("" if have_rockit else "\n   (rockit is not installed: pip install -e "
             "'.[bench]'; its rows are skipped)"))
    for model in uo.MODELS:
        cases = {"tool": lambda: fresh([__file__, "--one", "tool", "--model", model])}
        if with_compiled:
            cases["tool, compiled"] = lambda: fresh([__file__, "--one", "compiled",
                                                     "--model", model])
        cases["opti"] = lambda: fresh([str(HERE / "baseline_opti.py"), "--model", model,
                                       "--json"])
        if have_rockit:
            cases["rockit"] = lambda: fresh([str(HERE / "baseline_rockit.py"), "--model",
                                             model, "--json"])
        runs = interleave(cases, repeats)
        ref = runs["tool"][0]
        totals = {k: med(r["total"] for r in rs) for k, rs in runs.items()}
        for k, rs in runs.items():
            r = rs[0]
            print(f"   {model:<11}{k:<15} build {med(x['build'] for x in rs):6.3f} s  solve "
                  f"{med(x['solve'] for x in rs):6.3f} s  total {totals[k]:6.3f} s "
                  f"{r['iterations']:4d} it  dT {abs(r['T'] / ref['T'] - 1):.0e} "
                  f"dR {abs(r['R_eff'] / ref['R_eff'] - 1):.0e}")
        for tool in [k for k in ("tool", "tool, compiled") if k in totals]:
            for other in [k for k in ("opti", "rockit") if k in totals]:
                ratio = totals[other] / totals[tool]
                print(f"   {model:<11}{other} / {tool}: {ratio:5.1f}x faster   target >= "
                      f"{TARGETS[other]:g}x: {verdict(ratio, TARGETS[other], True)}")


def ensure_compiled(problem) -> bool:
    done = precompile(problem, uo.MODELS)
    missing = {m: why for (m, _), (_, why) in done.items() if why}
    if missing:
        print(f"compiled cache unavailable ({missing}); its cases are skipped")
    return not missing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="3 repeats, N up to 80")
    parser.add_argument("--no-compiled", action="store_true")
    parser.add_argument("--no-growth", action="store_true")
    parser.add_argument("--one", choices=("tool", "compiled"), help=argparse.SUPPRESS)
    parser.add_argument("--model", default="bicycle", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_tool(args.model, args.one == "compiled")))
        return
    repeats = 3 if args.quick else args.repeats
    problem = uo.load_problem()
    print(f"OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}, repeats {repeats}, load average "
          f"{os.getloadavg()[0]:.1f} (2-minute figures drift with it: read the ratios)")
    with_compiled = not args.no_compiled and ensure_compiled(problem)
    in_process(problem, repeats, with_compiled)
    end_to_end(repeats, with_compiled)
    if not args.no_growth:
        growth(problem, max(2, repeats // 2), GROWTH[:3] if args.quick else GROWTH)
    side_by_side(max(3, repeats // 2) if not args.quick else 2, with_compiled)
    print(f"\nload average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
