"""The FS-style slalom (``manoeuvre.type: slalom``, ocp/slalom.py): its gates, the oracle (no
offset: the straight run) and the bundled problem solved and verified."""
from __future__ import annotations

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.ocp.slalom import CONE_RADIUS

from helpers import bundled, road as road_of, run_cli, straight_run_times

SLALOM = bundled("nvf_slalom")


def test_the_gates_alternate_and_clear_the_cones():
    problem = uo.load_problem(SLALOM)
    road = road_of(problem)
    m = problem.manoeuvre
    assert road.at == pytest.approx(m.first + m.pitch * np.arange(m.cones))
    assert road.length == pytest.approx(road.at[-1] + m.exit_length)
    offset = road.footprint + CONE_RADIUS
    at = road.at
    # at a cone's line the CG is held beside it, first cone to the car's left (n <= -offset)
    left, right = road.data("left", at), road.data("right", at)
    assert left[0::2] == pytest.approx(-offset) and right[1::2] == pytest.approx(-offset)
    assert right[0::2] == pytest.approx(road.n_room) and left[1::2] == pytest.approx(road.n_room)
    # between the cones only the road's edges
    middle = at + m.pitch / 2
    assert road.data("left", middle) == pytest.approx(road.n_room)
    assert road.data("right", middle) == pytest.approx(road.n_room)
    assert road.breaks == pytest.approx(tuple(at))  # the mesh has nodes on the cones


def test_the_start_weaves_through_every_gate():
    road = road_of(uo.load_problem(SLALOM))
    n = road.centre(road.at)
    assert np.all(n <= road.data("left", road.at)) and np.all(-n <= road.data("right", road.at))


@pytest.mark.parametrize("sets, key", [(["manoeuvre.offset=2.0"], "manoeuvre.offset"),
                                       (["manoeuvre.cones=0"], "manoeuvre.cones"),
                                       (["road.width=1.2"], "road.width")])
def test_a_slalom_the_car_cannot_drive_is_one_line_and_exit_2(sets, key, capsys):
    args = ["solve", SLALOM] + [a for s in sets for a in ("--set", s)]
    code, _, err = run_cli(args, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and key in err, err


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_no_offset_gives_the_straight_run(model):
    """offset 0: a straight line along the cones passes every gate, so the time is the
    acceleration run's over the same 70 m from the same entry speed, on the same mesh (nodes
    on the cones, where the gates hold), to 1e-6."""
    flat = uo.override(uo.load_problem(SLALOM), {"manoeuvre.offset": 0.0})
    slalom, straight = straight_run_times(flat, model, 70, 70.0, 12.0)
    assert slalom == pytest.approx(straight, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["bicycle_free", "four_wheel_free"])
def test_the_bundled_slalom_solves_verifies_and_passes_every_gate(model):
    problem = uo.load_problem(SLALOM)
    result = uo.solve_models(problem, [model])[model]
    assert result.success and result.refinement["converged"]
    check = uo.verify(result, problem)
    assert check.passed, check.reason
    road = road_of(problem)
    t = result.trajectory
    for i, s in enumerate(road.at):
        n = t["n"][int(np.argmin(np.abs(t["s"] - s)))]
        assert (n <= road.data("left", s) + 1e-6) and (-n <= road.data("right", s) + 1e-6), i
