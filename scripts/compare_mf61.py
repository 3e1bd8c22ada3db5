"""Compare uturn_ocp's MF 6.1 forces (models/tyres/mf61.py) with an implementation we did not
write: TyreDyn (Niek van Rossem, MIT licence, https://github.com/NiekvanRossem/TyreDyn, tag
v0.1.0, commit 4b10d783b3532d70653d8702635624f2e112e0ff). TyreDyn is not on PyPI, so it is
used from a checkout (``--tyredyn DIR``, the folder holding its ``src`` package), and it reads
each ``.tir`` with its own reader.

On a grid of slip angle, slip ratio, load, camber and two pressures it evaluates the pure
lateral and longitudinal forces, the combined forces and the two slip stiffnesses, and
prints the largest relative difference of each, |ours - theirs| / max(|theirs|, 1e-3 F_z)
(the floor, 1 N at 1 kN, only for forces that pass through zero). Exit 1 if any exceeds
``--tol`` (default 1e-6).

``--write CSV`` also stores TyreDyn's values on the grid: tests/test_mf61.py compares with
that file, so the comparison runs where TyreDyn is not installed (CI). Regenerate it with

    python scripts/compare_mf61.py --tyredyn /path/to/TyreDyn \\
        --write tests/data/mf61_tyredyn.csv

Two deliberate differences, outside the grid:
- TyreDyn writes the camber stiffness 4.E30 with (1 - PPY5 dpi); the book, MFeval and the
  TNO manual have (1 + PPY5 dpi). The test tyre has PPY5 = 0, so the grid does not see it.
- we smooth sgn() and |.| (mf61.py docstring), exact for |slip|, |camber| > 2e-3.
"""
from __future__ import annotations

import argparse
import csv
import sys
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uturn_ocp.config.tir import read_tir  # noqa: E402
from uturn_ocp.models.tyres import mf61  # noqa: E402

TIRS = (ROOT / "tests" / "data" / "mf61_all_terms.tir",
        ROOT / "uturn_ocp" / "problems" / "tyres" / "fs_10in.tir")
ALPHA_DEG = (-15.0, -8.0, -3.0, -0.5, 0.5, 3.0, 8.0, 15.0)
KAPPA = (-0.2, -0.05, 0.0, 0.05, 0.2)
FZ = (300.0, 700.0, 1200.0, 2000.0)
GAMMA_DEG = (-3.0, -1.0, 0.0, 1.0, 3.0)
PRESSURE_RATIO = (1.0, 1.2)
QUANTITIES = ("Fy0", "Fx0", "Fx", "Fy", "Kya", "Kxk")
FIELDS = ("tir", "alpha", "kappa", "Fz", "gamma", "pressure") + QUANTITIES


def grid(tir: Path) -> dict[str, np.ndarray]:
    """The grid points of one file (flat arrays, SI)."""
    p = read_tir(tir).coefficients()
    a, k, f, g, r = np.meshgrid(np.radians(ALPHA_DEG), KAPPA, FZ, np.radians(GAMMA_DEG),
                                PRESSURE_RATIO, indexing="ij")
    return {"alpha": a.ravel(), "kappa": k.ravel(), "Fz": f.ravel(), "gamma": g.ravel(),
            "pressure": r.ravel() * p["NOMPRES"]}


def ours(tir: Path, x: dict) -> dict[str, np.ndarray]:
    p = read_tir(tir).coefficients()
    a, k, f, g, P = x["alpha"], x["kappa"], x["Fz"], x["gamma"], x["pressure"]
    Fx, Fy = mf61.combined(a, k, f, g, p, P)
    return {"Fy0": mf61.lateral_pure(a, f, g, p, P), "Fx0": mf61.longitudinal_pure(k, f, g, p, P),
            "Fx": Fx, "Fy": Fy, "Kya": mf61.cornering_stiffness(f, g, p, P),
            "Kxk": mf61.slip_stiffness(f, p, P)}


def theirs(tir: Path, x: dict, checkout: Path) -> dict[str, np.ndarray]:
    """TyreDyn's values, its own .tir reader, its default corrections (alpha* = tan alpha,
    gamma* = sin gamma, lambda* with its LMUV = 0), turn slip off, the wheel speed given so
    that no radius is iterated."""
    sys.path.insert(0, str(checkout))
    sys.modules.setdefault("jedi", types.SimpleNamespace(settings=None))  # an unused import
    from src.initialize_tyre import Tyre  # TyreDyn

    tyre = Tyre(str(tir.resolve()), validate=False, print_status=False, check_limits=False)
    tyre.zeta_default = 1.0  # v0.1.0 sets _zeta_default but its force modules read zeta_default
    a, k, f, g, P = x["alpha"], x["kappa"], x["Fz"], x["gamma"], x["pressure"]
    VX = np.full_like(a, tyre.LONGVL)
    N = VX / tyre.UNLOADED_RADIUS
    kw = dict(FZ=f, N=N, P=P, IA=g, VX=VX)
    Fx, Fy, _ = tyre.find_forces(a, k, f, N=N, P=P, IA=g, VX=VX)
    return {"Fy0": tyre.forces._find_fy_pure(SA=a, **kw),
            "Fx0": tyre.forces._find_fx_pure(SL=k, **kw),
            "Fx": Fx, "Fy": Fy,
            "Kya": tyre.gradient._find_cornering_stiffness(SA=a, SL=0.0 * a, **kw),
            "Kxk": tyre.gradient._find_slip_stiffness(FZ=f, P=P)}


def relative(a: np.ndarray, b: np.ndarray, Fz: np.ndarray, quantity: str) -> np.ndarray:
    floor = 1e-3 * Fz if quantity.startswith("F") else 0.0
    return np.abs(a - b) / np.maximum(np.abs(b), floor)


def write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS)
        w.writeheader()
        for row in rows:
            w.writerow({k: (f"{v:.12g}" if isinstance(v, float) else v) for k, v in row.items()})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tyredyn", type=Path, required=True, help="a TyreDyn v0.1.0 checkout")
    ap.add_argument("--write", type=Path, help="store TyreDyn's values in this CSV")
    ap.add_argument("--tol", type=float, default=1e-6)
    args = ap.parse_args(argv)
    worst, rows = 0.0, []
    for tir in TIRS:
        x = grid(tir)
        mine, ref = ours(tir, x), theirs(tir, x, args.tyredyn)
        print(f"{tir.name}: {x['alpha'].size} points")
        for q in QUANTITIES:
            r = relative(np.asarray(mine[q], float), np.asarray(ref[q], float), x["Fz"], q)
            i = int(np.argmax(r))
            worst = max(worst, float(r[i]))
            print(f"  {q:4s} largest relative difference {r[i]:.2e} at alpha "
                  f"{np.degrees(x['alpha'][i]):.1f} deg, kappa {x['kappa'][i]:.2f}, "
                  f"Fz {x['Fz'][i]:.0f} N, gamma {np.degrees(x['gamma'][i]):.0f} deg, "
                  f"p {x['pressure'][i]:.0f} Pa")
        for i in range(x["alpha"].size):
            rows.append({"tir": tir.name, **{k: float(x[k][i]) for k in x},
                         **{q: float(np.asarray(ref[q], float)[i]) for q in QUANTITIES}})
    if args.write:
        write(args.write, rows)
        print(f"wrote {len(rows)} rows of TyreDyn's values to {args.write}")
    print(f"largest relative difference {worst:.2e} (tolerance {args.tol:g})")
    return 0 if worst <= args.tol else 1


if __name__ == "__main__":
    sys.exit(main())
