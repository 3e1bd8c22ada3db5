"""Write the bundled example road, ``uturn_ocp/problems/nvf_segment.csv``: an FS-like open
segment of straights and arcs (a left 90 deg, a right 135 deg, a left 45 deg; radii 6-10 m;
4 m wide), sampled every 0.5 m and at every piece's ends, in the CSV layout the road-file
manoeuvre reads (x_m, y_m, w_tr_right_m, w_tr_left_m).

    python scripts/make_segment.py [OUT.csv]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from uturn_ocp.models.centre_line import CentreLine

PIECES = [(10.0, 0.0), (6.0 * math.pi / 2, 1 / 6.0), (6.0, 0.0),
          (8.0 * 3 * math.pi / 4, -1 / 8.0), (8.0, 0.0), (10.0 * math.pi / 4, 1 / 10.0),
          (10.0, 0.0)]
"""(length [m], curvature [1/m]) of each piece, left turns positive."""
WIDTH = 4.0
"""Road width [m], the centre line in its middle."""
STEP = 0.5
"""Largest distance between two points [m]."""


def points() -> np.ndarray:
    ends = np.r_[0.0, np.cumsum([length for length, _ in PIECES])]
    line = CentreLine(ends, np.array([k for _, k in PIECES]), 0.0, 0.0, 0.0,
                      np.full(ends.size, WIDTH / 2), np.full(ends.size, WIDTH / 2))
    s = np.unique(np.concatenate([np.linspace(a, b, max(int(math.ceil((b - a) / STEP)), 1) + 1)
                                  for a, b in zip(ends[:-1], ends[1:])]))
    x, y = line.xy(s, 0 * s)
    return np.column_stack([x, y, np.full(s.size, WIDTH / 2), np.full(s.size, WIDTH / 2)])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path,
                        default=Path(__file__).resolve().parents[1] / "uturn_ocp" / "problems"
                        / "nvf_segment.csv", help="the CSV to write (default: the bundled one)")
    out = parser.parse_args(argv).out
    rows = ["# x_m,y_m,w_tr_right_m,w_tr_left_m"]
    rows += [",".join(f"{v:.9f}" for v in p) for p in points()]
    out.write_text("\n".join(rows) + "\n")
    print(f"wrote {out} ({len(rows) - 1} points)")


if __name__ == "__main__":
    main()
