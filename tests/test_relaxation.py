"""Lateral relaxation (models/tyres/relaxation.py, ``tyre.relaxation_length``): each tyre's
transient slip follows its axle's kinematic one through a first-order lag at the wheel's
forward speed, the force follows the transient slip, a steady state is the model's without
the lag, and the lag costs time in proportion to its length where the manoeuvre's end does
not pin the tyres (the free exit, the hairpin's exit line)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import uturn_ocp as uo
from helpers import bundled
from uturn_ocp.config.tir import read_tir
from uturn_ocp.models import TyreModel, registry, steady_state
from uturn_ocp.models.blocks import SIDES, WHEELS
from uturn_ocp.models.tyres import mf61
from uturn_ocp.models.tyres.relaxation import STATES
from uturn_ocp.ocp.uturn import straight_running

SIGMA = 0.2
TIR = bundled("nvf_tir").parent / "tyres" / "fs_10in.tir"


def _model(problem, name):
    return registry.build(name, TyreModel.of(problem.tyre))


def _evaluate(model, problem, values):
    """f's outputs at one sample: every state 0 but ``values`` (a_y and slip ratios 0)."""
    X = [values.get(e.name, 0.0) for e in model.x.entries]
    Z = [values.get(e.name, 0.0) for e in model.z.entries]
    out = model.evaluate(X, np.zeros(model.u.size), Z, model.param_values(problem))
    return model.x.unpack(out["xdot"][0]), model.y.unpack(out["y"][0])


@pytest.mark.parametrize("name, file", [("four_wheel", "nvf"), ("four_wheel_roll", "nvf_roll"),
                                        ("bicycle", "nvf")])
def test_the_force_follows_the_transient_slip_through_a_first_order_lag(name, file):
    """d(alpha')/dt = u (alpha - alpha') / sigma with u = V cos(beta) - r y_w, the wheel's
    forward speed (y_w = +t/2 on the left); each tyre's force is the law's at its transient
    slip, not at the kinematic one."""
    problem = uo.load_problem(bundled(file), {"tyre.relaxation_length": SIGMA})
    model = _model(problem, name)
    assert model.x.names[-4:] == STATES.names
    state = {"beta": 0.02, "r": 0.9, "delta": 0.12, "ay": 9.0,
             **{f"alpha_t_{w}": 0.01 * (i + 1) for i, w in enumerate(WHEELS)}}
    xdot, y = _evaluate(model, problem, state)
    V, q = problem.manoeuvre.speed, model.p.unpack(model.param_values(problem))
    tyre = model.tyre
    for i, w in enumerate(WHEELS):
        track = problem.vehicle.track_front if i < 2 else problem.vehicle.track_rear
        u = V * math.cos(0.02) - SIDES[i] * 0.9 * track / 2
        kinematic = float(y["alpha_f"] if i < 2 else y["alpha_r"])
        assert float(xdot[f"alpha_t_{w}"]) == pytest.approx(
            u * (kinematic - state[f"alpha_t_{w}"]) / SIGMA, rel=1e-12)
        gamma = float(y.get(f"gamma_{w}", 0.0))
        assert float(y[f"Fy_{w}"]) == pytest.approx(
            float(tyre.force(state[f"alpha_t_{w}"], float(y[f"Fz_{w}"]), q, gamma)), rel=1e-12)


def test_the_files_length_is_its_cornering_over_its_carcass_stiffness_at_each_load():
    """``'tir'``: sigma_y = |K_ya(F_z)| / C_y at each tyre's own load (MF-Swift 6.1): the
    four-wheel car's loaded outer tyre relaxes over a longer length than its inner one."""
    problem = uo.load_problem(bundled("nvf_tir"), {"tyre.relaxation_length": "tir"})
    model = _model(problem, "four_wheel")
    xdot, y = _evaluate(model, problem, {"ay": 12.0, "r": 0.5, "alpha_t_fl": 0.05,
                                         "alpha_t_fr": 0.05})
    coefficients = read_tir(TIR).coefficients()
    assert mf61.lateral_relaxation_length(1000.0, coefficients) == pytest.approx(0.2, abs=1e-3)
    V = problem.manoeuvre.speed
    lengths = []
    for i, w in enumerate(("fl", "fr")):
        sigma = mf61.lateral_relaxation_length(float(y[f"Fz_{w}"]), coefficients)
        u = V - SIDES[i] * 0.5 * problem.vehicle.track_front / 2
        assert float(xdot[f"alpha_t_{w}"]) == pytest.approx(
            u * (float(y["alpha_f"]) - 0.05) / sigma, rel=1e-10)
        lengths.append(sigma)
    assert float(y["Fz_fr"]) > float(y["Fz_fl"]) and lengths[1] > lengths[0]


