"""Collocation nodes and the C, D, B coefficients of one interval (tau in [0, 1]).

With the Lagrange basis l_j on tau = (0, tau_1, ..., tau_d):
C[j, k] = l_j'(tau_k) (derivative at collocation point k, k = 1..d),
D[j] = l_j(1) (state at the interval end), B[j] = integral_0^1 l_j (quadrature weights).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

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
    for j, l_j in enumerate(basis(tau)):
        D[j] = l_j(1.0)
        C[j, :] = np.polyder(l_j)(tau)
        B[j] = np.polyint(l_j)(1.0)
    return Collocation(scheme, degree, tau, C, D, B)


def lagrange(nodes: np.ndarray, tau: np.ndarray, derivative: bool = False) -> np.ndarray:
    """The Lagrange basis l_j of ``nodes`` (or dl_j/dtau) at the points ``tau``.

    Returns (len(tau), len(nodes)): row i holds every l_j at tau[i], so
    ``lagrange(c.tau, tau) @ X`` evaluates the interval polynomial through the node values X
    (d + 1, n) of a :class:`Collocation` ``c``.
    """
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    return np.column_stack([(np.polyder(l_j) if derivative else l_j)(tau)
                            for l_j in basis(nodes)])


def basis(nodes: np.ndarray) -> tuple[np.poly1d, ...]:
    """The Lagrange polynomials l_j of ``nodes`` (l_j(nodes[r]) = 1 if j == r else 0); built
    once per set of nodes (every interval, sample and re-integration asks for the same few)."""
    return _basis(tuple(float(x) for x in np.asarray(nodes, dtype=float)))


@lru_cache(maxsize=64)
def _basis(nodes: tuple[float, ...]) -> tuple[np.poly1d, ...]:
    out = []
    for j, node in enumerate(nodes):
        l_j = np.poly1d([1.0])
        for r, other in enumerate(nodes):
            if r != j:
                l_j *= np.poly1d([1.0, -other]) / (node - other)
        out.append(l_j)
    return tuple(out)
