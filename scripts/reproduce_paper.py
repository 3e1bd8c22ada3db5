"""Reproduce the paper's numbers and figures next to ours (headless; writes into --out DIR).

    OMP_NUM_THREADS=1 MPLBACKEND=Agg python scripts/reproduce_paper.py [--out paper_out] [-N 60]

The arithmetic and the simulations are ``uturn_ocp.analysis.paper``'s; this script adds the
optimal turns, the JSON and the figures.

1. The weight-transfer arithmetic at 1.2 g (the paper's 470 N / 717 N per wheel, "940 N and
   1434 N" per axle) and the h/t ratio each figure implies, via our own
   ``models.blocks.lateral_load_transfer``; the grip each axle loses, on our grip curve (nvf.yaml).
2. A forward simulation of both models under the same fixed steering input (a ramp to a
   constant road-wheel angle), like the paper's Figs 7-10, using ``integrate.simulate`` (the
   integrator of the verification): trajectory and course angle chi vs t.
3. The optimal (minimum-time) U-turns of both models, re-integrated by ``verify.verify``.

Writes ``paper.json`` (every number), ``fixed_input.png`` and ``optimal_turns.png``; the
numbers are documented in docs/paper.md.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.analysis.paper import (FIXED_INPUTS, arithmetic, fixed_input,  # noqa: E402
                                      slip_limit, summarise)
from uturn_ocp.models import G  # noqa: E402


# --- 3. the optimal turns ---------------------------------------------------------------------

def optimal(problem, intervals: int | None) -> tuple[dict, dict]:
    return uo.solve_and_verify(problem, intervals=intervals)


# --- figures ----------------------------------------------------------------------------------

COLOURS = {"bicycle": "tab:blue", "four_wheel": "tab:orange"}


def plot_fixed(runs: dict, path: Path) -> None:
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 4 * len(runs)), layout="constrained")
    axes = fig.subplots(len(runs), 2, squeeze=False)
    for row, (delta, sims) in zip(axes, runs.items()):
        for name, s in sims.items():
            label = name + ("" if s.success else " (IDAS stopped)")
            row[0].plot(s["x"], s["y"], color=COLOURS[name], label=label)
            row[1].plot(s.t, np.degrees(s.course_angle), color=COLOURS[name], label=label)
        row[0].set(xlabel="x [m]", ylabel="y [m]", aspect="equal",
                   title=f"same input: steer ramped to {delta:.2f} rad, held")
        row[1].set(xlabel="t [s]", ylabel="course angle chi [deg]")
        row[1].axhline(180, color="grey", linewidth=0.8, linestyle=":")
        for ax in row:
            ax.grid(True, alpha=0.3)
            ax.legend()
    fig.savefig(path, dpi=120)


def plot_optimal(results: dict, path: Path) -> None:
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 4), layout="constrained")
    ax0, ax1 = fig.subplots(1, 2)
    for name, r in results.items():
        if not r.trajectory:
            continue
        label = f"{name}: R_eff {r.effective_radius:.3f} m"
        ax0.plot(r.trajectory["x"], r.trajectory["y"], color=COLOURS[name], label=label)
        ax1.plot(r.trajectory["t"], np.degrees(r.course_angle), color=COLOURS[name], label=name)
    ax0.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="minimum-time U-turns")
    ax1.set(xlabel="t [s]", ylabel="course angle chi [deg]")
    for ax in (ax0, ax1):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.savefig(path, dpi=120)


# --- main -------------------------------------------------------------------------------------

def _json(value):
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "paper_out", help="output directory")
    parser.add_argument("-N", "--intervals", type=int, default=None,
                        help="collocation intervals of the optimal turns (default: the YAML's)")
    args = parser.parse_args(argv)
    if args.intervals is not None and args.intervals < 2:
        parser.error(f"-N: must be an integer >= 2, got {args.intervals}")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        parser.error(f"--out: cannot create {args.out} ({exc.strerror})")
    problem = uo.load_problem()
    slip, V = slip_limit(problem), problem.manoeuvre.speed
    front_biased = uo.override(problem, {"vehicle.load_transfer_front": 0.6})

    runs = {d: fixed_input(problem, d) for d in FIXED_INPUTS}
    results, checks = optimal(problem, args.intervals)
    summary = {
        "arithmetic": arithmetic(problem),
        "fixed_input": {f"{d:.2f}": {m: summarise(s, slip, V) for m, s in sims.items()}
                        for d, sims in runs.items()},
        "fixed_input_lambda_f_0.6": {
            f"{d:.2f}": {m: summarise(s, slip, V) for m, s in fixed_input(front_biased, d).items()}
            for d in FIXED_INPUTS},
        "optimal": {m: {"effective_radius": r.effective_radius, "final_time": r.final_time,
                        "max_lateral_acceleration_g": r.max_lateral_acceleration / G,
                        "steady_state_radius": r.steady_state_radius, "success": r.success,
                        "verification": checks[m].as_dict()} for m, r in results.items()},
        "radius_ratio": uo.radius_ratio(results),
    }
    (args.out / "paper.json").write_text(json.dumps(_json(summary), indent=2) + "\n")
    plot_fixed(runs, args.out / "fixed_input.png")
    plot_optimal(results, args.out / "optimal_turns.png")
    a = summary["arithmetic"]
    print(f"implied h/t: front {a['implied_h_over_t'][0]:.4f}, rear {a['implied_h_over_t'][1]:.4f}")
    print("transfer per wheel at 1.2 g [N]: paper-implied "
          f"{a['paper']['transfer_per_wheel'][0]:.1f}/{a['paper']['transfer_per_wheel'][1]:.1f}, "
          f"ours {a['ours']['transfer_per_wheel'][0]:.1f}/{a['ours']['transfer_per_wheel'][1]:.1f}")
    for d, row in summary["fixed_input"].items():
        print(f"fixed input {d} rad: chi(end) bicycle {row['bicycle']['chi_end']:.3f}, "
              f"four_wheel {row['four_wheel']['chi_end']:.3f} rad")
    print(f"optimal R_eff: bicycle {results['bicycle'].effective_radius:.4f} m, four_wheel "
          f"{results['four_wheel'].effective_radius:.4f} m; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
