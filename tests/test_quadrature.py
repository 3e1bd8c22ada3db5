"""The states integrated by quadrature (``transcription.quadrature``): the integration matrix
against closed forms, the same optimum and trajectory as with every state collocated, a state
that a row reads kept collocated, the sensitivities through the quadrature, the manoeuvres'
defaults, and the refusals."""
from __future__ import annotations

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import sensitivity
from uturn_ocp.config.errors import ProblemError
from uturn_ocp.solve import nlp
from uturn_ocp.transcription import Structure
from uturn_ocp.transcription.collocation import coefficients
from uturn_ocp.transcription.interval import integration_matrix

from helpers import bundled

QUADRATURE = {"transcription.quadrature": True}
COLLOCATED = {"transcription.quadrature": False}


@pytest.mark.parametrize("scheme", ["radau", "legendre"])
@pytest.mark.parametrize("degree", [2, 3, 4, 5])
def test_the_integration_matrix_integrates_polynomials_exactly(scheme, degree):
    """x' = tau^m (m < d) from x(0) = 0 is x = tau^(m+1) / (m+1) at every collocation point:
    the quadrature of the collocated polynomial is exact up to its degree."""
    c = coefficients(degree, scheme)
    A, tau = integration_matrix(c), c.tau[1:]
    for m in range(degree):
        assert A @ tau ** m == pytest.approx(tau ** (m + 1) / (m + 1), abs=1e-12)


def _pair(problem, model, N):
    """The same problem solved with every state collocated, and with quadrature states from
    that solution (the U-turn has several local optima: the same one is compared)."""
    plain = nlp.solve(uo.override(problem, COLLOCATED), model, N)
    quad = nlp.solve(uo.override(problem, QUADRATURE), model, N,
                     start=plain.polynomial().start(), kind="guided")
    assert plain.success and quad.success
    return plain, quad


@pytest.mark.parametrize("name, model, states", [
    ("nvf", "four_wheel", ("x", "y")),
    pytest.param("nvf_acceleration", "four_wheel_free", ("s", "t"), marks=pytest.mark.slow),
], ids=["uturn", "acceleration"])
def test_quadrature_states_give_the_collocated_optimum_and_trajectory(name, model, states):
    """The NLP without the quadrature states' collocation rows has the same optimum: the
    final time to 1e-8 and every sampled state (the quadrature ones filled in) to 1e-6 of its
    scale in the NLP; it has N d fewer rows per quadrature state."""
    problem = uo.override(uo.load_problem(bundled(name)), {"transcription.place": False})
    N = 16
    plain, quad = _pair(problem, model, N)
    tr = quad.transcription
    assert tuple(tr.model.x.names[k] for k in tr.quadrature_states) == states
    assert plain.transcription.lbg.size - tr.lbg.size == N * tr.method.degree * len(states)
    assert quad.final_time == pytest.approx(plain.final_time, rel=1e-8)
    a, b = plain.transcription.unpack(plain.w, plain.P), tr.unpack(quad.w, quad.P)
    scale = tr.scale_values(quad.P)[0]  # the NLP's own units of each state
    assert np.max(np.abs(a["X"] - b["X"]) / scale) < 1e-6


@pytest.mark.slow
def test_a_state_a_row_reads_stays_collocated():
    """The U-turn's width objective bounds y at every point (0 <= y <= W): y stays collocated,
    x alone is integrated by quadrature, and the widths agree."""
    problem = uo.override(uo.load_problem(), {"manoeuvre.objective": "width"})
    plain, quad = _pair(problem, "bicycle", 12)
    tr = quad.transcription
    assert [tr.model.x.names[k] for k in tr.quadrature_states] == ["x"]
    assert quad.objective == pytest.approx(plain.objective, rel=1e-8)


@pytest.mark.slow
def test_sensitivities_reach_through_the_quadrature():
    """R_eff reads y at the collocation points, placeholders in w: its derivatives come
    through the quadrature, equal to those of the collocated NLP."""
    problem = uo.load_problem()
    plain, quad = _pair(problem, "four_wheel", 20)
    a, b = sensitivity.of(plain), sensitivity.of(quad)
    for key in ("vehicle.mass", "vehicle.cg_height"):
        da, db = a.entries[key].derivatives, b.entries[key].derivatives
        for output in ("final_time", "effective_radius"):
            assert db[output] == pytest.approx(da[output], rel=1e-6)
        assert da["effective_radius"] != 0


@pytest.mark.parametrize("name, backend, quadrature", [
    ("nvf_hairpin", "ipopt", True), ("nvf_skidpad", "ipopt", True), ("nvf", "ipopt", False),
    ("nvf_hairpin", "fatrop", False)])
def test_null_takes_the_manoeuvres_default(name, backend, quadrature):
    """``transcription.quadrature`` null: s and t by quadrature at free speed, every state
    collocated for the U-turn and on fatrop's stage-ordered NLP; an explicit value wins."""
    problem = uo.override(uo.load_problem(bundled(name)), {"solver.backend": backend})
    assert problem.transcription.quadrature is None
    model = "four_wheel_free" if name != "nvf" else "four_wheel"
    assert Structure.of(problem, model).method.quadrature is quadrature
    assert Structure.of(uo.override(problem, COLLOCATED), model).method.quadrature is False


def test_fatrop_refuses_quadrature_in_one_line():
    problem = uo.override(uo.load_problem(), {**QUADRATURE, "solver.backend": "fatrop"})
    with pytest.raises(ProblemError) as err:
        Structure.of(problem, "bicycle")
    assert "transcription.quadrature" in str(err.value) and "\n" not in str(err.value)


def test_quadrature_must_be_a_boolean():
    with pytest.raises(ProblemError) as err:
        uo.override(uo.load_problem(), {"transcription.quadrature": "maybe"})
    assert "transcription.quadrature" in str(err.value)
