"""Road data per collocation point: what a model or a manoeuvre reads of the road.

A parameter entry with ``Entry.road`` set (the road's ``curvature``, ...) is not one value
per problem but one per point along the horizon. The transcription gives it as data: the
NLP parameter vector holds its value at every collocation point (a block
``<name>_points``, interval after interval), evaluated from the manoeuvre's road
(``manoeuvre.road(problem).data(quantity, s)``) where the mesh puts the points, so any road
runs through the same model and the same NLP, and a new road, a new design or a re-mesh at
the same N re-solves without a rebuild. Between the collocation points of an interval
(nodes, the fine grids of the checks, the re-integration) the data is the interval's
polynomial through its points' values: exact for a road that is constant on the interval
(the bundled roads, whose meshes put nodes where the curvature jumps), and of the
collocation's own order on a smooth one.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..models.layout import Entry, Layout
from .collocation import basis, lagrange

NUDGE = 1e-9
"""A point is evaluated this fraction of its interval inside it [-]: a point on a node
(Radau's last) takes its own interval's side of a jump in the road, whatever the round-off
in the node's distance."""


def entries(ocp) -> tuple[Entry, ...]:
    """The road entries the OCP reads (the model's parameters, then the manoeuvre's), each
    name once."""
    found: dict[str, Entry] = {}
    for e in tuple(ocp.model.p) + tuple(ocp.parameters):
        if e.road is not None:
            found.setdefault(e.name, e)
    return tuple(found.values())


def block(entry: Entry) -> str:
    """The name of ``entry``'s block in the NLP's parameter vector."""
    return f"{entry.name}_points"


def layout(ocp, intervals: int, degree: int) -> Layout:
    """The parameter blocks of the road data: N d values per road entry."""
    return Layout(tuple(
        Entry(block(e), e.unit, f"{e.description}: at every collocation point, interval after "
              "interval", size=intervals * degree) for e in entries(ocp)))


def distances(length: float, fractions: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """(N, d) where the collocation points ``tau`` (d,) of every interval lie on a horizon of
    ``length`` with interval ``fractions`` (N,), each NUDGE inside its interval."""
    f = np.asarray(fractions, float)
    start = length * np.r_[0.0, np.cumsum(f)[:-1]]
    local = np.asarray(tau, float) * (1 - 2 * NUDGE) + NUDGE
    return start[:, None] + length * f[:, None] * local[None, :]


def values(ocp, problem, length: float, fractions: np.ndarray, tau: np.ndarray) -> dict:
    """``{block: (N d,)}``: every road entry at every collocation point of the mesh."""
    found = entries(ocp)
    if not found:
        return {}
    if ocp.horizon.free:
        raise ValueError(f"road data {[e.name for e in found]} need a fixed horizon along the "
                         "road (distance the independent variable)")
    road = ocp.manoeuvre.road(problem)
    s = distances(length, fractions, tau)
    return {block(e): np.asarray(road.data(e.road, s), float).ravel() for e in found}


def per_interval(q: dict, ocp, degree: int, intervals: int) -> list:
    """The road data as CasADi matrices with one column per interval: (d, N) per road entry,
    point after point (``q``: the parameter vector's symbols by name)."""
    return [ca.reshape(q[block(e)], degree, intervals) for e in entries(ocp)]


def at_points(data, ocp, degree: int) -> list[dict]:
    """``[{name: value}]`` per collocation point of one interval from its column ``data``
    (n d,) of :func:`per_interval`."""
    found = entries(ocp)
    return [{e.name: data[i * degree + j] for i, e in enumerate(found)} for j in range(degree)]


@lru_cache(maxsize=64)
def _weights_at(colloc_tau: tuple, tau: float) -> np.ndarray:
    """The Lagrange basis of the collocation points at one local time (the same few for every
    node of a build)."""
    return lagrange(np.asarray(colloc_tau, float), np.array([tau]))[0]


def between(data, ocp, degree: int, colloc_tau: np.ndarray, tau: float) -> dict:
    """``{name: value}`` at local time ``tau`` of an interval (its node ends, tau 0 or 1): the
    interval's polynomial through its collocation points' values ``data``."""
    weights = _weights_at(tuple(float(t) for t in colloc_tau), float(tau))
    return {e.name: sum(float(weights[j]) * data[i * degree + j] for j in range(degree))
            for i, e in enumerate(entries(ocp))}


def interpolated(colloc_tau: np.ndarray, points: np.ndarray, k, tau) -> np.ndarray:
    """(n,): values at the collocation points ``points`` (N, d), at local times ``tau`` (n,)
    of intervals ``k`` (n,), on each interval's polynomial through its points."""
    weights = lagrange(np.asarray(colloc_tau, float), np.asarray(tau, float))  # (n, d)
    return np.einsum("nd,nd->n", weights, np.asarray(points, float)[np.asarray(k, int)])


def sampled(ocp, P_values: dict, degree: int, colloc_tau: np.ndarray, k: np.ndarray,
            tau: np.ndarray) -> dict:
    """``{name: (n,)}``: every road entry at local times ``tau`` (n,) of intervals ``k`` (n,),
    from the numeric blocks in ``P_values`` (by name)."""
    return {e.name: interpolated(colloc_tau, np.asarray(P_values[block(e)], float).reshape(
        -1, degree), k, tau) for e in entries(ocp)}


def basis_at(colloc_tau: np.ndarray, tau) -> list:
    """The Lagrange basis of the collocation points at a symbolic local time ``tau`` (for
    the re-integration's DAE), Horner's scheme on each basis polynomial's coefficients."""
    out = []
    for poly in basis(np.asarray(colloc_tau, float)):
        value = 0 * tau
        for c in poly.coeffs:
            value = value * tau + float(c)
        out.append(value)
    return out
