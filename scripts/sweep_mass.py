"""Mass sweep of the bundled NVF car, 300-500 kg: R_eff of both models and their ratio.

Run:  python scripts/sweep_mass.py [--count 21] [--workers 2] [--out sweeps/mass]
Writes sweep.csv, sweep.json and sweep_radius.png (see docs/sweeps.md).
"""
from _standard_sweep import main

if __name__ == "__main__":
    raise SystemExit(main("vehicle.mass", 300.0, 500.0, 21, __doc__))
