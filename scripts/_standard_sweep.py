"""What the standard sweep scripts share: their command line and the run -> figure pipeline.

Not a script of its own; ``sweep_mass.py`` and ``sweep_cg_height.py`` each name one axis.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # MUMPS threads only oversubscribe small NLPs

import uturn_ocp as uo  # noqa: E402
from uturn_ocp.report import sweep_plots  # noqa: E402
from uturn_ocp.solve import strategies  # noqa: E402


def main(key: str, start: float, stop: float, count: int, doc: str, argv=None) -> int:
    """Sweep ``key`` from ``start`` to ``stop`` on the bundled NVF car for both models,
    write DIR/sweep.csv, DIR/sweep.json and the figure, and print where they are."""
    parser = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    parser.add_argument("--count", type=int, default=count, help=f"points (default {count})")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, default=Path("sweeps") / key.rsplit(".", 1)[-1],
                        help="output directory (default sweeps/<quantity>)")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    parser.add_argument("--starts", type=int, default=strategies.DEFAULT_STARTS,
                        help="start points of the cold solve at every design (default "
                        f"{strategies.DEFAULT_STARTS}: the circle, the exit start and the free exit)")
    args = parser.parse_args(argv)
    axis = uo.Axis.linspace(key, start, stop, args.count)
    result = uo.run_sweep(uo.load_problem(), [axis], out=args.out, workers=args.workers,
                          resume=args.resume, starts=args.starts, source=str(uo.default_path()))
    for path in sweep_plots.write_all(result, args.out):
        print(f"wrote {path}")
    print(f"{len(result.rows)} solves in {args.out / 'sweep.csv'}, {len(result.failed)} failed, "
          f"{result.wall_time:.1f} s")
    return 130 if result.interrupted else 1 if result.failed else 0
