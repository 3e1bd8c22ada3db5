"""Mesh convergence: the order estimate against theory on an OCP with a known solution, and the
``convergence`` command end to end."""
import json
import math

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import convergence
from uturn_ocp.models import steady_state
from uturn_ocp.report import convergence_table
from uturn_ocp.transcription.collocation import coefficients
from helpers import run


def lq_objective(N: int, degree: int, scheme: str, T: float = 1.0) -> float:
    """min 1/2 int_0^T (x^2 + u^2) dt, x' = u, x(0) = 1, by collocation with the package's
    C and D: the cost is a quadrature state c' = (x^2 + u^2)/2 collocated like the others
    (so its weights are D[1:] C[1:,1:]^-T), the control lives at the collocation points. An
    equality-constrained QP, solved exactly through its KKT system. Exact: tanh(T)/2."""
    c = coefficients(degree, scheme)
    d, h = degree, T / N
    weights = c.D[1:] @ np.linalg.inv(c.C[1:, 1:].T)
    n_x, n_u = N * (d + 1) + 1, N * d          # x_{k,0..d}, the end x_N; u_{k,1..d}
    ix = lambda k, r: k * (d + 1) + r          # noqa: E731
    iu = lambda k, j: n_x + k * d + (j - 1)    # noqa: E731
    n = n_x + n_u
    H, rows, rhs = np.zeros((n, n)), [], []
    for k in range(N):
        for j in range(1, d + 1):
            H[ix(k, j), ix(k, j)] += h * weights[j - 1]
            H[iu(k, j), iu(k, j)] += h * weights[j - 1]
            row = np.zeros(n)                  # sum_r C_rj x_kr = h u_kj
            for r in range(d + 1):
                row[ix(k, r)] += c.C[r, j]
            row[iu(k, j)] -= h
            rows.append(row), rhs.append(0.0)
        row = np.zeros(n)                      # continuity x_{k+1,0} = sum_r D_r x_kr
        row[ix(k + 1, 0) if k + 1 < N else n_x - 1] = 1.0
        for r in range(d + 1):
            row[ix(k, r)] -= c.D[r]
        rows.append(row), rhs.append(0.0)
    row = np.zeros(n)
    row[ix(0, 0)] = 1.0
    rows.append(row), rhs.append(1.0)
    A, b = np.array(rows), np.array(rhs)
    kkt = np.block([[H, A.T], [A, np.zeros((len(b), len(b)))]])
    sol = np.linalg.solve(kkt, np.r_[np.zeros(n), b])
    z = sol[:n]
    return 0.5 * z @ H @ z


@pytest.mark.parametrize("scheme, degree, order, levels", [
    ("radau", 1, 1, (16, 32, 64)),
    ("radau", 2, 3, (4, 8, 16)),
    ("radau", 3, 5, (2, 4, 8)),
    ("legendre", 1, 2, (8, 16, 32)),
    ("legendre", 2, 4, (4, 8, 16)),
])
def test_observed_order_matches_theory_on_a_smooth_ocp(scheme, degree, order, levels):
    """Radau collocation of degree d converges with order 2d - 1 at the end point, Gauss-
    Legendre with 2d; the estimate from three levels reads it and Richardson extrapolation
    beats the finest level."""
    exact = math.tanh(1.0) / 2
    values = [lq_objective(N, degree, scheme) for N in levels]
    p = convergence.observed_order(*values)
    assert p == pytest.approx(order, abs=0.3)
    limit = convergence.richardson(values[1], values[2], p)
    assert abs(limit - exact) < 0.5 * abs(values[2] - exact)
    # the errors themselves fall at that rate (not just the differences)
    errors = [abs(v - exact) for v in values]
    assert math.log2(errors[1] / errors[2]) == pytest.approx(order, abs=0.3)


def test_order_estimate_edge_cases():
    assert convergence.observed_order(1.0, 1.5, 1.75) == pytest.approx(1.0)
    assert math.isnan(convergence.observed_order(1.0, 2.0, 1.0))  # not monotone
    assert math.isnan(convergence.observed_order(1.0, 1.0, 1.0))  # no differences
    assert math.isnan(convergence.richardson(1.0, 2.0, math.nan))
    assert convergence.richardson(1.5, 1.75, 1.0) == pytest.approx(2.0)


@pytest.mark.parametrize("levels", [[20, 40], [20, 10, 40], [20, 40, 100], [1, 2, 4], ["a"]])
def test_bad_levels_are_rejected(levels):
    from uturn_ocp.config import ArgumentError
    with pytest.raises(ArgumentError, match="levels"):
        convergence.check_levels(levels)


@pytest.mark.slow
def test_convergence_command_runs_and_reports_consistent_orders(tmp_path):
    proc = run("convergence", "--model", "bicycle", "--intervals", "15,30,60", "--json",
               "--out", str(tmp_path), "--plot")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    study = data["studies"]["bicycle"]
    levels = study["levels"]
    assert [level["intervals"] for level in levels] == [15, 30, 60]
    assert all(level["success"] for level in levels)
    # the bicycle's steady-state limit a_y,ss in closed form (no load transfer, cos delta -> 1)
    problem = uo.load_problem()
    V = problem.manoeuvre.speed
    ay_ss = steady_state.closed_form(problem, transfer=False).ay
    for level in levels:
        # a 180 deg course change at a_y,ss takes pi V / a_y,ss at least; the transient peak
        # a_y exceeds a_y,ss by well under 1 %, and no turn is tighter than V^2 / a_y,ss
        assert level["final_time"] >= math.pi * V / ay_ss * 0.99
        assert level["effective_radius"] >= V ** 2 / ay_ss * (1 - 1e-3)
    # the order printed is the one the three levels show, and it is a convergence order: the
    # successive differences shrink by 2^p, so the Richardson limit lies beyond the finest
    # level, on the side the sequence moves to, and closer to it than the last step
    T = [level["final_time"] for level in levels]
    p = study["orders"]["final_time"][0]
    assert p is not None and p > 0, study["orders"]
    assert abs(T[1] - T[0]) / abs(T[2] - T[1]) == pytest.approx(2 ** p, rel=1e-9)
    limit = study["extrapolated"]["final_time"]
    assert (limit - T[2]) * (T[2] - T[1]) > 0
    assert abs(limit - T[2]) < abs(T[2] - T[1])
    assert (tmp_path / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "convergence.json").read_text()) == data


@pytest.mark.parametrize("args", [["--intervals", "10,20"], ["--intervals", "10,x,40"],
                                  ["--intervals", "10,20,50"], ["--plot"]])
def test_convergence_bad_input_is_one_line_exit_2(args, cli_here):
    proc = cli_here("convergence", "--model", "bicycle", *args)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_cold_levels_are_the_default_strategy_solves():
    """``chained=False`` solves each level with the default strategy alone: each level equals
    a plain solve at that N."""
    problem = uo.load_problem()
    study = convergence.study(problem, "bicycle", (10, 20, 40), chained=False)
    for level in study.levels:
        plain = uo.solve_models(problem, ("bicycle",), intervals=level.intervals)["bicycle"]
        assert level.success and plain.success
        assert level.final_time == pytest.approx(plain.final_time, rel=1e-9)
        assert level.effective_radius == pytest.approx(plain.effective_radius, rel=1e-9)
    assert all(p > 0 for p in study.orders["final_time"])
    assert "note:" not in convergence_table([study])
