"""The free-speed four-wheel model with roll and pitch (models/four_wheel_roll_free.py,
models/suspension.py): its steady circle is the quasi-static model's with the suspension's
split, its steady pitch transfer is the quasi-static one for any anti fractions, its pitch and
roll modes are the closed-form oscillators, a stiff suspension gives the quasi-static hairpin,
the skidpad is its steady circle, and every free-speed manoeuvre verifies."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.config.errors import ProblemError
from uturn_ocp.models import TyreModel, registry
from uturn_ocp.models.blocks import (G, free_speed_loads, lateral_load_transfer,
                                     longitudinal_load_transfer)
from uturn_ocp.models.free_steady import steady_circle
from uturn_ocp.models.suspension import (anti_fraction, pitch_damping, pitch_inertia,
                                         pitch_load_transfer, pitch_stiffness, pitch_steady,
                                         roll_damping, roll_steady, roll_stiffness, sprung_mass,
                                         values)

from helpers import bundled, road as road_of

ROLL = "four_wheel_roll_free"
ROLL_HAIRPIN = bundled("nvf_roll_hairpin")


@pytest.fixture(scope="module")
def problem():
    return uo.load_problem(ROLL_HAIRPIN)


def with_suspension(name: str):
    """The bundled free-speed problem ``name`` with nvf_roll_hairpin's suspension."""
    suspension = uo.load_problem(ROLL_HAIRPIN).vehicle.suspension.model_dump()
    return uo.override(uo.load_problem(bundled(name)), {"vehicle.suspension": suspension})


def _model(problem, name=ROLL):
    return registry.build(name, TyreModel.of(problem.tyre))


def _at(model, p, states: dict, algebraics: dict, kappa: float = 0.0):
    """Every output of ``model`` at one point (states and algebraics by name, the rest 0)."""
    P = model.p.unpack(p)
    P["kappa"] = kappa
    x = model.x.pack(states, default=0.0)
    z = model.z.pack(algebraics, default=0.0)
    out = model.evaluate(x, np.zeros(model.u.size), z, model.p.pack(P))
    return {k: v.ravel() for k, v in out.items()}


def test_the_steady_circle_is_the_quasi_static_one_with_the_suspensions_split(problem):
    """The steady circle of the roll-and-pitch model (closed-form steady loads) is an
    equilibrium of the model's own equations: with phi = its roll gradient times a_y, theta
    the steady pitch at a_x and both rates 0, every state derivative and the algebraic
    residuals vanish and the loads are the circle's, which are the quasi-static loads with
    lambda_f and h_eq of roll_steady in the lateral transfer and the quasi-static longitudinal
    transfer; 1e-9. The quasi-static four-wheel model with that lambda_f and CG height h_eq
    has the same loads at that state but for the longitudinal transfer its h_eq adds,
    m a_x (h_eq - h) / L (a_x = -a_y tan(beta) on the circle, -1.2 m/s^2 at beta = 0.09),
    to 1e-9; its steady speed is within 5e-4 (measured 2.5e-4)."""
    model = _model(problem)
    R = road_of(problem).centre_radius
    circle = steady_circle(problem, model, R)
    assert circle.success
    p = model.param_values(problem)
    q = model.p.unpack(p)
    gradient, lam, h_eq = roll_steady(values(problem))
    anti = anti_fraction(circle.F_drive, 0.0, q)
    states = {"V": circle.V, "beta": circle.beta, "xi": -circle.beta, "r": circle.V / R,
              "delta": circle.delta, "F_drive": circle.F_drive, "phi": gradient * circle.ay,
              "theta": pitch_steady(circle.ax, anti, q)}
    out = _at(model, p, states, {"ax": circle.ax, "ay": circle.ay}, 1 / R)
    xdot = model.x.unpack(out["xdot"])
    for name in ("n", "xi", "V", "beta", "r", "phi", "phi_rate", "theta", "theta_rate"):
        assert abs(xdot[name]) < 1e-9 * max(1.0, abs(states.get(name, 0.0))), name
    assert np.max(np.abs(out["alg"])) < 1e-9
    Fz = np.array([out["y"][model.y.index(f"Fz_{w}")] for w in ("fl", "fr", "rl", "rr")])
    assert Fz == pytest.approx(np.array(circle.Fz), rel=1e-9)
    quasi = np.asarray(free_speed_loads(circle.ax, circle.ay, circle.V, circle.beta, q,
                                        False)).ravel()
    dFf, dFr = lateral_load_transfer(circle.ay, {**q, "lambda_f": lam, "h": h_eq})
    quasi += np.array([-dFf, dFf, -dFr, dFr])
    assert Fz == pytest.approx(quasi, rel=1e-9)
    rigid = uo.override(problem, {"vehicle.load_transfer_front": float(lam),
                                  "vehicle.cg_height": float(h_eq)})
    quasi_model = _model(rigid, "four_wheel_free")
    out = _at(quasi_model, quasi_model.param_values(rigid), states,
              {"ax": circle.ax, "ay": circle.ay}, 1 / R)
    Fz_rigid = np.array([out["y"][quasi_model.y.index(f"Fz_{w}")]
                         for w in ("fl", "fr", "rl", "rr")])
    d = q["m"] * circle.ax * (h_eq - q["h"]) / (2 * q["L"])
    assert Fz_rigid == pytest.approx(Fz + np.array([-d, -d, d, d]), rel=1e-9)
    other = steady_circle(rigid, quasi_model, R)
    assert other.V == pytest.approx(circle.V, rel=5e-4)