@pytest.mark.parametrize("name, file", [("bicycle", "nvf"), ("four_wheel", "nvf"),
                                        ("four_wheel_roll", "nvf_roll"),
                                        ("four_wheel", "nvf_tir")])
def test_a_steady_turn_is_the_models_without_the_lag(name, file):
    """In a steady turn the transient slip is the kinematic one, so the steady state is the
    model's without the lag, to the solver's tolerance."""
    plain = uo.load_problem(bundled(file))
    lagged = uo.override(plain, {"tyre.relaxation_length": "tir" if file == "nvf_tir" else 0.1})
    a = steady_state.numerical(plain, _model(plain, name))
    b = steady_state.numerical(lagged, _model(lagged, name))
    assert a.success and b.success
    assert b.ay == pytest.approx(a.ay, rel=1e-8)
    assert b.values["alpha_t_rl"] == pytest.approx(b.alpha[1], rel=1e-8)


def test_the_straight_exit_pins_the_chassis_and_leaves_the_tyres():
    """A straight exit ends with beta = r = delta = 0 (``Entry.straight``); the transient slips
    and the roll are free there (docs/tyres.md: what a deflected tyre still does after T
    decays within sigma / u)."""
    lagged = uo.load_problem(bundled("nvf_roll"), {"tyre.relaxation_length": SIGMA})
    assert straight_running(_model(lagged, "four_wheel_roll")) == {
        "beta": 0.0, "r": 0.0, "delta": 0.0}


@pytest.mark.parametrize("overrides, words", [
    ({"tyre.relaxation_length": "tir"}, "needs tyre.tir"),
    ({"tyre.relaxation_length": -0.1}, "must be a length > 0 and <= 2 m, 'tir'"),
    ({"tyre.relaxation_length": "file"}, "must be a length > 0 and <= 2 m, 'tir'"),
])
def test_a_bad_relaxation_length_is_one_line(overrides, words):
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(None, overrides)
    assert err.value.path == "tyre.relaxation_length" and words in str(err.value)
    assert "\n" not in str(err.value)


def test_a_file_without_carcass_stiffness_cannot_give_the_length(tmp_path):
    bare = tmp_path / "bare.tir"
    bare.write_text("".join(line for line in TIR.read_text().splitlines(keepends=True)
                            if not line.startswith("LATERAL_STIFFNESS")))
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(bundled("nvf_tir"), {"tyre.tir": str(bare),
                                             "tyre.relaxation_length": "tir"})
    assert "LATERAL_STIFFNESS" in str(err.value) and "\n" not in str(err.value)


def _gaps(problem_file, model, overrides, sigmas, intervals=40):
    """T(sigma) - T(no lag) [s] on one fixed mesh."""
    base = uo.load_problem(bundled(problem_file), overrides)
    plain = uo.solve(base, model, intervals=intervals)
    assert plain.success
    out = []
    for sigma in sigmas:
        lagged = uo.solve(uo.override(base, {"tyre.relaxation_length": sigma}), model,
                          intervals=intervals)
        assert lagged.success
        out.append(lagged.final_time - plain.final_time)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("problem_file, model, overrides", [
    ("nvf", "bicycle", {"manoeuvre.exit": "free"}),
    ("nvf", "four_wheel", {"manoeuvre.exit": "free"}),
    ("nvf_hairpin", "bicycle_free", {}),
])
def test_the_lag_costs_time_in_proportion_to_its_length(problem_file, model, overrides):
    """A tyre that builds its force over sigma metres turns the car later: T grows, and as
    sigma -> 0 the lagged model's T converges to the model's without the lag, in proportion to
    sigma (measured: +2.2e-3 / +5.6e-4 s at 5 / 1.25 cm, free-exit bicycle U-turn)."""
    coarse, fine = _gaps(problem_file, model, overrides, (0.05, 0.0125))
    assert 0 < fine < coarse
    assert coarse / fine == pytest.approx(4.0, rel=0.15)


def test_a_carcass_stiffness_that_vanishes_with_load_is_one_line(tmp_path):
    """C_y = LATERAL_STIFFNESS (1 + PCFY1 dfz + ...) must stay positive at every load the car
    can reach, or the file gives no relaxation length there."""
    soft = tmp_path / "soft.tir"
    text = TIR.read_text()
    assert "PCFY1                    = 0\n" in text
    soft.write_text(text.replace("PCFY1                    = 0\n",
                                 "PCFY1                    = -0.6\n"))
    with pytest.raises(uo.ProblemError) as err:
        uo.load_problem(bundled("nvf_tir"), {"tyre.tir": str(soft),
                                             "tyre.relaxation_length": "tir"})
    assert "carcass stiffness C_y at every load" in str(err.value)
    assert "\n" not in str(err.value)
