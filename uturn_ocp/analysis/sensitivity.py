"""Parametric sensitivities of a solved turn: the derivatives of the final time T, the effective
radius R_eff and the width W with respect to every numeric YAML value of the vehicle, the tyre,
the road and the manoeuvre, from the KKT system at the optimum (no re-solve).

At a local optimum (w*, lam*) of the NLP min f(w, P) s.t. g(w, P) in [lbg, ubg], the
stationarity of the Lagrangian and the active constraints hold identically in P, so
differentiating them gives dw*/dP from one linear system with the KKT matrix
K = [[H, A'], [A, 0]] (H the Hessian of the Lagrangian, A the Jacobian of the active rows).
A metric y(w, P) then has dy/dP = dy/dP|_w - z' [d2L/dw dP ; dg_A/dP] with K z = [dy/dw; 0]:
one solve per metric (the adjoint) gives its derivative with respect to every parameter at
once. Inequalities are taken as IPOPT leaves them (sIPOPT's barrier form): a row with
|lam|/slack > SIGMA_ACTIVE is an active equality row, the others enter H as
J' diag(|lam|/slack) J, and a bounded variable adds |lam_x|/slack to its diagonal.

Two checks come with every result: the envelope theorem, dJ/dP = dL/dP, for the NLP's own
objective (the KKT solve against the multipliers), and the weakly active set (rows with
|lam|/slack between SIGMA_WEAK and SIGMA_ACTIVE): the derivatives are recomputed with those
rows' |lam|/slack times and divided by WEAK_FACTOR; the change is each entry's ``spread``,
and an entry it moves by more than DEGENERATE_TOL is reported as degenerate, with the range,
instead of as a number. YAML values map to P through the parameter layout
(``Entry.source``/``derive``), differentiated by central differences of that map (no solve).
docs/sensitivities.md states the method, the checks and their measured accuracy. The KKT
system and its adjoint solves are ``analysis.kkt``'s, their sparse linear algebra
``analysis.sparse``'s.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..config.errors import ProblemError
from ..config.loader import override
from ..config.schema import Problem, unit_of, value_at
from ..models.suspension import front_share
from ..solve.nlp import Solution
from ..transcription import Structure
from .kkt import WEAK_FACTOR, parameter_derivatives
from .sparse import RESIDUAL_TOL

OUTPUTS = ("final_time", "effective_radius", "width")
"""The metrics differentiated, where the manoeuvre defines them (free speed: final_time)."""
SECTIONS = ("vehicle", "tyre", "road", "manoeuvre")
"""The YAML sections whose numeric values are differentiated."""
EFFECTIVE = {"vehicle.load_transfer_front": front_share}
"""Optional values whose null means a value (the derivative is at that value)."""

DEGENERATE_TOL = 1e-2
"""An entry is degenerate (a range, not a number) when the check moves its derivative by more
than this fraction [-] (or than FLOOR y / max(|value|, 1) for a derivative near zero)."""
FLOOR = 1e-8
"""Absolute floor of the degeneracy test, relative to y / max(|value|, 1) [-]."""
BRANCH_GAP = 5e-3
"""Another optimum of the multistart within this relative final time is named in the note:
a design change of that order can switch the best turn to it [-]."""
MESH_JUMP = 1e-3
"""A change of the manoeuvre's mesh fractions over the step larger than this fraction of the
largest interval is a jump (an interval moved between road pieces), not a derivative [-]."""
STEP = 1e-6
"""Relative step of the central differences of the YAML -> P map [-]."""
ENVELOPE_TOL = 1e-4
"""Largest relative error of the envelope check dJ/dP = dL/dP that is accepted [-]."""


@dataclass(frozen=True)
class Derivative:
    """The derivatives of the metrics with respect to one YAML value [SI per SI].

    ``derivatives[y]``: dy/dvalue (None where it is not defined or degenerate);
    ``elasticities[y]``: (dy/y) / (dvalue/value), percent per percent (None for a zero value);
    ``spread[y]``: how far the derivative moves when the weakly active constraints are made
    nearly active or nearly inactive (WEAK_FACTOR), an estimate of its accuracy [SI per SI];
    ``ranges[y]``: that range, for a degenerate entry; ``note`` says why an entry is None."""

    key: str
    value: float
    unit: str
    derivatives: dict
    elasticities: dict
    spread: dict
    ranges: dict = field(default_factory=dict)
    note: str | None = None


@dataclass
class Sensitivities:
    """Every YAML value's :class:`Derivative` for one model's solution, with the checks."""

    model: str
    values: dict
    """The differentiated metrics at the solution [SI]."""
    entries: dict
    """YAML key -> Derivative, in schema order."""
    checks: dict
    """``envelope_residual`` (relative, dJ/dP of the KKT solve against dL/dP),
    ``kkt_residual`` and ``kkt_residual_check`` (relative, of the derivative's and of the
    check's solves), ``weakly_active`` (rows and bounds), ``active_rows`` (``compliant``:
    the active inequalities with their barrier compliance 1/sigma; ``exact``: as exact
    equalities, the fallback where that form is not solvable), ``time`` [s]."""
    note: str | None = None

    @property
    def outputs(self) -> tuple:
        return tuple(self.values)

    def ranked(self, output: str = "effective_radius") -> list:
        """The entries by the size of their elasticity of ``output`` (undefined last)."""
        def size(d: Derivative) -> float:
            e = d.elasticities.get(output)
            return -abs(e) if e is not None and math.isfinite(e) else math.inf
        return sorted(self.entries.values(), key=size)

    def as_dict(self) -> dict:
        """The JSON form, two keys of a model's results: ``sensitivities`` {key: {output:
        dy/dvalue, "elasticity": {output: %/%}, "spread": {output: ...}, "value", "unit", and
        "range"/"note" where they apply}} and ``sensitivity_checks`` (``checks``, ``note``)."""
        out = {}
        for key, d in self.entries.items():
            entry = {name: d.derivatives.get(name) for name in OUTPUTS}
            entry.update(value=d.value, unit=d.unit, elasticity=dict(d.elasticities),
                         spread=dict(d.spread))
            if d.ranges:
                entry["range"] = {k: list(v) for k, v in d.ranges.items()}
            if d.note:
                entry["note"] = d.note
            out[key] = entry
        return {"sensitivities": out,
                "sensitivity_checks": {**self.checks, "values": dict(self.values),
                                       "note": self.note}}


# --- YAML values -> P ------------------------------------------------------------------------
def design_keys(problem: Problem) -> list[tuple[str, float]]:
    """(key path, value) of every numeric value in SECTIONS, table entries as ``key[i]``, and
    the EFFECTIVE values of optional keys left null."""
    data = problem.model_dump()
    out = []

    def walk(node, path):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{path}.{k}")
        elif isinstance(node, list):
            if all(_is_number(v) for v in node):
                out.extend((f"{path}[{i}]", float(v)) for i, v in enumerate(node))
        elif _is_number(node):
            out.append((path, float(node)))
        elif node is None and path in EFFECTIVE:
            out.append((path, float(EFFECTIVE[path](problem))))

    for section in SECTIONS:
        walk(data.get(section), section)
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def with_value(problem: Problem, key: str, value: float) -> Problem:
    """``problem`` with the value at ``key`` (``a.b`` or a table entry ``a.b[i]``) replaced,
    schema checked (``config.override``)."""
    path = key
    if key.endswith("]"):
        path, index = key[:-1].split("[")
        items = list(value_at(problem, path))
        items[int(index)] = value
        value = items
    return override(problem, {path: value}, "<sensitivity>")


def parameter_map(solution: Solution) -> list[tuple[str, float, np.ndarray | None, str | None]]:
    """(key, value, dP/dvalue or None, note) for every design key: the central difference of
    ``Transcription.parameters`` with the scales held (a one-sided one at a schema bound),
    and the mesh held too unless it is the manoeuvre's own (the free-speed manoeuvres put
    nodes on the arc's ends: there the mesh follows the road, as for any new design); None
    where the value changes the NLP's structure (then it is not a parameter of this NLP),
    would move the manoeuvre's mesh away from a refined one, or no step is valid."""
    problem, tr, P = solution.problem, solution.transcription, solution.P
    v = tr.values(P)
    scales = {name: v[name] for name in tr.ocp.scale_names}
    fractions = tr.fractions(P)
    structure = Structure.of(problem, solution.model, tr.intervals)
    mesh = _manoeuvre_mesh(tr, problem)
    # on the manoeuvre's own mesh (nodes on the road's arc ends) the mesh follows the design,
    # as it does for every new design: its fractions are part of P and of the derivative
    follow = mesh is not None and np.allclose(fractions, mesh, rtol=0.0, atol=1e-12)
    out = []
    for key, value in design_keys(problem):
        h = STEP * max(abs(value), 1e-3)
        sides, why = {}, None
        for sign in (1, -1):
            try:
                changed = with_value(problem, key, value + sign * h)
            except ProblemError:
                continue
            if Structure.of(changed, solution.model, tr.intervals) != structure:
                why = "changes the NLP's structure: not a parameter"
            elif mesh is not None and not follow and not np.allclose(
                    _manoeuvre_mesh(tr, changed), mesh, rtol=0.0, atol=1e-12):
                why = ("moves the manoeuvre's mesh (its nodes follow the road), which a "
                       "refined mesh does not: no derivative on this mesh")
            if why:
                break
            sides[sign] = tr.parameters(changed, scales, None if follow else fractions)
        if not why and follow and len(sides) == 2 and np.max(np.abs(
                tr.fractions(sides[1]) - tr.fractions(sides[-1]))) > MESH_JUMP * np.max(mesh):
            why = ("the manoeuvre's mesh jumps here (its interval counts per road piece change "
                   "with this value): T is not differentiable in it")
        if why:
            out.append((key, value, None, why))
        elif len(sides) == 2:
            out.append((key, value, (sides[1] - sides[-1]) / (2 * h), None))
        elif len(sides) == 1:
            sign, Pk = next(iter(sides.items()))
            out.append((key, value, (Pk - P) / (sign * h), None))
        else:
            out.append((key, value, None, "no valid step: the value sits on a schema bound"))
    return out