@pytest.mark.parametrize("anti_dive, anti_squat", [(0.0, 0.0), (0.25, 0.15), (1.0, 0.6),
                                                   (0.37, 1.0)])
def test_the_steady_pitch_transfers_the_quasi_static_load_for_any_anti_fractions(
        problem, anti_dive, anti_squat):
    """With the pitch settled (theta at its steady value, no rate) the longitudinal transfer
    through the unsprung masses, the links and the springs is (m a_x h + F_D,x h_cp) / L,
    braking, driving, coasting and with both forces, to 1e-12, whatever A_d and A_s; and so
    are the model's loads at that state the steady loads."""
    case = uo.override(problem, {"vehicle.suspension.anti_dive": anti_dive,
                                 "vehicle.suspension.anti_squat": anti_squat,
                                 "vehicle.aero.drag_area": 1.2, "vehicle.aero.lift_area": 3.0,
                                 "vehicle.aero.cp_height": 0.4})
    model = _model(case)
    p = model.param_values(case)
    q = model.p.unpack(p)
    for ax, F_drive, F_brake in ((-12.0, 0.0, 5000.0), (7.0, 3000.0, 0.0), (-0.3, 0.0, 0.0),
                                 (2.0, 150.0, 60.0)):
        anti = float(anti_fraction(F_drive, F_brake, q))
        drag_x = 180.0
        theta = pitch_steady(ax, anti, q)
        dx = float(pitch_load_transfer(theta, 0.0, ax, anti, drag_x, q))
        assert dx == pytest.approx(float(longitudinal_load_transfer(ax, drag_x, q)), rel=1e-12)
        V, beta, ay = 20.0, 0.02, 5.0
        states = {"V": V, "beta": beta, "F_drive": F_drive, "F_brake": F_brake,
                  "phi": roll_steady(q)[0] * ay, "theta": theta}
        out = _at(model, p, states, {"ax": ax, "ay": ay})
        Fz = out["y"][model.y.slice("Fz_fl").start:][:4]
        steady = np.asarray(model.traits["steady_loads"](ax, ay, V, beta, q)).ravel()
        assert Fz == pytest.approx(steady, rel=1e-12)
        xdot = model.x.unpack(out["xdot"])
        assert abs(xdot["theta_rate"]) < 1e-12 and abs(xdot["phi_rate"]) < 1e-12
    if anti_dive == anti_squat == 1.0:
        assert pitch_steady(-10.0, 1.0, q) == 0.0


def _modes(model, p, V: float = 10.0):
    """{(state, rate): (omega_n [rad/s], zeta [-])} from the eigenvalues of the Jacobian of
    the time derivatives (d/ds times V on a straight) of each pair, the algebraics held."""
    x, z = ca.SX.sym("x", model.x.size), ca.SX.sym("z", model.z.size)
    xdot = model.f(x=x, u=ca.DM.zeros(model.u.size), z=z, p=p)["xdot"]
    point = model.x.pack({"V": V}, default=0.0)
    out = {}
    for pair in (("phi", "phi_rate"), ("theta", "theta_rate")):
        rows = [model.x.index(n) for n in pair]
        J = ca.Function("J", [x, z], [ca.jacobian(xdot[rows], x[rows])])
        eig = np.linalg.eigvals(V * np.asarray(J(point, np.zeros(model.z.size))))
        omega = math.sqrt(abs(np.prod(eig)))
        out[pair] = (omega, -np.sum(eig).real / (2 * omega))
    return out


@pytest.mark.parametrize("changes", [{}, {"vehicle.suspension.damping_front": 300.0,
                                          "vehicle.suspension.damping_rear": 500.0,
                                          "vehicle.suspension.wheel_rate_rear": 30000.0,
                                          "vehicle.suspension.pitch_inertia": 90.0}],
                         ids=["bundled", "soft"])
