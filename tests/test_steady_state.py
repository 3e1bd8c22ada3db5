"""Steady-state limit: closed form against the model's own numerical steady state."""
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.models import TyreModel, build, steady_state

G = 9.81
NVF = uo.load_problem()


def numerical(problem, model):
    return steady_state.numerical(problem, build(model, TyreModel.of(problem.tyre)))


def closed_form(problem, model):
    return steady_state.closed_form(problem, transfer=model == "four_wheel")


@pytest.mark.parametrize("model, cg_height", [("bicycle", h) for h in (0.0, 0.2, 0.3, 0.4)]
                         + [("four_wheel", 0.0)])
def test_rear_limited_closed_form_matches_numerics(model, cg_height):
    """The NVF bicycle is rear-limited. In steady state F_yr = m a_y a / L exactly (r_dot = 0
    with beta_dot = 0), whatever delta is, so the closed form's only approximation (cos delta
    -> 1) does not enter: they agree to the NLP tolerance (1e-8 relative). So does the
    four-wheel model without load transfer (h = 0: equal loads left and right, so the steered
    front track adds no yaw moment)."""
    problem = uo.override(NVF, {"vehicle.cg_height": cg_height})
    closed = closed_form(problem, model)
    numeric = numerical(problem, model)
    assert numeric.success and closed.valid
    assert numeric.limited_by == "rear_grip"
    assert numeric.ay == pytest.approx(closed.ay, rel=1e-8)
    assert numeric.radius == pytest.approx(10.0 ** 2 / closed.ay, rel=1e-8)


@pytest.mark.parametrize("model", ["bicycle", "four_wheel"])
def test_front_limited_closed_form_within_the_cos_delta_approximation(model):
    """A front-heavy car is front-limited: in steady state F_yf cos delta = m a_y b / L (less
    the steered track's moment over a, for the four-wheel model), so the front must give more
    than the closed form (cos delta -> 1, no track moment) asks: the numerical limit is below
    the closed form. For the bicycle (static loads, no track moment) it is above closed * cos
    delta less 1 % (the optimum sits just below the front tyre's peak: more steer costs more
    cos delta than it gains force) and at most closed * cos delta."""
    problem = uo.override(NVF, {"vehicle.weight_front": 0.6})
    closed = closed_form(problem, model)
    numeric = numerical(problem, model)
    assert numeric.success and numeric.limited_by == "front_grip"
    assert numeric.ay < closed.ay
    if model == "bicycle":  # static loads: the bound is exact
        assert 0.99 * closed.ay * np.cos(numeric.delta) <= numeric.ay
        assert numeric.ay <= closed.ay * np.cos(numeric.delta) * (1 + 1e-9)


def test_bicycle_limit_is_mu_of_the_limiting_axle():
    c = closed_form(NVF, "bicycle")
    mu0, k = 1.8, 0.2 / 1000
    assert c.front == pytest.approx(mu0 - k * 824.04)
    assert c.rear == pytest.approx(mu0 - k * 1137.96)
    assert c.ay == pytest.approx(G * c.rear)


def test_without_load_sensitivity_only_the_track_moment_tells_the_models_apart():
    """The closed form: load transfer lowers the limit. With a linear grip curve the axle's
    force does not depend on how its load is shared, so at the four-wheel steady state the
    bicycle's axle forces and a_y are the same, and the yaw accelerations differ by exactly
    the steered front track's moment (t_f/2) sin delta (F_y,fl - F_y,fr) / I_z."""
    bike, four = (closed_form(NVF, m).ay for m in ("bicycle", "four_wheel"))
    assert four < bike
    linear = uo.override(NVF, {"tyre.grip.k_mu": 0.0})
    ss = numerical(linear, "four_wheel")
    assert ss.success
    tyre = TyreModel.of(linear.tyre)
    x = [0.0, 0.0, 0.0, ss.beta, ss.r, ss.delta]
    out = {}
    for name in ("bicycle", "four_wheel"):
        model = build(name, tyre)
        res = model.f(x=x, u=0.0, z=ss.ay, p=model.param_values(linear))
        out[name] = (np.asarray(res["xdot"]).ravel(), model.y.unpack(res["y"]))
    (xb, yb), (xf, yf) = out["bicycle"], out["four_wheel"]
    for axle in (("fl", "fr"), ("rl", "rr")):
        assert sum(yf[f"Fy_{w}"] for w in axle) == pytest.approx(
            sum(yb[f"Fy_{w}"] for w in axle), rel=1e-10)
    track = linear.vehicle.track_front / 2 * np.sin(ss.delta) * (yf["Fy_fl"] - yf["Fy_fr"])
    assert xf[4] - xb[4] == pytest.approx(track / linear.vehicle.yaw_inertia, rel=1e-9)
    assert abs(track) > 50.0  # [N m]: not negligible
    np.testing.assert_allclose(xf[:4], xb[:4], rtol=1e-10, atol=1e-12)


def test_wheel_lift_is_diagnosed():
    tall = uo.override(NVF, {"vehicle.cg_height": 0.6})
    numeric = numerical(tall, "four_wheel")
    assert numeric.success and numeric.limited_by == "wheel_lift"
    assert min(numeric.Fz) == pytest.approx(0, abs=1e-3)
    assert not closed_form(tall, "four_wheel").valid
