"""The constant-speed U-turn: from straight running at the origin to a course-angle change
chi_f = psi + beta (180 deg by default) in minimum time, or on the narrowest road.

Boundary conditions: every state 0 at t = 0; with a ``straight`` exit the car leaves running
straight, every state a model declares part of straight running 0 at T (``Entry.straight``:
beta, r, delta); a ``free`` exit leaves them. A model's own states are free at T (the roll,
a tyre's transient slip: docs/tyres.md). Terminal constraint: psi(T) + beta(T) = chi_f.
Objective ``time``: T; ``width``: the road width W with 0 <= y <= W, plus WIDTH_TIME_WEIGHT T
(W alone is flat in T). Both add RHO times the time-mean of the squared scaled steer rate,
which picks one of the near-equal bang-bang optima. docs/model.md §8-9 states the equations.

The start and the scales come from the model's steady-state circle (:func:`reference`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar, Literal, Mapping

import numpy as np
from pydantic import Field

from ..config.frozen import _Frozen
from ..config.schema import Problem
from ..models import steady_state
from ..models.base import VehicleModel
from ..models.blocks import G, static_loads
from ..models.layout import Entry, Layout
from .base import Horizon, Ocp, Start

RHO = 1e-2
"""Weight of the mean squared scaled steer rate (u/u_max)^2 in the objective [-]."""
WIDTH_TIME_WEIGHT = 0.1
"""Weight of the scaled final time in the width objective [-]."""
T_BOUNDS = (1e-2, 5.0)
"""T between these multiples of the steady-state half-circle time: a constant-speed turn gains
nothing from taking longer, and an unbounded T lets the width objective stretch the mesh."""

EXIT_COUNTER = 0.6
"""Countersteer of the exit start as a fraction of the steady-state steer [-]."""
EXIT_LAG = 0.06
"""Time constant of the chassis' response to the steer in the exit start [s]."""

PARAMETERS = Layout.of(Entry("heading_change", "rad", "final course angle psi + beta",
                             source="manoeuvre.heading_change"))
TIE_TOL = 1e-6
"""Another local extreme of y this close to the extreme (a fraction of the width) is a rival:
a small design change can make it the extreme [-]."""

WIDTH = Layout.of(Entry("W", "m", "road width: 0 <= y <= W"))


@dataclass(frozen=True)
class Guess:
    """A steady-state turn to start from: its radius [m] and the value of every unknown of
    the steady turn (``steady_state.unknowns``: sideslip beta [rad], yaw rate r [rad/s],
    steer delta [rad], lateral acceleration ay [m/s^2] and a model's own states) [SI]."""

    radius: float
    values: Mapping[str, float]

    @property
    def beta(self) -> float:
        return self.values["beta"]

    @property
    def r(self) -> float:
        return self.values["r"]

    @property
    def delta(self) -> float:
        return self.values["delta"]

    @property
    def ay(self) -> float:
        return self.values["ay"]

    def scaled(self, factor: float) -> "Guess":
        """The circle of ``factor`` times the radius at the same speed (every rate, angle and
        acceleration over ``factor``: a start, not a steady state)."""
        return Guess(self.radius * factor, {k: v / factor for k, v in self.values.items()})


class UTurnSection(_Frozen):
    """The constant-speed U-turn of the paper."""

    type: Literal["uturn"] = "uturn"
    speed: Annotated[float, Field(ge=2, le=100)] = Field(
        description="V, constant speed [m/s]; from 2 m/s (below it the quasi-steady tyre "
        "model, which neglects the ~0.3 m relaxation length, and the kinematic slip angles no "
        "longer describe the car: the turn is kinematic, R = L / tan(delta_max)) to 100 m/s")
    heading_change: Annotated[float, Field(gt=0, le=2 * math.pi)] = Field(
        default=math.pi, description="final course angle psi + beta [rad]"
    )
    exit: Literal["straight", "free"] = Field(
        default="straight", description="straight: beta = r = delta = 0 at the end; free: unconstrained"
    )
    objective: Literal["time", "width"] = Field(
        default="time", description="time: minimum time; width: narrowest road 0 <= y <= W"
    )


def straight_running(model: VehicleModel) -> dict:
    """The straight exit's end state: every ``Entry.straight`` state at 0 (beta, r, delta).
    A model's own states are free: the roll moves load between tyres that carry no side force
    without slip; a tyre's transient slip still deflected at T decays within sigma / u, and
    requiring it 0 would ask the car to land with its force rates 0 too (docs/tyres.md)."""
    return {e.name: 0.0 for e in model.x if e.straight}


