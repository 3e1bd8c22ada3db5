"""Model blocks at hand-computed states: slips, static loads, load transfer, chassis."""
import math

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.models import TyreModel, WHEELS, blocks, build

G = 9.81
NVF = uo.load_problem()
TYRE = TyreModel.of(NVF.tyre)


def evaluate(name, x, z, problem=NVF, u=0.0):
    """The model's outputs at one state, grouped: xdot, alg, alpha (f, r), and Fz, Fy, D per
    wheel (fl, fr, rl, rr)."""
    model = build(name, TYRE)
    out = model.f(x=x, u=u, z=z, p=model.param_values(problem))
    y = model.y.unpack(out["y"])
    return {"xdot": np.asarray(out["xdot"]).ravel(), "alg": np.asarray(out["alg"]).ravel(),
            "alpha": np.array([y["alpha_f"], y["alpha_r"]]),
            **{k: np.array([y[f"{k}_{w}"] for w in WHEELS]) for k in ("Fz", "Fy", "D")}}


def test_models_are_named_functions_without_free_symbols():
    for name in ("bicycle", "four_wheel"):
        model = build(name, TYRE)
        f = model.f
        assert f.name() == name
        assert f.name_in() == ["x", "u", "z", "p"]
        assert f.name_out() == ["xdot", "alg", "h", "h_scale", "y"]
        assert not f.has_free()
        assert model.x.names == ("x", "y", "psi", "beta", "r", "delta")
        assert [f.size1_in(i) for i in range(4)] == [model.x.size, model.u.size, model.z.size,
                                                     model.p.size]
        assert f.size1_out(4) == model.y.size


def test_static_loads_are_the_papers_824_and_1138_newtons():
    out = evaluate("bicycle", [0, 0, 0, 0, 0, 0], 0.0)
    np.testing.assert_allclose(out["Fz"], [824.04, 824.04, 1137.96, 1137.96])


def test_slip_angles_at_a_hand_computed_state():
    beta, r, delta, V = 0.03, 1.2, 0.2, 10.0
    a, b = 0.58 * 1.53, 0.42 * 1.53
    out = evaluate("bicycle", [1, 2, 0.3, beta, r, delta], 0.0)
    alpha_f = delta - math.atan((V * math.sin(beta) + a * r) / (V * math.cos(beta)))
    alpha_r = -math.atan((V * math.sin(beta) - b * r) / (V * math.cos(beta)))
    np.testing.assert_allclose(out["alpha"], [alpha_f, alpha_r], rtol=1e-12)


def test_load_transfer_at_1_2_g():
    ay = 1.2 * G
    # per wheel: lambda_f m a_y h / t_f and (1 - lambda_f) m a_y h / t_r
    dFf, dFr = 0.42 * 400 * ay * 0.30 / 1.20, 0.58 * 400 * ay * 0.30 / 1.20
    out = evaluate("four_wheel", [0, 0, 0, 0.02, 1.0, 0.15], ay)
    np.testing.assert_allclose(out["Fz"], [824.04 - dFf, 824.04 + dFf, 1137.96 - dFr,
                                           1137.96 + dFr])
    assert out["Fz"].sum() == pytest.approx(400 * G)
    q = {"m": 400.0, "h": 0.3, "tf": 1.2, "tr": 1.2, "lambda_f": 0.7}
    front, rear = blocks.lateral_load_transfer(ay, q)
    assert float(front) / (float(front) + float(rear)) == pytest.approx(0.7)


def test_chassis_equations_and_algebraic_loop():
    x = [3.0, 1.0, 0.4, 0.05, 1.3, 0.18]
    bike = evaluate("bicycle", x, 0.0, u=0.7)
    Fyf, Fyr = bike["Fy"][0] + bike["Fy"][1], bike["Fy"][2] + bike["Fy"][3]
    ay = (Fyf * math.cos(0.18) + Fyr) / 400
    a, b = 0.58 * 1.53, 0.42 * 1.53
    expected = [10 * math.cos(0.45), 10 * math.sin(0.45), 1.3, ay / 10 - 1.3,
                (a * Fyf * math.cos(0.18) - b * Fyr) / 110, 0.7]
    np.testing.assert_allclose(bike["xdot"], expected, rtol=1e-12)
    assert bike["alg"][0] == pytest.approx(-ay)  # alg = z - a_y with z = 0
    assert evaluate("bicycle", x, ay)["alg"][0] == pytest.approx(0, abs=1e-12)


