"""The ISO 3888-2 double lane change (``manoeuvre.type: lane_change``, ocp/lane_change.py): its
track from the car's width, the oracle (huge lanes: the straight run), and the bundled problem
solved and verified."""
from __future__ import annotations

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.solve import nlp

from helpers import bundled, road as road_of, run_cli, straight_run_times

LANE_CHANGE = bundled("nvf_lane_change")


def test_the_track_is_iso_3888_2_for_the_cars_width():
    problem = uo.load_problem(LANE_CHANGE)
    road = road_of(problem)
    v = problem.vehicle
    b = max(v.track_front, v.track_rear) + 2 * problem.road.margin  # the car's width
    assert road.length == pytest.approx(61.0)
    assert np.diff(road.ends) == pytest.approx([12.0, 13.5, 11.0, 12.5, 12.0])
    width = road.upper - road.lower
    assert width[0] == pytest.approx(1.1 * b + 0.25)
    assert width[2] == pytest.approx(b + 1.0)
    assert width[4] == pytest.approx(max(1.3 * b + 0.25, 3.0))
    assert road.lower[2] == pytest.approx(road.upper[0] + 1.0)  # 1 m beside lane 1
    assert road.lower[4] == pytest.approx(road.lower[0])         # back on lane 1's right edge
    assert road.lower[0] == pytest.approx(-road.upper[0])        # lane 1 on the centre line
    # the CG's room in each lane: the footprint (half the car) inside the edges
    middle = (road.ends[:-1] + road.ends[1:]) / 2
    assert road.data("left", middle) == pytest.approx(road.upper - b / 2)
    assert road.data("right", middle) == pytest.approx(-road.lower - b / 2)
    assert road.breaks == pytest.approx(tuple(road.ends[1:-1]))


def test_extra_width_widens_every_lane_about_its_centre():
    problem = uo.load_problem(LANE_CHANGE)
    iso, wide = road_of(problem), road_of(uo.override(problem, {"manoeuvre.extra_width": 4.0}))
    for k in (0, 2, 4):
        assert wide.upper[k] - wide.lower[k] == pytest.approx(iso.upper[k] - iso.lower[k] + 4)
        assert wide.upper[k] + wide.lower[k] == pytest.approx(iso.upper[k] + iso.lower[k])


def test_the_start_runs_in_every_lane():
    problem = uo.load_problem(LANE_CHANGE)
    road = road_of(problem)
    for k in (0, 2, 4):
        s = np.linspace(road.ends[k] + 1e-6, road.ends[k + 1], 50)
        n = road.centre(s)
        assert np.all(n < road.upper[k] - road.footprint) and \
            np.all(n > road.lower[k] + road.footprint), k


@pytest.mark.parametrize("key, value", [("extra_width", "-1"), ("extra_width", "'wide'"),
                                        ("extra_width", "1000"), ("objective", "fastest"),
                                        ("objective", "1")])
def test_a_bad_lane_change_value_is_one_line_and_exit_2(key, value, capsys):
    code, _, err = run_cli(["solve", LANE_CHANGE, "--set", f"manoeuvre.{key}={value}"],
                           capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and key in err, err


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_huge_lanes_give_the_straight_run(model):
    """With lanes 100 m wider the lane change is a straight line: the acceleration run over
    the same 61 m from the same entry speed, on the same mesh, to 1e-6."""
    wide = uo.override(uo.load_problem(LANE_CHANGE), {"manoeuvre.extra_width": 100.0})
    lane_change, straight = straight_run_times(wide, model, 40, 61.0, 15.0)
    assert lane_change == pytest.approx(straight, rel=1e-6)


@pytest.mark.slow
def test_the_bundled_lane_change_solves_verifies_and_keeps_to_the_lanes():
    problem = uo.load_problem(LANE_CHANGE)
    results = uo.solve_models(problem)
    road = road_of(problem)
    for name, result in results.items():
        assert result.success, name
        check = uo.verify(result, problem)
        assert check.passed, (name, check.reason)
        s, n = result.trajectory["s"], result.trajectory["n"]
        left, right = road.data("left", s), road.data("right", s)
        assert np.all(n <= left + 1e-6) and np.all(-n <= right + 1e-6), name
        assert np.max(n) > road.lower[2]  # it did change lanes


COAST = {"manoeuvre.objective": "max_entry_speed"}


def test_the_coasting_run_frees_the_entry_speed_and_holds_the_forces_at_zero():
    """max_entry_speed: V at the entry line a global variable (maximised), the drive and
    brake forces zero at the entry line and their rates zero on every interval."""
    from uturn_ocp.ocp import manoeuvre
    problem = uo.override(uo.load_problem(LANE_CHANGE), COAST)
    coast = manoeuvre(problem)
    assert coast.coasting and not manoeuvre(uo.load_problem(LANE_CHANGE)).coasting
    tr = nlp.transcription(problem, "bicycle_free", 8)
    assert "V_entry" in tr.ocp.globals.names
    for force in ("F_drive", "F_brake"):
        assert tr.ocp.initial[force] == 0.0
        rate = tr.index["U"][:, tr.model.u.index(f"{force}_rate")]
        assert np.all(tr.lbw[rate] == 0) and np.all(tr.ubw[rate] == 0)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_coasting_down_huge_lanes_is_the_closed_form_roll_out(model):
    """With lanes 100 m wider nothing limits the entry speed but its bound, and the car rolls
    straight down the 61 m against rolling resistance alone (no aero in this car):
    V(s)^2 = V0^2 - 2 c_rr g s, T = (V0 - V(61 m)) / (c_rr g), to 1e-6."""
    problem = uo.override(uo.load_problem(LANE_CHANGE),
                          {**COAST, "manoeuvre.extra_width": 100.0,
                           "manoeuvre.entry_speed": 20.0, "transcription.place": False})
    r = nlp.solve(problem, model)
    assert r.success, r.status
    a = problem.vehicle.rolling_resistance * 9.81
    V0 = 20.0
    V1 = np.sqrt(V0 ** 2 - 2 * a * 61.0)
    assert r.metrics()["entry_speed"] == pytest.approx(V0, rel=1e-6)
    assert r.final_time == pytest.approx((V0 - V1) / a, rel=1e-6)


@pytest.mark.slow
def test_the_four_wheel_car_coasts_through_slower_than_the_bicycle():
    """The highest coasting entry speed through the ISO track, both models on the same fixed
    mesh (N = 40): the four-wheel car, whose lateral load transfer costs axle grip, gets
    through at a lower speed than the bicycle (the tool's point), neither at the search's
    upper bound, and both well above the minimum-time run's 15 m/s entry."""
    problem = uo.override(uo.load_problem(LANE_CHANGE),
                          {**COAST, "manoeuvre.entry_speed": 60.0,
                           "transcription.place": False})
    speeds = {}
    for model in ("bicycle_free", "four_wheel_free"):
        r = nlp.solve(problem, model)
        assert r.success, (model, r.status)
        speeds[model] = r.metrics()["entry_speed"]
        assert 20.0 < speeds[model] < 59.0, speeds
    assert speeds["four_wheel_free"] < speeds["bicycle_free"], speeds