@dataclass(frozen=True)
class UTurn:
    """The U-turn's structure: what changes the shape of its NLP."""

    exit: str = "straight"
    objective: str = "time"
    name: ClassVar[str] = "uturn"
    schema: ClassVar[type] = UTurnSection
    """Its YAML class: a problem file's ``manoeuvre``."""
    speed: ClassVar[str] = "constant"
    """The kind of model it takes (``models.registry``: constant-speed chassis)."""
    branches: ClassVar[bool] = True
    """Its optima come in known branches (a gentle and a countersteer exit,
    docs/validation.md §4): a re-mesh solves the default starts again (solve.refinement)."""
    place_mesh: ClassVar[bool] = False
    """The default mesh is kept as it is (``transcription.place`` null)."""
    quadrature_states: ClassVar[bool] = False
    """Every state collocated (``transcription.quadrature`` null): with x and y by quadrature
    the single-start N = 40 solve reaches the other branch, for a small gain (docs/hairpin.md
    §5.1)."""

    @staticmethod
    def check(problem: Problem) -> None:
        """Nothing beyond the car's own physics (``models.validity``)."""

    @staticmethod
    def max_wheel_load(problem: Problem) -> float:
        """Largest load a tyre can reach at constant speed [N]: a whole axle on its outer
        tyre."""
        v = problem.vehicle
        return 2 * max(static_loads({"m": v.mass, "wf": v.weight_front}))

    @classmethod
    def of(cls, problem: Problem) -> "UTurn":
        return cls(problem.manoeuvre.exit, problem.manoeuvre.objective)

    def ocp(self, model: VehicleModel) -> Ocp:
        width = self.objective == "width"
        final = straight_running(model) if self.exit == "straight" else {}

        def terminal(x, g, q):
            return [((x["psi"] + x["beta"] - q["heading_change"]) / math.pi, 0, 0)]

        def inside(x, g, q):  # 0 <= y <= W, the upper side (y >= 0 is a sign bound)
            return [(x["y"] / q["scale_W"] - g["W"], -np.inf, 0)] if width else []

        def objective(T_scaled, g):
            return g["W"] + WIDTH_TIME_WEIGHT * T_scaled if width else T_scaled

        return Ocp(model=model, parameters=PARAMETERS, globals=WIDTH if width else Layout(),
                   horizon=Horizon(True, *T_BOUNDS),
                   initial={name: 0.0 for name in model.x.names}, final=final,
                   signs={"y": (0.0, np.inf)} if width else {},
                   terminal=terminal, path=inside, nodes=inside, objective=objective,
                   control_weight=RHO, manoeuvre=self)

    # --- numbers for one problem ------------------------------------------------------------
    @staticmethod
    def reference(problem: Problem, model: VehicleModel):
        """(SteadyState, Guess): the model's steady-state limit circle at the manoeuvre speed
        (V^2/g and a kinematic steer if the steady state fails)."""
        ss = steady_state.numerical(problem, model)
        if ss.success and math.isfinite(ss.radius) and ss.ay > 0:
            return ss, Guess(ss.radius, dict(ss.values))
        V = problem.manoeuvre.speed
        R = V * V / G
        return ss, Guess(R, {"beta": 0.0, "r": V / R, "delta": problem.vehicle.wheelbase / R,
                             "ay": G})

    @staticmethod
    def nominal_time(problem: Problem, guess: Guess) -> float:
        """chi_f R / V: the steady circle's time to turn by chi_f [s]."""
        return problem.manoeuvre.heading_change * guess.radius / problem.manoeuvre.speed

    def scales(self, problem: Problem, guess: Guess) -> dict:
        """Nominal values of the chassis' variables from the steady circle (scale_<name>)
        [SI]; a model's own states keep their declared nominal values."""
        R, V = guess.radius, problem.manoeuvre.speed
        return {"scale_x": R, "scale_y": R, "scale_psi": math.pi,
                "scale_beta": max(abs(guess.beta), 0.02), "scale_r": V / R,
                "scale_ay": guess.ay, "scale_T": self.nominal_time(problem, guess),
                "scale_W": 2 * R}

    def start(self, problem: Problem, guess: Guess, steer_rate: float | None = None,
              heading_change: float | None = None) -> Start:
        """The circle ``guess`` with the steer ramped in (and out, for a straight exit) at
        ``steer_rate`` (default: the limit) so it starts and ends near the boundary
        conditions, turning by ``heading_change`` (default: the problem's)."""
        chi_f = problem.manoeuvre.heading_change if heading_change is None else heading_change
        rate = problem.vehicle.max_steer_rate if steer_rate is None else steer_rate
        T = chi_f * guess.radius / problem.manoeuvre.speed
        ramp = max(abs(guess.delta) / rate, 1e-6)
        straight = self.exit == "straight"

        def profile(t):
            up = np.clip(t / ramp, 0, 1)
            return np.minimum(up, np.clip((T - t) / ramp, 0, 1)) if straight else up

        def motion(t):  # every steady unknown, states and algebraics, ramped in with the steer
            w = profile(t)
            return {name: w * value for name, value in guess.values.items()}

        def states(t):
            chi, w, R = chi_f * t / T, profile(t), guess.radius
            return {**motion(t), "x": R * np.sin(chi), "y": R * (1 - np.cos(chi)),
                    "psi": chi - w * guess.beta}

        def controls(t_mesh):
            return {"delta_rate": np.diff(profile(t_mesh)) * guess.delta / np.diff(t_mesh)}

        return Start(T, states, motion, controls)

    def exit_start(self, problem: Problem, guess: Guess, samples: int = 2000) -> Start | None:
        """A start with the countersteer exit of the fast turns built in (None for a free
        exit): the steer ramped in at the rate limit and held on the circle ``guess``, then
        unwound at the rate limit through zero into a countersteer of EXIT_COUNTER times the
        steady steer and back to zero; the sideslip, yaw rate and a_y follow the steer
        through a first-order lag EXIT_LAG, and the hold is sized so that the course angle
        overshoots and ends at chi_f. Built from the steady state alone (no integration)."""
        if self.exit != "straight":
            return None
        V, rate = problem.manoeuvre.speed, problem.vehicle.max_steer_rate
        chi_f = problem.manoeuvre.heading_change
        d_ss, counter = guess.delta, EXIT_COUNTER * guess.delta
        course_rate = guess.ay / V

        def build(hold):
            t1 = d_ss / rate
            t2 = t1 + hold
            t3 = t2 + (d_ss + counter) / rate
            T = t3 + counter / rate
            t = np.linspace(0.0, T, samples)
            steer = np.interp(t, [0, t1, t2, t3, T], [0, 1, 1, -counter / d_ss, 0])
            a = math.exp(-(t[1] - t[0]) / EXIT_LAG)
            follow = np.empty_like(steer)
            follow[0] = 0.0
            for i in range(1, samples):  # the chassis lags the steer
                follow[i] = a * follow[i - 1] + (1 - a) * steer[i]
            dt = t[1] - t[0]
            chi = np.r_[0.0, np.cumsum(0.5 * (follow[1:] + follow[:-1]) * dt)] * course_rate
            return t, steer, follow, chi, T

        hold = max(chi_f / course_rate - d_ss / rate, 0.1)
        for _ in range(3):  # the final course is linear in the hold: one step converges
            t, steer, follow, chi, T = build(hold)
            hold = max(hold + (chi_f - chi[-1]) / course_rate, 0.0)
        t, steer, follow, chi, T = build(hold)
        dt = t[1] - t[0]
        columns = {  # the steady unknowns follow the steer, the steer is the profile
            **{name: value * follow for name, value in guess.values.items()},
            "x": np.r_[0.0, np.cumsum(0.5 * (np.cos(chi[1:]) + np.cos(chi[:-1])) * dt)] * V,
            "y": np.r_[0.0, np.cumsum(0.5 * (np.sin(chi[1:]) + np.sin(chi[:-1])) * dt)] * V,
            "psi": chi - guess.beta * follow, "delta": steer * d_ss}
        steer_rate = np.gradient(steer * d_ss, t)

        def states(q):  # states and algebraics alike
            return {k: np.interp(q, t, v) for k, v in columns.items()}

        def controls(t_mesh):
            return {"delta_rate": np.interp(0.5 * (t_mesh[:-1] + t_mesh[1:]), t, steer_rate)}

        return Start(T, states, states, controls)

    # --- reading a solution -----------------------------------------------------------------
    @staticmethod
    def metrics(trajectory: dict) -> dict:
        """The turn's size from the sampled path: width max y - min y (the road it needs) and
        the effective radius, half of it [m]."""
        y = trajectory["y"]
        width = float(y.max() - y.min())
        return {"effective_radius": width / 2, "width": width}

    @staticmethod
    def metric_weights(trajectory: dict) -> dict:
        """The differentiable metrics as linear functionals of the solution (what
        ``analysis.sensitivity`` differentiates): ``final_time`` is the horizon T; the width
        is y at the highest sample minus y at the lowest (R_eff half of it), with those two
        samples held: the derivative of the reported metric wherever the extreme samples do
        not change. Also ``ties``: the metrics whose extreme has a rival, another local
        extreme of y within TIE_TOL of the width (there the derivative is one-sided)."""
        y = np.asarray(trajectory["y"], float)
        hi, lo = int(np.argmax(y)), int(np.argmin(y))
        e = np.zeros(y.size)
        e[hi] += 1.0
        e[lo] -= 1.0
        width = float(y[hi] - y[lo])
        tol = TIE_TOL * max(width, 1e-12)
        tied = _rival(y, hi, tol) or _rival(-y, lo, tol)
        return {"final_time": {"T": 1.0}, "effective_radius": {"y": e / 2},
                "width": {"y": e}, "ties": ("effective_radius", "width") if tied else ()}


def _rival(y: np.ndarray, top: int, tol: float) -> bool:
    """Whether a local maximum of the samples ``y`` other than the one at ``top`` (the largest)
    comes within ``tol`` of it: then a small change can move the maximum there."""
    left = np.r_[-np.inf, y[:-1]]
    right = np.r_[y[1:], -np.inf]
    peaks = np.flatnonzero((y >= left) & (y >= right))
    return bool(np.any((peaks != top) & (y[peaks] >= y[top] - tol)))
