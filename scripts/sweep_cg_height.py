"""CG-height sweep of the bundled NVF car, 0.20-0.50 m: R_eff of both models, their ratio,
and where the inner wheels lift.

Run:  python scripts/sweep_cg_height.py [--count 16] [--workers 2] [--out sweeps/cg_height]
Writes sweep.csv, sweep.json and sweep_radius.png (see docs/sweeps.md).
"""
from _standard_sweep import main

if __name__ == "__main__":
    raise SystemExit(main("vehicle.cg_height", 0.20, 0.50, 16, __doc__))