def test_the_linearised_pitch_and_roll_are_the_closed_form_oscillators(problem, changes):
    """Pitch: I_theta theta'' + C_theta theta' + K_theta theta = 0 with K_theta = 2 (k_wf a_e^2
    + k_wr b_e^2), C_theta likewise, I_theta = I_ys + m_s (h_s^2 + (a_s - a_e)^2), about the
    elastic centre (k_wf a_e = k_wr b_e); roll as at constant speed. The model's linearised
    frequencies and damping ratios equal the closed forms to 1e-6 (and the anti fractions do
    not enter them)."""
    case = uo.override(problem, changes)
    model = _model(case)
    p = model.param_values(case)
    q = model.p.unpack(p)
    m_s, a_s, h_s, h_ra = sprung_mass(q)
    a_e = q["L"] * q["k_wr"] / (q["k_wf"] + q["k_wr"])
    assert q["k_wf"] * a_e == pytest.approx(q["k_wr"] * (q["L"] - a_e), rel=1e-14)
    K = 2 * (q["k_wf"] * a_e ** 2 + q["k_wr"] * (q["L"] - a_e) ** 2)
    C = 2 * (q["c_wf"] * a_e ** 2 + q["c_wr"] * (q["L"] - a_e) ** 2)
    inertia = q["Iys"] + m_s * (h_s ** 2 + (a_s - a_e) ** 2)
    assert (K, C, inertia) == pytest.approx((pitch_stiffness(q), pitch_damping(q),
                                             pitch_inertia(q)), rel=1e-14)
    arm = h_s - h_ra
    K_phi = sum(roll_stiffness(q)) - m_s * G * arm
    I_phi = q["Ixs"] + m_s * arm ** 2
    expected = {("theta", "theta_rate"): (math.sqrt(K / inertia),
                                          C / (2 * math.sqrt(K * inertia))),
                ("phi", "phi_rate"): (math.sqrt(K_phi / I_phi),
                                      sum(roll_damping(q)) / (2 * math.sqrt(K_phi * I_phi)))}
    modes = _modes(model, p)
    for pair, (omega, zeta) in expected.items():
        assert modes[pair][0] == pytest.approx(omega, rel=1e-6), pair
        assert modes[pair][1] == pytest.approx(zeta, rel=1e-6), pair
    if not changes:  # FS-typical, as the problem file states: pitch 4.3 Hz, zeta 0.82
        assert modes[("theta", "theta_rate")][0] / (2 * math.pi) == pytest.approx(4.3, abs=0.05)
        assert modes[("theta", "theta_rate")][1] == pytest.approx(0.82, abs=0.005)


def test_the_pitch_keys_are_checked_and_both_solves_the_three_models(problem):
    """pitch_inertia is required, the anti fractions lie in [0, 1] (one-line errors naming
    the key); --model both on a free-speed problem with a suspension is the three models,
    without one the pair."""
    data = problem.model_dump()
    del data["vehicle"]["suspension"]["pitch_inertia"]
    from uturn_ocp.config.messages import parse
    with pytest.raises(ProblemError) as missing:
        parse(data, "<test>")
    assert "vehicle.suspension.pitch_inertia" in str(missing.value)
    for key, value in (("anti_dive", 1.2), ("anti_squat", -0.1)):
        with pytest.raises(ProblemError) as bad:
            uo.override(problem, {f"vehicle.suspension.{key}": value})
        assert f"vehicle.suspension.{key}" in str(bad.value) and "\n" not in str(bad.value)
    defaults = uo.load_problem(ROLL_HAIRPIN)
    defaults = uo.override(defaults, {"vehicle.suspension": {
        k: v for k, v in defaults.vehicle.suspension.model_dump().items()
        if k not in ("anti_dive", "anti_squat")}})
    assert defaults.vehicle.suspension.anti_dive == defaults.vehicle.suspension.anti_squat == 0
    assert uo.workflows.default_models(problem) == ("bicycle_free", "four_wheel_free", ROLL)
    assert uo.workflows.default_models(uo.load_problem(bundled("nvf_hairpin"))) == (
        "bicycle_free", "four_wheel_free")


@pytest.mark.slow
def test_the_skidpad_lap_is_the_steady_circle():
    """The periodic lap (the roll and pitch states periodic too) is the steady circle on the
    inner edge of the footprint: the lap time is 2 pi R / V_ss(R) to 1e-6."""
    problem = with_suspension("nvf_skidpad")
    road = road_of(problem)
    R = road.centre_radius - road.n_max
    circle = steady_circle(problem, _model(problem), R)
    r = uo.solve_models(problem, [ROLL])[ROLL]
    assert circle.success and r.success
    assert r.final_time == pytest.approx(2 * math.pi * R / circle.V, rel=1e-6)


