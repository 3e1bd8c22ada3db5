"""Collocation nodes and the C, D, B coefficients of one interval (tau in [0, 1]).

With the Lagrange basis l_j on tau = (0, tau_1, ..., tau_d):
C[j, k] = l_j'(tau_k) (derivative at collocation point k, k = 1..d),
D[j] = l_j(1) (state at the interval end), B[j] = integral_0^1 l_j (quadrature weights).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Collocation:
    scheme: str
    degree: int
    tau: np.ndarray   # (d + 1,) with tau[0] = 0
    C: np.ndarray     # (d + 1, d + 1); column 0 unused
    D: np.ndarray     # (d + 1,)
    B: np.ndarray     # (d + 1,)


def coefficients(degree: int, scheme: str = "radau") -> Collocation:
    if scheme not in ("radau", "legendre"):
        raise ValueError(f"scheme must be 'radau' or 'legendre', got {scheme!r}")
    tau = np.append(0.0, ca.collocation_points(degree, scheme))
    n = degree + 1
    C, D, B = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    for j in range(n):
        basis = np.poly1d([1.0])
        for r in range(n):
            if r != j:
                basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = basis(1.0)
        derivative = np.polyder(basis)
        C[j, :] = derivative(tau)
        B[j] = np.polyint(basis)(1.0)
    return Collocation(scheme, degree, tau, C, D, B)
