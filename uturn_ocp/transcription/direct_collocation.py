"""Direct collocation as a method object: ``DirectCollocation(...).transcribe(ocp)`` -> the
parametric NLP of any model over any manoeuvre (a :class:`~.transcription.Transcription`),
its start point and its named unpack.

Knows nothing of YAML files or IPOPT. The NLP is built once per :class:`~.structure.Structure`;
every number that may change between solves (the model's and the manoeuvre's parameters, the
variable scales and the mesh) is an NLP parameter, laid out by name in
:attr:`Transcription.P` (:func:`parameter_layout`), so a new design re-solves without
rebuilding.

Decision vector w: the scaled horizon T~ (free horizon), the scaled globals, the states X at
the N + 1 interval boundaries, the states Xc at the d collocation points of each interval,
the controls U (constant on an interval) and the algebraics Z at the collocation points;
x = s * x~ with the scale of each variable (``Ocp.scaled_by``). Constraints, per interval and
collocation point: the collocation equations, the algebraic equations, the model's path
limits and the manoeuvre's path constraints; then continuity; then the terminal and the
mesh-node constraints. The intervals' rows come from one interval Function
(:func:`~.interval.interval_function`) mapped over the N intervals: the same SX NLP as a loop
over them, built in a fifth of the time.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..models.layout import Entry, Layout
from ..ocp.base import Ocp
from . import road_data
from .collocation import coefficients
from .interval import _columns, interval_function, mapped_inputs
from .transcription import Transcription


@dataclass(frozen=True)
class DirectCollocation:
    """Collocation of ``degree`` points per interval (``scheme`` radau or legendre) on
    ``intervals`` intervals whose lengths are NLP parameters (fractions of the horizon);
    ``quadrature``: the states nothing reads integrated by quadrature
    (:func:`~.interval.interval_function`)."""

    scheme: str = "radau"
    degree: int = 4
    intervals: int = 40
    quadrature: bool = False

    def transcribe(self, ocp: Ocp) -> "Transcription":
        return _transcribe(self, ocp)


def parameter_layout(ocp: Ocp, intervals: int, degree: int) -> Layout:
    """P = [model parameters, manoeuvre parameters, variable scales, mesh fractions, road data
    per collocation point]: a re-mesh with the same N re-solves without a rebuild."""
    scales = Layout(tuple(Entry(name, description="variable scale") for name in ocp.scale_names))
    own = Layout(tuple(e for e in tuple(ocp.model.p) + tuple(ocp.parameters) if e.road is None))
    return own + scales + Layout.of(
        Entry("mesh_fractions", "-", "interval lengths as fractions of the horizon",
              size=intervals)) + road_data.layout(ocp, intervals, degree)


def _transcribe(method: DirectCollocation, ocp: Ocp) -> Transcription:
    model = ocp.model
    colloc = coefficients(method.degree, method.scheme)
    N, d = method.intervals, method.degree
    nx, nu, nz = model.x.size, model.u.size, model.z.size
    P_layout = parameter_layout(ocp, N, d)
    P, q = P_layout.symbols("P")
    s_x = ca.vertcat(*[q[n] for n in ocp.scaled_by(model.x)])

    # decision-vector layout
    counter = iter(range(10 ** 9))

    def take(*shape):
        return np.fromiter((next(counter) for _ in range(int(np.prod(shape)))), int).reshape(shape)

    index = {"T": take(1)} if ocp.horizon.free else {}
    for g in ocp.globals.names:
        if g in ("T", "X", "Xc", "U", "Z"):
            raise ValueError(f"global variable name {g!r} is reserved")
        index[g] = take(1)
    index["X"] = take(N + 1, nx)
    index["Xc"] = take(N, d, nx)
    index["U"] = take(N, nu)
    index["Z"] = take(N, d, nz)
    n_w = next(counter)
    w = ca.SX.sym("w", n_w)
    lbw, ubw = np.full(n_w, -np.inf), np.full(n_w, np.inf)

    if ocp.horizon.free:
        T_scaled = w[index["T"][0]]
        lbw[index["T"]], ubw[index["T"]] = ocp.horizon.lower, ocp.horizon.upper
    else:
        T_scaled = None
    globals_ = {g: w[index[g][0]] for g in ocp.globals.names}

    def X_of(i):
        return w[i.tolist()] * s_x

    # simple bounds: a limited variable within [-1, 1] of its limit; the manoeuvre's signs
    for layout, blocks in ((model.x, ("X", "Xc")), (model.u, ("U",)), (model.z, ("Z",))):
        for e in layout:
            i = layout.index(e.name)
            for block in blocks:
                if e.limit is not None:
                    lbw[index[block][..., i]], ubw[index[block][..., i]] = -1, 1
                if e.name in ocp.signs:
                    lo, hi = ocp.signs[e.name]
                    lbw[index[block][..., i]] = np.maximum(lbw[index[block][..., i]], lo)
                    ubw[index[block][..., i]] = np.minimum(ubw[index[block][..., i]], hi)
    # a quadrature state's collocation-point entries are placeholders no row depends on
    # (interval.interval_function): fixed, so that IPOPT removes them from its KKT system
    # (fixed_variable_treatment make_parameter); Transcription.nodes gives their values
    interval = interval_function(method, ocp, colloc, P_layout)
    for k in interval.quadrature_states:
        lbw[index["Xc"][..., k]] = ubw[index["Xc"][..., k]] = 0.0
    for node, values in ((0, ocp.initial), (N, ocp.final)):
        for name in values:
            lbw[index["X"][node, model.x.index(name)]] = 0
            ubw[index["X"][node, model.x.index(name)]] = 0

    # every interval through ONE interval Function, mapped over the N intervals: evaluated on
    # the SX symbols of w and P, the map inlines into the same SX NLP (same variables, rows and
    # values) as a loop over the intervals, in a fraction of the Python graph-building time
    road = road_data.per_interval(q, ocp, d, N)  # (d, N) per road entry
    out = interval.function.map(N, "serial")(**mapped_inputs(
        w, P, index, ocp, ca.vertcat(q["mesh_fractions"].T, *road)))
    g_k, effort_k = out["g"], out["effort"]
    g, lbg, ubg = [ca.vec(g_k)], [np.tile(interval.lower, N)], [np.tile(interval.upper, N)]

    def add(constraints) -> int:
        count = 0
        for expr, lo, hi in constraints:
            g.append(expr)
            n = expr.numel()
            lbg.append(np.broadcast_to(lo, n))
            ubg.append(np.broadcast_to(hi, n))
            count += n
        return count

    def at_node(k: int) -> dict:
        """The parameters at node k, the road data on the polynomial of the interval that
        ends there (the first interval's at the first node)."""
        if not road:
            return q
        k_int, tau = (k - 1, 1.0) if k > 0 else (0, 0.0)
        column = ca.vertcat(*[block[:, k_int] for block in road])
        return {**q, **road_data.between(column, ocp, d, colloc.tau[1:], tau)}

    row_counts = {"interval": interval.function.size1_out(0),
                  "terminal": add(ocp.terminal(model.x.split(X_of(index["X"][N])), globals_,
                                               at_node(N))),
                  "initial": add(ocp.initial_constraints(model.x.split(X_of(index["X"][0])),
                                                         globals_, at_node(0)))}
    row_counts["node"] = [add(ocp.nodes(model.x.split(X_of(index["X"][k])), globals_,
                                        at_node(k)))
                          for k in range(N + 1)][0]

    mayer = objective = ocp.objective(T_scaled, globals_)
    if ocp.control_weight:
        # weighted by interval length: the time-mean of the squared scaled controls, any mesh
        objective = objective + ocp.control_weight * ca.sum2(effort_k)
    U = _columns(w, index["U"])
    jumps = control_jumps(U[:, :N - 1], U[:, 1:])
    if ocp.jump_weight:
        objective = objective + ocp.jump_weight * jumps
    nlp = {"x": w, "p": P, "f": objective, "g": ca.vertcat(*g)}
    return Transcription(ocp, method, colloc, P_layout, index, nlp, lbw, ubw,
                         np.concatenate(lbg).astype(float), np.concatenate(ubg).astype(float),
                         interval.function, ca.SX(mayer), row_counts, ca.SX(jumps),
                         interval.quadrature, interval.quadrature_states)


def control_jumps(before: ca.SX, after: ca.SX) -> ca.SX:
    """The sum of the squared jumps of the scaled controls from the intervals ``before`` to
    the intervals ``after`` (one column per interval, the same count), weighed by
    ``Ocp.jump_weight`` in the objective."""
    return ca.sumsqr(after - before)