@pytest.mark.slow
def test_a_stiff_suspension_runs_the_hairpin_as_the_quasi_static_model(problem):
    """Springs and bars x 1000, critically damped in roll and in pitch: the hairpin time is
    four_wheel_free's (its lambda_f the same suspension's steady split) within the mesh
    error."""
    s = problem.vehicle.suspension
    case = uo.override(problem, {f"vehicle.suspension.{k}": 1000 * getattr(s, k) for k in (
        "wheel_rate_front", "wheel_rate_rear", "anti_roll_front", "anti_roll_rear")})
    q = values(case)
    m_s, _, h_s, h_ra = sprung_mass(q)
    arm = h_s - h_ra
    C_roll = 2 * math.sqrt((sum(roll_stiffness(q)) - m_s * G * arm) * (q["Ixs"] + m_s * arm ** 2))
    C_pitch = 2 * math.sqrt(pitch_stiffness(q) * pitch_inertia(q))
    # damper rates c_wf = c_wr = c: roll damping c (t_f^2 + t_r^2) / 2, pitch 2 c (a_e^2 + b_e^2)
    # (a_e and b_e from the springs); the ratio is set per axle pair by two common factors
    per_roll = (q["tf"] ** 2 + q["tr"] ** 2) / 2
    a_e = q["L"] * q["k_wr"] / (q["k_wf"] + q["k_wr"])
    b_e = q["L"] - a_e
    # solve c_f, c_r with c_f tf^2/2 + c_r tr^2/2 = C_roll, 2 (c_f a_e^2 + c_r b_e^2) = C_pitch
    A = np.array([[q["tf"] ** 2 / 2, q["tr"] ** 2 / 2], [2 * a_e ** 2, 2 * b_e ** 2]])
    c_f, c_r = np.linalg.solve(A, [C_roll, C_pitch])
    assert c_f > 0 and c_r > 0 and per_roll > 0
    case = uo.override(case, {"vehicle.suspension.damping_front": float(c_f),
                              "vehicle.suspension.damping_rear": float(c_r)})
    model = _model(case)
    modes = _modes(model, model.param_values(case))
    assert all(zeta == pytest.approx(1.0, rel=1e-6) for _, zeta in modes.values())
    results = uo.solve_models(case, models=["four_wheel_free", ROLL])
    rigid, timed = results["four_wheel_free"], results[ROLL]
    assert rigid.success and timed.success
    assert timed.final_time == pytest.approx(rigid.final_time, rel=5e-4)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["nvf_roll_hairpin", "nvf_skidpad", "nvf_acceleration",
                                  "nvf_lane_change", "nvf_slalom", "nvf_segment"])
def test_every_free_speed_manoeuvre_verifies_on_its_default_mesh(name):
    """The default (placed) mesh keeps the re-integration within --verify's tolerances for the
    roll-and-pitch model on every bundled free-speed manoeuvre (the suspension of
    nvf_roll_hairpin added where the problem has none)."""
    problem = (uo.load_problem(ROLL_HAIRPIN) if name == "nvf_roll_hairpin"
               else with_suspension(name))
    # physics, not the machine's speed: the segment's last re-solve (124 intervals, 191
    # iterations) took 55 s of the default 60 s wall-time limit on a quick moment, and
    # ended at the limit on a slow one (the placement then keeps the previous mesh)
    problem = uo.override(problem, {"solver.max_wall_time": 600.0})
    r = uo.solve_models(problem, [ROLL])[ROLL]
    assert r.success, r.status
    check = uo.verify(r, problem)
    assert check.passed, check.reason


def test_each_wheel_gets_its_camber_thrust_at_free_speed(problem):
    """The free-speed model with roll gives each tyre the law's force at its own camber
    (static camber, less the roll camber times phi), as the constant-speed one does."""
    case = uo.override(problem, {"tyre.law.camber_stiffness": 1.0,
                                 "vehicle.suspension.static_camber_front": -0.026,
                                 "vehicle.suspension.static_camber_rear": -0.017,
                                 "vehicle.suspension.roll_camber_front": 0.6,
                                 "vehicle.suspension.roll_camber_rear": 0.7})
    model = _model(case)
    p = model.param_values(case)
    phi = 0.015
    states = {"V": 12.0, "beta": 0.01, "r": 0.9, "delta": 0.12, "phi": phi}
    out = _at(model, p, states, {"ay": 10.0})
    y = model.y.unpack(out["y"])
    q = model.p.unpack(p)
    cambers = {"fl": -0.026 - 0.6 * phi, "fr": 0.026 - 0.6 * phi,
               "rl": -0.017 - 0.7 * phi, "rr": 0.017 - 0.7 * phi}
    for w, gamma in cambers.items():
        alpha = y["alpha_f"] if w[0] == "f" else y["alpha_r"]
        expected = float(model.tyre.force(alpha, y[f"Fz_{w}"], q, gamma))
        assert y[f"Fy_{w}"] == pytest.approx(expected, rel=1e-12)
        assert y[f"Fy_{w}"] != pytest.approx(float(model.tyre.force(alpha, y[f"Fz_{w}"], q)),
                                              rel=1e-6)