def _manoeuvre_mesh(tr, problem: Problem) -> np.ndarray | None:
    """The manoeuvre's own mesh fractions for ``problem`` (None if it has none)."""
    manoeuvre = tr.ocp.manoeuvre
    if not hasattr(manoeuvre, "fractions"):
        return None
    return np.asarray(manoeuvre.fractions(problem, tr.intervals), float)


# --- the entry point -------------------------------------------------------------------------
def of(solution: Solution) -> Sensitivities | None:
    """The sensitivities of a successful solution (None without one)."""
    if not (solution.success and solution.has_point):
        return None
    began = time.perf_counter()
    weights = dict(solution.transcription.ocp.manoeuvre.metric_weights(solution.trajectory()))
    ties = weights.pop("ties", ())
    names = [n for n in OUTPUTS if n in weights]
    functionals = {n: weights[n] for n in names}
    d = parameter_derivatives(solution, functionals)
    tr = solution.transcription
    F = tr.kkt_functions
    dL = np.asarray(F["grad_L_P"](solution.w, solution.P, solution.lam_g)).ravel()
    envelope = float(np.max(np.abs(d["barrier"][-1] - dL)) / max(np.max(np.abs(dL)), 1e-300))
    metrics = {"final_time": solution.final_time, **solution.metrics()}
    values = {n: float(metrics[n]) for n in names}
    residual = d["residual"]
    failed = None
    if not (residual["barrier"] <= RESIDUAL_TOL and envelope <= ENVELOPE_TOL):
        failed = (f"the KKT system could not be solved (relative residual "
                  f"{residual['barrier']:.1e}, envelope check {envelope:.1e}): no derivatives")
    checked = max(residual["stiff"], residual["soft"]) <= RESIDUAL_TOL
    entries = {}
    for key, value, dP, note in parameter_map(solution):
        entries[key] = _entry(key, value, None if failed else dP, failed or note, d, names,
                              values, ties, checked)
    checks = {"envelope_residual": envelope,
              "kkt_residual": d["residual"]["barrier"],
              "kkt_residual_check": max(d["residual"]["stiff"], d["residual"]["soft"]),
              "weakly_active": d["point"].weakly_active(),
              "active_rows": "compliant" if d["point"].compliant else "exact",
              "time": time.perf_counter() - began}
    notes = [n for n in (_branch_note(solution), _smoothness_note(tr)) if n]
    if not d["point"].compliant:
        notes.append("the active rows' barrier form could not be solved to the KKT tolerance; "
                     "they are taken as exact equalities")
    return Sensitivities(solution.model, values, entries, checks, "; ".join(notes) or None)


