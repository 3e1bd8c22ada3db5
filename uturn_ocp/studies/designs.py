"""A seeded family of perturbed designs around a base problem: every key of :data:`RANGES`
drawn at once, uniformly, each design validated like a problem file.

``scripts/brute_force.py`` searches each design's best optimum from many starts and writes
``tests/data/brute_force_family.csv``; ``tests/test_optimum.py`` checks the default strategy
against that table on the same family.
"""
from __future__ import annotations

import numpy as np

from ..config.errors import ProblemError
from ..config.loader import override
from ..config.schema import Problem
from .. import ocp

RANGES = {
    "vehicle.mass": (330.0, 480.0),
    "vehicle.cg_height": (0.24, 0.40),
    "vehicle.weight_front": (0.38, 0.50),
    "vehicle.track_front": (1.10, 1.30),
    "vehicle.track_rear": (1.08, 1.28),
    "vehicle.yaw_inertia": (80.0, 140.0),
    "manoeuvre.speed": (8.0, 13.0),
    "tyre.grip.mu_nom": (1.35, 1.80),
    "tyre.grip.k_mu": (-0.30, -0.10),
    "vehicle.max_steer": (0.38, 0.55),
    "vehicle.max_steer_rate": (1.5, 3.0),
}
"""Design key -> (low, high) [SI]: ranges an FS car can have."""


def family(base: Problem, n: int = 20, seed: int = 9) -> list[tuple[str, dict]]:
    """``n`` seeded designs (name, overrides of ``base``); design 0 is ``base`` itself. A draw
    that ``base`` does not validate with is drawn again."""
    rng = np.random.default_rng(seed)
    out = [(f"d00_{base.name}", {})]
    while len(out) < n:
        changes = {k: float(np.round(rng.uniform(*r), 4)) for k, r in RANGES.items()}
        try:
            ocp.check(override(base, changes, "<design family>"), "<design family>")
        except ProblemError:
            continue
        out.append((f"d{len(out):02d}", changes))
    return out
