"""Brute-force search for the best optimum of the default-mesh NLP, on a seeded family of
perturbed NVF designs, against the tool's default strategy.

    OMP_NUM_THREADS=1 python scripts/brute_force.py [--designs 20] [--seed 9] [--out FILE.csv]

For each design (``uturn_ocp.studies.designs.family``: design 0 is NVF itself; the others
perturb all eleven keys of its ``RANGES`` at once, uniformly) and each model, the default NLP
(the problem's own mesh) is solved from at least 30 varied starts, each with the retries of ``solve_robust``:

  circle_k    the circle guess at a random 0.85-1.15 times the steady radius, the steer
              ramped at 0.4-1 times the rate limit, 0-8 deg of extra heading, the time axis
              scaled by 0.85-1.05 (12 starts)
  sim_k       an open-loop simulation (IDAS, ``analysis.integrate.simulate``) of a random
              structured steer: ramp in at a random rate to a random peak, settle to a random
              hold, unwind at a random rate into a random countersteer held for a random
              time, timed so the course peaks a random 0-4 deg past the exit heading; cut
              where the course angle comes back to the exit heading (16)
  chain_N     the default start solved at N = 16, 24, 60, 80 and moved onto the mesh (4)
  today_*     the tool's list of start points (``solve.strategies.STARTS``) (10)
  perturb_k   the best solution so far, time axis compressed by 0.9-1.0, 10 % noise on the
              steer rate (6)

34 of them random, 14 structured.

It prints and writes one row per design and model: the best T, which start found it, how
many starts reached it (within 0.05 %), the default strategy's T (``uturn_ocp.solve_models``)
and its gap. The CSV is what ``tests/test_optimum.py`` checks the default strategy against.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.analysis import integrate  # noqa: E402
from uturn_ocp.ocp import Start  # noqa: E402
from uturn_ocp.solve import nlp, strategies  # noqa: E402
from uturn_ocp.studies.designs import family  # noqa: E402

MODELS = ("bicycle", "four_wheel")
WITHIN = 5e-4
"""Two final times are the same optimum within this relative gap [-] (0.05 %)."""


# --- start points -------------------------------------------------------------------------
def stretched(start: Start, factor: float) -> Start:
    """The same start driven ``factor`` times as long (the steer rate divided by it)."""
    return Start(start.T * factor, lambda t: start.states(t / factor),
                 lambda t: start.algebraics(t / factor),
                 lambda t_mesh: {k: v / factor for k, v in
                                 start.controls(t_mesh / factor).items()}, start.globals)


def from_simulation(sim, t_end: float, rate_of) -> Start:
    """A start from an open-loop simulation, cut at ``t_end`` [s]."""
    keep = sim.t <= t_end
    t = sim.t[keep]
    cols = {k: np.asarray(v)[keep] for k, v in sim.columns.items()}

    def states(q):
        return {k: np.interp(q, t, cols[k]) for k in ("x", "y", "psi", "beta", "r", "delta")}

    return Start(float(t[-1]), states, lambda q: {"ay": np.interp(q, t, cols["ay"])},
                 lambda t_mesh: {"delta_rate": rate_of(0.5 * (t_mesh[:-1] + t_mesh[1:]))})


def _simulate(problem, tr, knots, T_sim, n=400):
    """The model under a steer that follows the target ``knots`` (times, angles) at the rate
    limit, open loop from straight running: (simulation, grid, rates) or None."""
    v = problem.vehicle
    rmax, dmax = v.max_steer_rate, v.max_steer
    grid = np.linspace(0.0, T_sim, n + 1)
    target = np.clip(np.interp(grid, *knots), -dmax, dmax)
    steer, h = np.zeros(n + 1), T_sim / n
    for k in range(n):  # the steer follows its target at the rate limit
        steer[k + 1] = steer[k] + np.clip(target[k + 1] - steer[k], -rmax * h, rmax * h)
    rates = np.diff(steer) / h
    model = tr.model
    sim = integrate.simulate(model, model.param_values(problem), grid, {"delta_rate": rates},
                             substeps=2)
    return (sim, grid, rates) if sim.success and sim.t[-1] >= 0.99 * T_sim else None


def simulated(problem, model, rng, tr, guess, T0) -> Start | None:
    """A random structured steer, simulated open loop: ramp in at a random rate to a random
    peak, settle to a random hold, unwind at a random rate into a random countersteer held
    for a random time and back to zero; the unwinding time is corrected (secant steps, up to
    six simulations) until the course angle peaks a random 0-4 deg past the exit heading; the
    start is cut where the course comes back to the exit heading."""
    rmax, d_ss = problem.vehicle.max_steer_rate, guess.delta
    chi_f = problem.manoeuvre.heading_change
    r_in, r_out = rng.uniform(0.5, 1.0) * rmax, rng.uniform(0.5, 1.0) * rmax
    peak, hold = rng.uniform(0.95, 1.3) * d_ss, rng.uniform(0.9, 1.05) * d_ss
    counter, t_counter = rng.uniform(0.0, 0.8) * d_ss, rng.uniform(0.0, 0.15)
    aim = chi_f + math.radians(rng.uniform(0.0, 4.0))
    t1 = peak / r_in
    t2 = t1 + abs(peak - hold) / r_in
    t_off = max(0.85 * T0, t2)
    slope = guess.ay / problem.manoeuvre.speed  # d(peak course)/d(t_off), first guess
    tried = []
    for _ in range(6):  # secant steps on the unwinding time
        t3 = t_off + (hold + counter) / r_out
        t4 = t3 + t_counter
        t5 = t4 + counter / r_out
        knots = ([0.0, t1, t2, t_off, t3, t4, t5, t5 + 100.0],
                 [0.0, peak, hold, hold, -counter, -counter, 0.0, 0.0])
        run = _simulate(problem, tr, knots, t5 + 1.0)
        if run is None:
            return None
        reached = float(run[0].course_angle.max())
        if abs(aim - reached) < math.radians(0.5):
            break
        if tried and abs(t_off - tried[-1][0]) > 1e-6:
            slope = max((reached - tried[-1][1]) / (t_off - tried[-1][0]), 0.1 * slope)
        tried.append((t_off, reached))
        t_off = max(t_off + (aim - reached) / slope, t2)
    sim, grid, rates = run
    chi = sim.course_angle
    above = np.flatnonzero(chi >= chi_f)
    if not above.size:
        return None
    peak_i = above[0] + int(np.argmax(chi[above[0]:]))
    back = np.flatnonzero(chi[peak_i:] <= chi_f)
    end = peak_i + back[0] if back.size else above[0]
    mids = 0.5 * (grid[:-1] + grid[1:])
    return from_simulation(sim, float(sim.t[max(end, 5)]),
                           lambda q: np.interp(q, mids, rates))


def perturbed(best, rng) -> Start:
    poly = best.polynomial()
    factor = rng.uniform(0.9, 1.0)
    u = poly.u / factor * (1 + 0.1 * rng.standard_normal(poly.u.shape))
    return replace(poly, t_mesh=poly.t_mesh * factor, T=poly.T * factor, u=u).start()


def starts_of(problem, model, rng):
    """(label, start or None, option set) of every brute-force start, lazily."""
    tr = nlp.transcription(problem, model)
    man = tr.ocp.manoeuvre
    _, guess = man.reference(problem, tr.model)
    T0 = man.nominal_time(problem, guess)
    for k in range(12):
        g = guess.scaled(rng.uniform(0.85, 1.15))
        start = man.start(problem, g, steer_rate=rng.uniform(0.4, 1.0) * problem.vehicle.max_steer_rate,
                          heading_change=min(problem.manoeuvre.heading_change
                                             + math.radians(rng.uniform(0, 8)), 2 * math.pi))
        yield f"circle_{k}", stretched(start, rng.uniform(0.85, 1.05)), "cold"
    for k in range(16):
        yield f"sim_{k}", simulated(problem, model, rng, tr, guess, T0), "cold"
    for N in (16, 24, 60, 80):
        coarse = strategies.solve_robust(problem, model, N)
        yield f"chain_{N}", coarse.polynomial().start() if coarse.success else None, "cold"
    default = None
    for name in strategies.STARTS:
        start = strategies.start_point(name, problem, model, None, default)
        if name == "default":
            default = strategies.solve_robust(problem, model)
        yield f"today_{name}", start, strategies.START_KIND.get(name, "cold")


def search(problem, model, seed: int) -> dict:
    """Solve from every start; the best T, its start and how many starts reached it."""
    rng = np.random.default_rng(seed)
    runs, best = [], None
    labelled = list(starts_of(problem, model, rng))
    for k in range(6):
        labelled.append((f"perturb_{k}", None, "cold"))
    for label, start, kind in labelled:
        if label.startswith("perturb"):
            if best is None:
                continue
            start = perturbed(best, rng)
        elif start is None and not label.startswith("today_default"):
            continue
        r = strategies.solve_robust(problem, model, start=start, first=kind)
        if not r.success:
            continue
        runs.append((label, r.final_time))
        if best is None or r.final_time < best.final_time:
            best = r
    T_best = min(t for _, t in runs)
    first = next(label for label, t in runs if t <= T_best * (1 + 1e-6))
    within = sum(t <= T_best * (1 + WITHIN) for _, t in runs)
    return {"best_T": T_best, "best_start": first, "starts": len(labelled),
            "solved": len(runs), "within": within}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=20)
    parser.add_argument("--seed", type=int, default=9)
    parser.add_argument("--out", type=Path, default=Path("brute_force.csv"))
    args = parser.parse_args(argv)
    base = uo.load_problem()
    rows = []
    print(f"{'design':<9}{'model':<12}{'best T':>10}{'start':>16}{'within':>8}"
          f"{'default T':>11}{'gap %':>8}{'wall s':>8}")
    for n, (name, changes) in enumerate(family(uo.load_problem(), args.designs, args.seed)):
        problem = uo.override(base, changes) if changes else base
        for model in MODELS:
            began = time.perf_counter()
            found = search(problem, model, seed=1000 * args.seed + 10 * n + MODELS.index(model))
            default = uo.solve_models(problem, (model,))[model]
            gap = (default.final_time / found["best_T"] - 1) * 100
            row = {"design": name, "model": model, "overrides": json.dumps(changes),
                   **found, "default_T": default.final_time, "gap_percent": gap,
                   "default_start": default.starts["best"]}
            rows.append(row)
            print(f"{name:<9}{model:<12}{found['best_T']:>10.5f}{found['best_start']:>16}"
                  f"{found['within']:>4}/{found['solved']:<3}{default.final_time:>11.5f}"
                  f"{gap:>8.3f}{time.perf_counter() - began:>8.1f}", flush=True)
    with open(args.out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    worst = max(r["gap_percent"] for r in rows)
    hits = sum(r["gap_percent"] <= WITHIN * 100 for r in rows)
    print(f"default strategy within {WITHIN:.2%} of the best on {hits}/{len(rows)} cases; "
          f"worst gap {worst:.3f} %; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
