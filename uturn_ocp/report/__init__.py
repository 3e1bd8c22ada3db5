"""What the user reads: tables (``tables``), files (``exports``) and figures (``plots``,
``sweep_plots``; matplotlib is imported only by the plotting modules); a ``.tir`` tyre's
summary (``tyres``) and curves (``tyre_plots``)."""
from ..models import WHEELS
from .exports import report, trajectory_csv, write_convergence, write_solve
from .tables import (convergence_table, disagreements, extras_table, sensitivity_table,
                     solve_table, warnings)

COLUMNS = {
    "t": ("x", "y", "psi", "beta", "r", "delta", "delta_rate", "ay",
          *(f"{q}_{w}" for q in ("Fz", "Fy", "D") for w in WHEELS)),
    "s": ("s", "n", "xi", "V", "t", "ay", *(f"Fz_{w}" for w in WHEELS)),
}
"""The trajectory columns every table and figure reads of a model, by the independent variable
of its manoeuvres (time for the U-turn, distance for free speed): a model must provide them
(its states, controls, algebraics or outputs; tests/test_architecture.py). Other columns are
read where a model has them (per-tyre grip use, the drive and brake forces)."""


def missing_columns(model, variable: str) -> list[str]:
    """The columns of COLUMNS[variable] that ``model`` (a VehicleModel) does not provide."""
    have = set(model.x.names + model.u.names + model.z.names + model.y.names)
    return [c for c in COLUMNS[variable] if c not in have and c != variable]


__all__ = ["COLUMNS", "missing_columns", "report", "trajectory_csv", "write_convergence", "write_solve",
           "convergence_table", "disagreements", "extras_table", "sensitivity_table",
           "solve_table", "warnings"]
