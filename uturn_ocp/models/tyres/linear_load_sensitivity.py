"""The grip curve D = F_z (mu_nom + k_mu (F_z - F_z,nom) / F_z,nom), Pacejka's PDY1/PDY2."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal

from pydantic import Field

from ...config.errors import ProblemError
from ...config.frozen import _Frozen
from ...config.schema import value_at
from ..blocks import G
from ..layout import Entry
from .base import LOAD_KEYS, GripCurve, key_values


def linear_load_sensitivity(Fz, mu_nom, k_mu, Fz_nom):
    """D = F_z (mu_nom + k_mu (F_z - F_z,nom) / F_z,nom) [N] (Pacejka PDY1/PDY2).

    Concave in F_z for k_mu < 0: a loaded tyre gains grip less than linearly.
    """
    return Fz * (mu_nom + k_mu * (Fz - Fz_nom) / Fz_nom)


class LinearLoadSensitivity(_Frozen):
    """D = F_z (mu_nom + k_mu (F_z - F_z,nom)/F_z,nom), Pacejka's PDY1/PDY2 form."""

    type: Literal["linear_load_sensitivity"]
    mu_nom: Annotated[float, Field(ge=0.01, le=5)] = Field(
        description="mu_nom, peak friction coefficient at F_z,nom [-]")
    k_mu: Annotated[float, Field(ge=-5, le=0)] = Field(
        description="k_mu, load sensitivity of mu per unit relative load [-]; <= 0 (concave D)"
    )
    fz_nom: Annotated[float, Field(ge=10, le=1e5)] = Field(
        description="F_z,nom, nominal tyre load [N]")
    longitudinal_ratio: Annotated[float, Field(gt=0.2, le=3)] = Field(
        default=1.0, description="mu_x / mu_y, longitudinal over lateral grip: the friction "
        "ellipse's D_x = ratio x D(F_z) (free-speed manoeuvres) [-]")


@dataclass(frozen=True)
class LinearLoadSensitivityCurve(GripCurve):
    """:func:`linear_load_sensitivity` with its three coefficients as parameters."""

    name: ClassVar[str] = "linear_load_sensitivity"
    schema: ClassVar[type] = LinearLoadSensitivity

    @property
    def params(self) -> tuple[Entry, ...]:
        return (
            Entry("mu_nom", "-", "peak friction coefficient at F_z,nom",
                  source="tyre.grip.mu_nom"),
            Entry("k_mu", "-", "load sensitivity of mu", source="tyre.grip.k_mu"),
            Entry("fz_nom", "N", "nominal tyre load", source="tyre.grip.fz_nom"))

    def grip(self, Fz, q: dict):
        return linear_load_sensitivity(Fz, q["mu_nom"], q["k_mu"], q["fz_nom"])

    def check(self, problem, fz_max: float, changed: list[str]) -> None:
        """D(F) = F (mu + k (F - F_n)/F_n) > 0 on (0, F_max] iff mu + k (F_max - F_n)/F_n > 0
        (k <= 0 makes D/F non-increasing); each key's bound follows in closed form."""
        grip = problem.tyre.grip
        mu, k, Fn = grip.mu_nom, grip.k_mu, grip.fz_nom
        if linear_load_sensitivity(fz_max, mu, k, Fn) > 0:
            return
        keys = ("tyre.grip.k_mu", "tyre.grip.mu_nom", "tyre.grip.fz_nom") + LOAD_KEYS
        key = next((c for c in changed if c in keys), "tyre.grip.k_mu")
        F_zero = Fn * (1 - mu / k)  # D(F) > 0 below this load (k < 0 here)
        wf, mg = problem.vehicle.weight_front, problem.vehicle.mass * G
        share = F_zero / mg  # the largest share of m g one tyre may carry
        split = (f"between {1 - share:.4g} and {share:.4g}" if share > 0.5 else
                 f"impossible to choose (a 50/50 split still puts {mg / 2:.0f} N on a tyre)")
        bounds = {
            "tyre.grip.k_mu": f"> {-mu * Fn / (fz_max - Fn):.4g}",
            "tyre.grip.mu_nom": f"> {-k * (fz_max - Fn) / Fn:.4g}",
            "tyre.grip.fz_nom": f"> {-k * fz_max / (mu - k):.4g} N",
            "vehicle.mass": f"< {F_zero / (max(wf, 1 - wf) * G):.4g} kg",
            "vehicle.weight_front": split,
        }
        raise ProblemError(key, value_at(problem, key),
                           f"must be {bounds[key]} so that the grip D(F_z) stays positive up "
                           f"to the largest wheel load, {fz_max:.0f} N (with "
                           f"{key_values(problem, keys, key)})")
