"""The states a transcription integrates by quadrature (``DirectCollocation.quadrature``,
:func:`.interval.interval_function`): their values at the collocation points, whose entries
of w are placeholders, and the derivatives of those values for the sensitivities.

At collocation point j of interval k such a state is x_kj = x_k + h_k sum_l A_jl f_l, the
quadrature of the other states' derivatives f_l at the interval's points (A the
``interval.integration_matrix``): a function of w and P, which :func:`points` evaluates and
:func:`gradient` differentiates.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .interval import mapped_inputs


def points(tr, w: np.ndarray, P: np.ndarray) -> np.ndarray:
    """The scaled quadrature states at the collocation points, (N, d, nq)."""
    values = np.asarray(_function(tr)(np.asarray(w, float), np.asarray(P, float)))
    return values.reshape(tr.intervals, tr.method.degree, len(tr.quadrature_states))


def placeholders(tr) -> np.ndarray:
    """Indices in w of the placeholders, in the order of :func:`points` (N, d, nq)."""
    return tr.index["Xc"][..., list(tr.quadrature_states)]


def gradient(tr, rows: np.ndarray, weights: np.ndarray, w: np.ndarray,
             P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(dy/dw, dy/dP) of y = sum_r weights[r] * w[rows[r]] where ``rows`` are placeholders:
    the weights carried through the quadrature to the variables and parameters it reads."""
    held = placeholders(tr).ravel()
    where = np.full(tr.lbw.size, -1)
    where[held] = np.arange(held.size)
    position = where[np.asarray(rows)]
    if np.any(position < 0):
        raise ValueError("rows must be placeholders of quadrature states")
    seed = np.zeros(held.size)
    np.add.at(seed, position, weights)
    dw, dP = _jacobians(tr)(np.asarray(w, float), np.asarray(P, float))
    return (np.asarray(ca.mtimes(seed.reshape(1, -1), dw)).ravel(),
            np.asarray(ca.mtimes(seed.reshape(1, -1), dP)).ravel())


def _function(tr) -> ca.Function:
    """(w, P) -> the scaled quadrature states at every collocation point, flat in the order
    of :func:`points`; built on first use and kept with the transcription."""
    if "_quadrature" not in tr.__dict__:
        w, P = tr.nlp["x"], tr.nlp["p"]
        inputs = mapped_inputs(w, P, tr.index, tr.ocp, tr.interval_data(P))
        del inputs["X1"]
        Xq = tr.quadrature.map(tr.intervals, "serial")(**inputs)["Xq"]
        tr.__dict__["_quadrature"] = ca.Function("quadrature_points", [w, P], [ca.vec(Xq)])
    return tr.__dict__["_quadrature"]


def _jacobians(tr) -> ca.Function:
    """(w, P) -> (d points / dw, d points / dP), built on first use."""
    if "_quadrature_jacobians" not in tr.__dict__:
        w, P = tr.nlp["x"], tr.nlp["p"]
        out = _function(tr)(w, P)
        tr.__dict__["_quadrature_jacobians"] = ca.Function(
            "quadrature_jacobians", [w, P], [ca.jacobian(out, w), ca.jacobian(out, P)])
    return tr.__dict__["_quadrature_jacobians"]