def _entry(key, value, dP, note, d, names, values, ties, checked) -> Derivative:
    unit = unit_of(key.split("[")[0]) or "-"
    if dP is None:
        none = {n: None for n in names}
        return Derivative(key, value, unit, none, dict(none), dict(none), note=note)
    derivs, elast, spread, ranges, notes = {}, {}, {}, {}, []
    for i, name in enumerate(names):
        central = float(d["barrier"][i] @ dP)
        stiff, soft = float(d["stiff"][i] @ dP), float(d["soft"][i] @ dP)
        spread[name] = max(abs(stiff - central), abs(soft - central)) if checked else None
        floor = FLOOR * abs(values[name]) / max(abs(value), 1.0)
        if checked and spread[name] > DEGENERATE_TOL * abs(central) + floor:
            ranges[name] = (min(stiff, soft), max(stiff, soft))
            central = None
        if name in ties:
            central = None
            notes.append(f"{name}: another local extreme is as large to the manoeuvre's tie "
                         "tolerance (one-sided: a small change can make it the extreme)")
        derivs[name] = central
        elast[name] = (central * value / values[name]
                       if central is not None and value != 0 and values[name] != 0 else None)
    if not checked:
        notes.append("degeneracy check not solvable: spread unknown")
    if ranges:
        notes.append("degenerate active set: the derivative depends on whether the weakly "
                     "active constraints hold (range: their |lam|/slack times and over "
                     f"{WEAK_FACTOR:g})")
    return Derivative(key, value, unit, derivs, elast, spread, ranges,
                      "; ".join(notes) or None)


def _smoothness_note(tr) -> str | None:
    """A note when the model's tyre law is not twice differentiable (the KKT system assumes
    it is)."""
    tyre = tr.model.tyre
    if tyre.twice_differentiable:
        return None
    return (f"the {tyre.law.name} tyre law's curvature jumps at saturation: where tyres cross "
            "it the derivatives are approximate (on the bundled Dugoff problem they match "
            "finite differences to 2e-5 at solver.tol 1e-12, docs/sensitivities.md)")


def _branch_note(solution: Solution) -> str | None:
    """A note naming the other optima of the multistart within BRANCH_GAP of the best."""
    starts = solution.starts or {}
    T = solution.final_time
    close = [(r["start"], r["final_time"]) for r in starts.get("runs", ())
             if r.get("success") and r.get("final_time") is not None
             and 1e-4 < abs(r["final_time"] - T) / T <= BRANCH_GAP]
    if not close:
        return None
    named = ", ".join(f"{name} at {t:.4f} s" for name, t in close)
    return (f"another optimum is within {BRANCH_GAP:.1%} of this one ({named}): a design change "
            "of that order can make it the best; these derivatives hold on this branch")
