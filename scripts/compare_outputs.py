"""Record the command line's outputs on the bundled problems, or compare two recordings.

    OMP_NUM_THREADS=1 python scripts/compare_outputs.py record DIR
    python scripts/compare_outputs.py compare BEFORE_DIR AFTER_DIR [--rtol 1e-7]

``record`` runs, through ``python -m uturn_ocp`` (so any version of the package with the same
command line can be recorded): for each bundled problem ``solve --json``, ``solve --starts 3
--json`` and ``solve --verify --json``; ``solve --out`` of the default problem (its trajectory
CSVs); a 6-point mass sweep (``sweep.csv`` and ``sweep.json``); and a chained and a cold
``convergence --json``. ``compare`` walks every number of two recordings and reports the
largest relative difference per file; a number that differs by more than ``--rtol`` (timings
aside) is a failure and the exit code is 1. IPOPT iteration counts are listed when they
differ (a new variable order may change IPOPT's path, never its optimum) but do not fail;
keys that exist only in the second recording (new outputs) are listed, keys that disappeared
fail.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

PROBLEMS = ("nvf", "nvf_high_cg", "nvf_dugoff_table")
RUNS = {
    "solve": ["--json"],
    "starts3": ["--starts", "3", "--json"],
    "verify": ["--verify", "--json"],
}
TIMING = {"build_time", "solve_time", "total_solve_time", "wall_time"}
"""Keys (JSON) and columns (CSV) that measure this machine, not the result."""
LOOSE = {"iterations"}
"""Keys reported when they differ, never a failure."""
TEXT_OK = {"source", "message"}
"""Keys whose text may differ (paths, wording)."""


def _cli(*args: str, cwd: Path) -> str:
    env = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "uturn_ocp", *args], capture_output=True,
                          text=True, env=env, cwd=cwd)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(args)}: exit {proc.returncode}: {proc.stderr.strip()}")
    return proc.stdout


def record(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    root = Path(__file__).resolve().parents[1]
    for problem in PROBLEMS:
        path = root / "problems" / f"{problem}.yaml"
        for run, args in RUNS.items():
            (out / f"{problem}.{run}.json").write_text(
                _cli("solve", str(path), *args, cwd=out))
            print(f"recorded {problem} {run}")
    _cli("solve", "--out", str(out / "trajectories"), "--json", cwd=out)
    _cli("sweep", "--param", "vehicle.mass=300:500:6", "--out", str(out / "sweep"), cwd=out)
    print("recorded the sweep")
    (out / "convergence.json").write_text(_cli("convergence", "--json", cwd=out))
    (out / "convergence_cold.json").write_text(_cli("convergence", "--cold", "--json", cwd=out))
    print(f"recorded convergence; wrote {out}")


def _files(folder: Path) -> list[Path]:
    return sorted(p.relative_to(folder) for p in folder.rglob("*")
                  if p.suffix in (".json", ".csv"))


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


class Diff:
    def __init__(self, rtol: float):
        self.rtol, self.worst, self.failures, self.loose, self.added = rtol, 0.0, [], [], []

    def value(self, where: str, key: str, a, b) -> None:
        if key in TIMING:
            return
        if isinstance(a, dict) and isinstance(b, dict):
            if set(a) - set(b):
                self.failures.append(f"{where}: keys removed: {sorted(set(a) - set(b))}")
            if set(b) - set(a):  # new outputs are allowed; the old ones must be unchanged
                self.added.append(f"{where}: keys added: {sorted(set(b) - set(a))}")
            for k in set(a) & set(b):
                self.value(f"{where}.{k}", k, a[k], b[k])
            return
        if isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                self.failures.append(f"{where}: lengths {len(a)} != {len(b)}")
            for i, (x, y) in enumerate(zip(a, b)):
                self.value(f"{where}[{i}]", key, x, y)
            return
        x, y = (_number(v) if not isinstance(v, bool) else None for v in (a, b))
        if x is None or y is None:
            if isinstance(a, str) and isinstance(b, str) and a != b and key not in TEXT_OK:
                self.text(where, key, a, b)
            elif a != b and key not in TEXT_OK:
                self.failures.append(f"{where}: {a!r} != {b!r}")
            return
        if key in LOOSE:
            if x != y:
                self.loose.append(f"{where}: {a} -> {b}")
            return
        if math.isnan(x) and math.isnan(y):
            return
        scale = max(abs(x), abs(y))
        rel = abs(x - y) / scale if scale > 0 else 0.0
        self.worst = max(self.worst, rel)
        if rel > self.rtol and abs(x - y) > 1e-12:
            self.failures.append(f"{where}: {x!r} != {y!r} (relative {rel:.2e})")


    def text(self, where: str, key: str, a: str, b: str) -> None:
        """Two texts with numbers in them ('cold:default=2.21;up=2.25'): the same words,
        and each number compared as a number."""
        words_a, words_b = NUMBER.split(a), NUMBER.split(b)
        if words_a != words_b:
            self.failures.append(f"{where}: {a!r} != {b!r}")
            return
        for i, (x, y) in enumerate(zip(NUMBER.findall(a), NUMBER.findall(b))):
            self.value(f"{where}#{i}", key, x, y)


NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
"""A number inside a text."""


def _read(path: Path):
    if path.suffix == ".json":
        return json.loads(path.read_text())
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and {"model", "point"} <= set(rows[0]):  # sweep rows arrive in completion order
        rows.sort(key=lambda r: (r["model"], int(r["point"])))
    return rows


def compare(before: Path, after: Path, rtol: float) -> int:
    names_a, names_b = _files(before), _files(after)
    code = 0
    if names_a != names_b:
        print(f"files differ: {sorted(set(map(str, names_a)) ^ set(map(str, names_b)))}")
        code = 1
    print(f"{'file':<40}{'largest rel. diff':>18}  failures  iterations changed  keys added")
    for name in sorted(set(names_a) & set(names_b)):
        diff = Diff(rtol)
        diff.value(str(name), "", _read(before / name), _read(after / name))
        print(f"{str(name):<40}{diff.worst:>18.2e}  {len(diff.failures):>8}  {len(diff.loose):>6}"
              f"  {len(diff.added):>14}")
        for line in diff.failures[:10] + [f"  (iterations) {s}" for s in diff.loose[:5]] \
                + [f"  (new) {s}" for s in diff.added[:3]]:
            print(f"    {line}")
        code |= bool(diff.failures)
    print("same to", rtol, "relative" if code == 0 else "— DIFFERENCES FOUND")
    return code


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record")
    r.add_argument("out", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    c.add_argument("--rtol", type=float, default=1e-7)
    args = parser.parse_args(argv)
    if args.command == "record":
        record(args.out.resolve())
        return 0
    return compare(args.before, args.after, args.rtol)


if __name__ == "__main__":
    sys.exit(main())
