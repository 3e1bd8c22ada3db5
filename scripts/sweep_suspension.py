"""What a team asks of its suspension, on the bundled NVF car with roll (problems/nvf_roll.yaml):
three sweeps, each solved for the three models (bicycle, quasi-static four-wheel, four-wheel
with roll), printed as Markdown tables of T and R_eff (docs/suspension.md):

- **front roll-stiffness share** K_f / (K_f + K_r) at the bundled total K, set through the
  anti-roll bars (each bar K_bi = share_i K - k_wi t_i^2 / 2 >= 0, so the share runs between
  the springs' own shares);
- **roll damping**, both dampers scaled together (damping ratio in roll zeta from 0.2 to 1.4);
- **roll-centre height**, front and rear moved together (the front at 0 to 0.12 m, the rear
  0.02 m above it).

The quasi-static model follows each design's steady split (``suspension.front_share``), so the
gap between it and the roll model is the timing (and the roll's CG shift) alone.

Run:  python scripts/sweep_suspension.py [--count 7] [--problem problems/nvf_roll.yaml]
      (the hairpin: --problem problems/nvf_roll_hairpin.yaml; T only)
"""
from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import uturn_ocp as uo  # noqa: E402
from uturn_ocp import workflows  # noqa: E402
from uturn_ocp.models.suspension import roll_damping, roll_steady, roll_stiffness, sprung_mass, values  # noqa: E402
from uturn_ocp.models.blocks import G  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
KEY = "vehicle.suspension."
STARTS = 10
"""Start points per design: with the default three the roll model misses the countersteer
branch at some designs (zeta = 0.4: 2.6569 s against 2.6210 s with ten)."""


def share_designs(problem, count: int) -> list[tuple[float, dict]]:
    """(front share, overrides) at the bundled total roll stiffness."""
    q = values(problem)
    K = sum(roll_stiffness(q))
    springs = (q["k_wf"] * q["tf"] ** 2 / 2, q["k_wr"] * q["tr"] ** 2 / 2)
    low, high = springs[0] / K, 1 - springs[1] / K
    out = []
    for i in range(count):
        share = low + (high - low) * i / (count - 1)
        out.append((share, {KEY + "anti_roll_front": max(share * K - springs[0], 0.0),
                            KEY + "anti_roll_rear": max((1 - share) * K - springs[1], 0.0)}))
    return out


def damping_designs(problem, count: int) -> list[tuple[float, dict]]:
    """(roll damping ratio, overrides): both dampers scaled by one factor."""
    q = values(problem)
    m_s, _, h_s, h_ra = sprung_mass(q)
    arm = h_s - h_ra
    stiffness = sum(roll_stiffness(q)) - m_s * G * arm
    inertia = q["Ixs"] + m_s * arm ** 2
    zeta0 = sum(roll_damping(q)) / (2 * math.sqrt(stiffness * inertia))
    s = problem.vehicle.suspension
    out = []
    for i in range(count):
        zeta = 0.2 + 1.2 * i / (count - 1)
        out.append((zeta, {KEY + "damping_front": s.damping_front * zeta / zeta0,
                           KEY + "damping_rear": s.damping_rear * zeta / zeta0}))
    return out


def roll_centre_designs(problem, count: int) -> list[tuple[float, dict]]:
    """(front roll-centre height, overrides), the rear 0.02 m above it."""
    out = []
    for i in range(count):
        h = 0.12 * i / (count - 1)
        out.append((h, {KEY + "roll_centre_front": h, KEY + "roll_centre_rear": h + 0.02}))
    return out


SWEEPS = (("front roll-stiffness share K_f/K [-]", share_designs),
          ("roll damping ratio zeta [-]", damping_designs),
          ("front roll-centre height h_rcf [m] (rear +0.02 m)", roll_centre_designs))


def table(problem, label: str, designs) -> str:
    """The Markdown table of one sweep: T of each model and, for the U-turn, R_eff."""
    models = workflows.default_models(problem)
    radius = problem.manoeuvre.type == "uturn"  # free speed: no R_eff
    metric = "final_time"
    lines = [f"| {label} | lambda_f | " + " | ".join(f"T {m} [s]" for m in models)
             + (" | " + " | ".join(f"R_eff {m} [m]" for m in models) if radius else "") + " |",
             "|" + "---|" * (2 + (2 if radius else 1) * len(models))]
    for value, overrides in designs:
        case = uo.override(problem, overrides)
        results = uo.solve_models(case, starts=STARTS)
        lam = roll_steady(values(case))[1]
        cells = [f"{getattr(results[m], metric):.4f}" if results[m].success else "failed"
                 for m in models]
        cells += [f"{results[m].effective_radius:.4f}" if results[m].success else "failed"
                  for m in models] if radius else []
        lines.append(f"| {value:.3f} | {lam:.3f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("--count", type=int, default=7, help="designs per sweep (default 7)")
    parser.add_argument("--problem", type=Path, default=ROOT / "problems" / "nvf_roll.yaml")
    args = parser.parse_args(argv)
    problem = uo.load_problem(args.problem)
    for label, designs in SWEEPS:
        start = time.perf_counter()
        print(table(problem, label, designs(problem, args.count)))
        print(f"\n({time.perf_counter() - start:.0f} s)\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
