"""The continuous optimal-control problem a transcription collocates (no NLP here).

An :class:`Ocp` is a vehicle model on a free or fixed horizon with boundary conditions, path
and terminal constraints and an objective (rockit's ``Ocp``). Every number that may change
between solves is a parameter: the model's, the manoeuvre's own (``parameters``) and the
variable scales (``scale_<name>``, :meth:`Ocp.scale_names`), so one transcription serves every
design. A :class:`Start` is a start point as physical functions of the independent variable.

Variables are scaled, x = scale * x~: a variable with a ``limit`` (models.layout) is scaled by
that parameter and bounded by |x~| <= 1; every other one by its ``scale_<name>`` parameter,
whose value the manoeuvre gives (``scales``) or, for a variable it does not know, the model
declares (``Entry.nominal``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from ..models.base import VehicleModel
from ..models.layout import Layout

Constraints = list
"""A list of ``(expression, lower, upper)``: lower <= expression <= upper (numeric bounds)."""


@dataclass(frozen=True)
class Horizon:
    """Length of the independent variable's interval (time T, or a road length).

    Free: a decision variable T = scale_T T~ with ``lower <= T~ <= upper``. Fixed: the value of
    the parameter ``length``.
    """

    free: bool = True
    lower: float = 1e-2
    upper: float = 5.0
    length: str | None = None
    variable: str = "t"
    """Name of the independent variable in sampled trajectories: ``t`` (time) or ``s``
    (distance along the road, with time a state)."""
    unit: str = "s"
    """Unit of the independent variable."""


@dataclass(frozen=True, eq=False)
class Ocp:
    """A continuous OCP for one model.

    ``initial``/``final``: state -> value at the start/end; the values are 0 (sign-free, so a
    simple bound on the scaled variable). ``signs``: variable -> (lower, upper) from {0, +-inf}
    at every node. ``terminal(x, g, q)``, ``path(x, g, q)`` (every collocation point) and
    ``nodes(x, g, q)`` (every mesh node, after the terminal ones) and ``initial_constraints(x, g,
q)`` (the first node) return :data:`Constraints`
    of the physical states ``x`` (name -> expression), the scaled globals ``g`` and the
    parameters ``q`` (every named entry of the NLP's parameter vector). ``objective(T~, g)`` is
    the Mayer term in scaled variables; ``control_weight`` weighs the time-mean of the squared
    scaled controls added to it, ``jump_weight`` the sum of the squared jumps of the scaled
    controls from one interval to the next. ``manoeuvre`` gives, for one problem, the start point
    (``start``), the scales (``scales``, from ``reference``) and the measures of a solved
    trajectory (``metrics``).
    """

    model: VehicleModel
    parameters: Layout
    globals: Layout
    horizon: Horizon
    initial: Mapping[str, float]
    final: Mapping[str, float]
    signs: Mapping[str, tuple]
    terminal: Callable[[dict, dict, dict], Constraints]
    path: Callable[[dict, dict, dict], Constraints]
    nodes: Callable[[dict, dict, dict], Constraints]
    objective: Callable
    control_weight: float = 0.0
    jump_weight: float = 0.0
    """Weight of the squared jumps of the scaled controls between neighbouring intervals,
    summed over the mesh's inner nodes, not weighted by time: a switch of a bang-bang rate
    costs the same on any mesh, while a control that jumps back and forth between intervals
    (a near-flat direction of a fine mesh) costs at every jump."""
    manoeuvre: object = None
    """The manoeuvre that made this OCP: its start point, scales and metrics."""
    initial_constraints: Callable[[dict, dict, dict], Constraints] = lambda x, g, q: []
    """Constraints on the states at the first node (non-zero start values, periodicity)."""
    merge_subexpressions: bool = False
    """Merge the common subexpressions of the collocation interval (``ca.cse``) before the
    derivatives are built: the same equations with fewer operations (a faster build and
    Hessian), rounded differently (docs/performance.md). Off for the constant-speed U-turn,
    whose multi-start optimum moves with the rounding; on for the free-speed manoeuvres."""

    def __post_init__(self):
        for name, value in {**self.initial, **self.final}.items():
            if value != 0:
                raise ValueError(f"boundary value of {name} must be 0 (a sign-free simple "
                                 f"bound), got {value}; state other values as constraints")

    def scaled_by(self, layout: Layout) -> list[str]:
        """The scale parameter of each variable of ``layout``: its limit, or scale_<name>."""
        return [e.limit or f"scale_{e.name}" for e in layout]

    @property
    def scale_names(self) -> tuple[str, ...]:
        """The scale parameters this OCP needs: of each unlimited state, control and
        algebraic, of the free horizon and of each global variable."""
        m = self.model
        names = [f"scale_{e.name}" for lay in (m.x, m.u, m.z) for e in lay if e.limit is None]
        names += ["scale_T"] if self.horizon.free else []
        return tuple(names + [f"scale_{e.name}" for e in self.globals])

    def complete_scales(self, scales: Mapping[str, float]) -> dict:
        """``{scale name: value}`` of every scale this OCP needs (``scale_names``): the
        manoeuvre's ``scales`` where it gives one (extra names ignored), else the variable's
        (or global's) declared ``nominal``; a ValueError names a variable with neither."""
        declared = {f"scale_{e.name}": e.nominal for lay in (self.model.x, self.model.u,
                                                              self.model.z, self.globals)
                    for e in lay}
        out = {}
        for name in self.scale_names:
            value = scales.get(name, declared.get(name))
            if value is None:
                raise ValueError(f"no scale for {name[len('scale_'):]!r} of model "
                                 f"{self.model.name!r}: the manoeuvre gives none and the "
                                 "model declares no nominal value")
            out[name] = value
        return out


@dataclass(frozen=True)
class Start:
    """A start point in physical units (SI) as functions of the independent variable t.

    ``states(t)``, ``algebraics(t)``: t (n,) -> {name: (n,)}; ``controls(t_mesh)``: interval
    boundaries (N+1,) -> {name: (N,)} the value held on each interval; ``T`` the horizon
    length; ``globals`` name -> value (None: the nominal value, 1 in scaled units).
    """

    T: float
    states: Callable[[np.ndarray], dict]
    algebraics: Callable[[np.ndarray], dict]
    controls: Callable[[np.ndarray], dict]
    globals: Mapping[str, float | None] = field(default_factory=dict)
