"""The optimal U-turn: physics checks on solved problems, not stored numbers."""
import math

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis.results import result_of
from uturn_ocp.models import WHEELS
from uturn_ocp.solve import nlp

from helpers import BUNDLED

NVF = uo.load_problem()
UTURNS = {name: problem for name, path in BUNDLED.items()
          if (problem := uo.load_problem(path)).manoeuvre.type == "uturn"}
"""The bundled U-turn problems (the free-speed ones are tests/test_free_speed.py's)."""
SLIP_LIMIT = NVF.tyre.law.alpha_peak  # the magic formula's stable side


@pytest.fixture(scope="module")
def nvf_results():
    return uo.solve_models(NVF)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(UTURNS))
def test_four_wheel_turns_wider_than_bicycle_and_near_steady_state(name):
    results = uo.solve_models(UTURNS[name])
    for r in results.values():
        assert r.success, (r.model, r.status)
        # a transient entry and exit can only widen the steady-state half circle ...
        assert r.effective_radius >= r.steady_state_radius * (1 - 1e-3)
        # ... and only by a few percent
        assert r.effective_radius <= r.steady_state_radius * 1.03
    assert results["four_wheel"].effective_radius > results["bicycle"].effective_radius


@pytest.mark.slow
@pytest.mark.parametrize("limit", [{"vehicle.cg_height": 0.0},
                                   {"tyre.grip.k_mu": 0.0, "vehicle.load_transfer_front": 1e-6,
                                    "vehicle.cg_height": 0.15}])
def test_four_wheel_reproduces_bicycle_without_load_transfer_effect(limit):
    """No transfer, or grip proportional to load with the transfer on the rear axle (the
    front's would turn the car through the steered track's moment, docs/model.md §7): the
    four-wheel model is the bicycle."""
    problem = uo.override(NVF, limit)
    bike, four = uo.solve(problem, "bicycle"), uo.solve(problem, "four_wheel")
    assert bike.success and four.success
    assert four.effective_radius == pytest.approx(bike.effective_radius, rel=1e-6)
    assert four.final_time == pytest.approx(bike.final_time, rel=1e-6)


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_solution_meets_boundary_conditions_and_limits(nvf_uturn, model):
    r = result_of(nvf_uturn[model])
    t = r.trajectory
    v = NVF.vehicle
    for key in ("x", "y", "psi", "beta", "r", "delta"):
        assert t[key][0] == 0.0
    assert r.course_angle[-1] == pytest.approx(math.pi, abs=1e-8)
    for key in ("beta", "r", "delta"):
        assert t[key][-1] == pytest.approx(0.0, abs=1e-9)
    tol = 1e-7
    assert np.all(np.abs(t["delta"]) <= v.max_steer + tol)
    assert np.all(np.abs(t["delta_rate"]) <= v.max_steer_rate + tol)
    assert np.all(np.abs(t["alpha_f"]) <= SLIP_LIMIT + tol)
    assert np.all(np.abs(t["alpha_r"]) <= SLIP_LIMIT + tol)
    for w in WHEELS:
        assert np.all(t[f"Fz_{w}"] >= -tol)
        assert np.all(np.abs(t[f"Fy_{w}"]) <= t[f"D_{w}"] * (1 + tol))
    assert r.max_lateral_acceleration <= 1.02 * r.steady_state_lateral_acceleration


@pytest.mark.slow
def test_narrowest_road_objective(nvf_results):
    problem = uo.override(NVF, {"manoeuvre.objective": "width"})
    # the default starts and the time optimum (other_objective) as a fourth
    r = uo.solve_models(problem, ["four_wheel"], starts=4)["four_wheel"]
    assert r.success, r.status
    y = r.trajectory["y"]
    assert y.min() >= -1e-8
    # no wider than the minimum-time turn's, to 1 mm: the width problem is a local optimum too
    # (with the steered track's moment its best start lands 0.3 mm above the time optimum's)
    assert r.width <= nvf_results["four_wheel"].width + 1e-3
    assert r.width >= 2 * r.steady_state_radius * (1 - 1e-3)
    # no stretched, under-resolved turn: about as long as the minimum-time one
    assert r.final_time < 1.2 * nvf_results["four_wheel"].final_time


@pytest.mark.slow
def test_free_exit_is_faster_than_straight_exit(nvf_results):
    free = uo.solve(uo.override(NVF, {"manoeuvre.exit": "free"}), "four_wheel")
    assert free.success
    assert free.final_time < nvf_results["four_wheel"].final_time


@pytest.mark.slow
def test_legendre_and_radau_agree(nvf_results):
    legendre = uo.solve(uo.override(NVF, {"transcription.scheme": "legendre"}), "four_wheel")
    assert legendre.success
    assert legendre.effective_radius == pytest.approx(
        nvf_results["four_wheel"].effective_radius, rel=0.01)


@pytest.mark.slow
def test_wheel_lift_bounds_a_tall_car():
    tall = uo.override(NVF, {"vehicle.cg_height": 0.6})
    r = uo.solve(tall, "four_wheel")
    assert r.success, r.status
    assert r.limited_by == "wheel_lift" and r.steady_state_limited_by == "wheel_lift"
    assert r.min_wheel_load == pytest.approx(0.0, abs=1e-3 * 400 * 9.81)


def test_solver_failure_is_a_status_not_an_exception():
    r = uo.solve(uo.override(NVF, {"solver.max_iter": 3}), "four_wheel")
    assert not r.success
    assert r.status == "Maximum_Iterations_Exceeded"
    assert "iteration" in r.message


@pytest.mark.slow
def test_one_build_serves_every_parameter_set():
    heavy = uo.override(NVF, {"vehicle.mass": 450.0, "manoeuvre.speed": 11.0})
    assert nlp.built(NVF, "four_wheel") is nlp.built(heavy, "four_wheel")
    light, heavy_r = uo.solve(NVF, "four_wheel"), uo.solve(heavy, "four_wheel")
    assert heavy_r.success and heavy_r.effective_radius > light.effective_radius


@pytest.mark.slow
def test_warm_start_from_a_neighbour_reaches_the_same_optimum():
    """At 340-345 kg the four-wheel turn has one optimum (at 400-405 kg a warm start can
    settle on a better, distinct one: docs/sweeps.md), so warm and cold must agree."""
    start = uo.solve(uo.override(NVF, {"vehicle.mass": 340.0}), "four_wheel")
    neighbour = uo.override(NVF, {"vehicle.mass": 345.0})
    cold = uo.solve(neighbour, "four_wheel")
    warm = uo.solve(neighbour, "four_wheel", warm_start=start)
    assert start.success and cold.success and warm.success
    assert warm.attempts == ("warm",) and warm.iterations < cold.iterations
    assert warm.final_time == pytest.approx(cold.final_time, rel=1e-6)
    assert warm.effective_radius == pytest.approx(cold.effective_radius, rel=1e-6)