def test_steered_front_track_adds_its_yaw_moment_to_the_four_wheel_model():
    """r' = (a F_yf cos delta - b F_yr + (t_f/2) sin delta (F_y,fl - F_y,fr)) / I_z: in a left
    turn the loaded outer (right) front tyre pulls harder, its force's backward component on
    the right of the CG turns the car right (the term < 0). The bicycle's equal tyre forces
    cancel it."""
    x = [0.0, 0.0, 0.0, 0.02, 1.0, 0.15]
    ay = 1.2 * G
    four = evaluate("four_wheel", x, ay)
    Fy = four["Fy"]
    a, b, t_f, delta = 0.58 * 1.53, 0.42 * 1.53, 1.20, 0.15
    track = t_f / 2 * math.sin(delta) * (Fy[0] - Fy[1])
    assert track < -0.01 * abs(a * (Fy[0] + Fy[1]) * math.cos(delta))  # sign and size
    expected = (a * (Fy[0] + Fy[1]) * math.cos(delta) - b * (Fy[2] + Fy[3]) + track) / 110
    assert four["xdot"][4] == pytest.approx(expected, rel=1e-12)
    bike = evaluate("bicycle", x, ay)
    assert bike["Fy"][0] == bike["Fy"][1]


def test_steady_circle_balances_the_track_moment():
    """At the four-wheel steady-state limit the yaw moment, the track's term included, is zero,
    and the term is not: dropping it would leave r' of its size."""
    from uturn_ocp.models.steady_state import numerical
    model = build("four_wheel", TYRE)
    ss = numerical(NVF, model)
    assert ss.success
    x = [0.0, 0.0, 0.0, ss.beta, ss.r, ss.delta]
    out = evaluate("four_wheel", x, ss.ay)
    assert abs(out["xdot"][4]) < 1e-8
    Fy = out["Fy"]
    track = 1.20 / 2 * math.sin(ss.delta) * (Fy[0] - Fy[1]) / 110
    assert abs(track) > 1e-3  # [rad/s^2]


def test_four_wheel_equals_bicycle_without_load_transfer():
    flat = uo.override(NVF, {"vehicle.cg_height": 0.0})
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform([-5, -5, -1, -0.1, -2, -0.4], [5, 5, 1, 0.1, 2, 0.4])
        z = rng.uniform(-15, 15)
        bike, four = evaluate("bicycle", x, z, flat), evaluate("four_wheel", x, z, flat)
        for key in ("xdot", "alg", "alpha", "Fz", "Fy"):
            np.testing.assert_allclose(four[key], bike[key], rtol=1e-12, atol=1e-12)


def test_load_transfer_loses_axle_grip():
    """The paper's argument: with a concave D, the axle's two tyres give less than 2 D(N)."""
    out = evaluate("four_wheel", [0, 0, 0, 0, 0, 0], 1.2 * G)
    static = evaluate("bicycle", [0, 0, 0, 0, 0, 0], 1.2 * G)
    assert out["D"][0] + out["D"][1] < static["D"][0] + static["D"][1]
    assert out["D"][2] + out["D"][3] < static["D"][2] + static["D"][3]
    # for D = mu0 F - k F^2 the loss is exactly 2 k dF^2 per axle
    k = 0.2 / 1000
    dFf = 0.42 * 400 * 1.2 * G * 0.30 / 1.20
    loss = static["D"][0] + static["D"][1] - out["D"][0] - out["D"][1]
    assert loss == pytest.approx(2 * k * dFf ** 2, rel=1e-10)
