"""The four-wheel model with roll (models/four_wheel_roll.py, models/suspension.py): its steady
turn is the quasi-static model's with the suspension's split, its roll dynamics are the
closed-form second-order system, and a stiff suspension gives the quasi-static optimum."""
from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from helpers import assert_matches_finite_differences, bundled, derivatives_of, run_cli
from uturn_ocp.analysis.integrate import simulate
from uturn_ocp.models import TyreModel, registry, steady_state
from uturn_ocp.models.blocks import G
from uturn_ocp.models.suspension import (front_share, roll_damping, roll_steady, roll_stiffness,
                                         sprung_mass, values)

ROLL = "four_wheel_roll"


@pytest.fixture(scope="module")
def problem():
    return uo.load_problem(bundled("nvf_roll"))


def _model(problem, name=ROLL):
    return registry.build(name, TyreModel.of(problem.tyre))


def _closed_form(q):
    """(omega_n [rad/s], zeta [-]) of phi'' I + C phi' + (K - m_s g h') phi = m_s h' a_y."""
    m_s, _, h_s, h_ra = sprung_mass(q)
    arm = h_s - h_ra
    K, C = sum(roll_stiffness(q)), sum(roll_damping(q))
    inertia = q["Ixs"] + m_s * arm ** 2
    stiffness = K - m_s * G * arm
    return math.sqrt(stiffness / inertia), C / (2 * math.sqrt(stiffness * inertia))


def test_the_steady_turn_is_the_quasi_static_one_with_the_suspensions_split(problem):
    """On a steady circle the roll model's loads are the quasi-static model's with lambda_f and
    the CG height of the closed form (roll_steady): the a_y limits agree to 1e-9, and the roll
    angle is the roll gradient times a_y."""
    rolling = steady_state.numerical(problem, _model(problem))
    gradient, lam, h_eq = roll_steady(values(problem))
    rigid = steady_state.numerical(
        uo.override(problem, {"vehicle.load_transfer_front": float(lam),
                              "vehicle.cg_height": float(h_eq)}), _model(problem, "four_wheel"))
    assert rolling.success and rigid.success
    assert rolling.ay == pytest.approx(rigid.ay, rel=1e-9)
    assert rolling.Fz == pytest.approx(rigid.Fz, rel=1e-8)
    assert rolling.values["phi"] == pytest.approx(gradient * rolling.ay, rel=1e-9)
    assert abs(rolling.values["phi_rate"]) < 1e-12
    # FS-typical: the bundled suspension's roll gradient, 0.78 deg/g, stated in the file
    assert math.degrees(gradient * G) == pytest.approx(0.78, abs=0.005)


def test_the_quasi_static_model_takes_the_suspensions_split(problem):
    """With a suspension and no vehicle.load_transfer_front, the quasi-static models split
    the transfer as the suspension does in a steady turn; a given value wins."""
    lam = roll_steady(values(problem))[1]
    assert front_share(problem) == pytest.approx(lam, rel=1e-15) and abs(lam - 0.42) > 0.01
    model = _model(problem, "four_wheel")
    assert model.p.unpack(model.param_values(problem))["lambda_f"] == pytest.approx(lam)
    given = uo.override(problem, {"vehicle.load_transfer_front": 0.5})
    assert front_share(given) == 0.5
    assert front_share(uo.load_problem()) == 0.42  # no suspension: w_f


def test_the_linearised_roll_is_the_closed_form_oscillator(problem):
    """The eigenvalues of the roll states' Jacobian (a_y held) give the natural frequency and
    damping ratio of the closed form to 1e-6, for the bundled car and a softer, lightly damped
    one."""
    model = _model(problem)
    x, z = ca.SX.sym("x", model.x.size), ca.SX.sym("z", model.z.size)
    p = ca.SX.sym("p", model.p.size)
    xdot = model.f(x=x, u=ca.DM.zeros(model.u.size), z=z, p=p)["xdot"]
    roll = [model.x.index("phi"), model.x.index("phi_rate")]
    jac = ca.Function("J", [x, z, p], [ca.jacobian(xdot[roll], x[roll])])
    for changes in ({}, {"vehicle.suspension.anti_roll_front": 0.0,
                         "vehicle.suspension.anti_roll_rear": 0.0,
                         "vehicle.suspension.damping_front": 300.0,
                         "vehicle.suspension.damping_rear": 300.0}):
        case = uo.override(problem, changes)
        values_ = model.param_values(case)
        J = np.asarray(jac(np.zeros(model.x.size), np.zeros(model.z.size), values_))
        eig = np.linalg.eigvals(J)
        omega_n = math.sqrt(abs(np.prod(eig)))
        zeta = -np.sum(eig).real / (2 * omega_n)
        expected = _closed_form(model.p.unpack(values_))
        assert omega_n == pytest.approx(expected[0], rel=1e-6)
        assert zeta == pytest.approx(expected[1], rel=1e-6)


@pytest.mark.slow
def test_a_step_steer_overshoots_as_the_damping_ratio_predicts(problem):
    """A step steer re-integrated with IDAS on a soft, lightly damped suspension (1.2 Hz,
    zeta = 0.2; a_y settles in a fraction of the roll period): the roll angle overshoots its
    steady value by exp(-pi zeta / sqrt(1 - zeta^2)) = 0.527 to within 5 % (measured 0.535:
    a_y's own rise is not a step), and settles at the roll gradient times the steady a_y."""
    q0 = values(problem)
    m_s, _, h_s, h_ra = sprung_mass(q0)
    arm = h_s - h_ra
    inertia = q0["Ixs"] + m_s * arm ** 2
    omega = 2 * math.pi * 1.2
    K = omega ** 2 * inertia + m_s * G * arm  # springs only, no bar
    k_w = K / (q0["tf"] ** 2 / 2 + q0["tr"] ** 2 / 2)
    c_w = 2 * 0.2 * math.sqrt((K - m_s * G * arm) * inertia) / (q0["tf"] ** 2 / 2
                                                                  + q0["tr"] ** 2 / 2)
    soft = uo.override(problem, {
        "vehicle.suspension.anti_roll_front": 0.0, "vehicle.suspension.anti_roll_rear": 0.0,
        "vehicle.suspension.wheel_rate_front": k_w, "vehicle.suspension.wheel_rate_rear": k_w,
        "vehicle.suspension.damping_front": c_w, "vehicle.suspension.damping_rear": c_w})
    model = _model(soft)
    q = model.p.unpack(model.param_values(soft))
    omega_n, zeta = _closed_form(q)
    assert omega_n == pytest.approx(omega, rel=1e-9) and zeta == pytest.approx(0.2, rel=1e-9)
    ramp, T = 0.01, 8.0  # steer 0.05 rad in 10 ms, then held
    t_mesh = np.r_[0.0, ramp, np.linspace(ramp, T, 800)[1:]]
    rates = np.r_[0.05 / ramp, np.zeros(t_mesh.size - 2)]
    sim = simulate(model, model.param_values(soft), t_mesh, {"delta_rate": rates}, substeps=4)
    assert sim.success, sim.message
    phi, ay = sim["phi"], sim["ay"]
    gradient = roll_steady(q)[0]
    assert phi[-1] == pytest.approx(gradient * ay[-1], rel=1e-4)  # settled
    overshoot = phi.max() / phi[-1] - 1
    predicted = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert overshoot == pytest.approx(predicted, rel=0.05), (overshoot, predicted)


@pytest.mark.slow
def test_a_stiff_suspension_turns_as_the_quasi_static_model(problem):
    """Springs and bars x 1000, critically damped: the roll model's optimal U-turn is the
    quasi-static model's (its split from the same suspension) within the mesh error."""
    s = problem.vehicle.suspension
    q = values(problem)
    stiff = {f"vehicle.suspension.{k}": 1000 * getattr(s, k)
             for k in ("wheel_rate_front", "wheel_rate_rear", "anti_roll_front",
                       "anti_roll_rear")}
    case = uo.override(problem, stiff)
    qs = values(case)
    _, zeta = _closed_form(qs)
    damping = {f"vehicle.suspension.damping_{axle}": getattr(s, f"damping_{axle}") / zeta
               for axle in ("front", "rear")}
    case = uo.override(case, damping)
    assert _closed_form(values(case))[1] == pytest.approx(1.0, rel=1e-9)
    assert q["h"] == case.vehicle.cg_height
    results = uo.solve_models(case, models=["four_wheel", ROLL], intervals=40)
    rigid, rolling = results["four_wheel"], results[ROLL]
    assert rigid.success and rolling.success
    assert rolling.final_time == pytest.approx(rigid.final_time, rel=5e-4)
    assert rolling.effective_radius == pytest.approx(rigid.effective_radius, rel=5e-4)


@pytest.mark.slow
def test_a_rolling_model_gets_the_load_transfer_figure(problem, tmp_path):
    """With the roll model among the results, load_transfer.png is written (roll angle, the
    transfers, the elastic parts); without it, not."""
    from uturn_ocp.report import plots
    results = uo.solve_models(problem, models=["four_wheel", ROLL], intervals=12, starts=1)
    names = [p.name for p in plots.write_all(results, tmp_path / "roll")]
    assert "load_transfer.png" in names
    assert (tmp_path / "roll" / "load_transfer.png").stat().st_size > 20_000
    plain = {"four_wheel": results["four_wheel"]}
    assert "load_transfer.png" not in [p.name for p in plots.write_all(plain, tmp_path / "p")]
    rolled = results[ROLL].trajectory
    # the declared transfer columns are the loads' own halves
    assert rolled["dFz_front"] == pytest.approx(0.5 * (rolled["Fz_fr"] - rolled["Fz_fl"]))


@pytest.mark.slow
def test_suspension_sensitivities_match_finite_differences(problem):
    """The KKT derivatives of T and R_eff with respect to suspension values (a roll centre, a
    bar, a damper) against central differences of warm re-solves on the same branch."""
    case = uo.override(problem, {"solver.tol": 1e-12})
    solution, s = derivatives_of(case, ROLL)
    assert_matches_finite_differences(solution, s, (
        "vehicle.suspension.roll_centre_rear", "vehicle.suspension.anti_roll_front",
        "vehicle.suspension.damping_front"))


CAMBER = {"vehicle.suspension.static_camber_front": -0.026,
          "vehicle.suspension.static_camber_rear": -0.017,
          "vehicle.suspension.roll_camber_front": 0.6, "vehicle.suspension.roll_camber_rear": 0.7}
"""An FS-typical camber set-up: -1.5 / -1.0 deg static, the wheels following 60 / 70 % of the
body's roll."""


def test_camber_without_camber_stiffness_changes_nothing(problem):
    """With the tyre's camber stiffness 0 (the default), the camber keys do not change the
    steady turn at all (exactly)."""
    plain = steady_state.numerical(problem, _model(problem))
    cambered = steady_state.numerical(uo.override(problem, CAMBER), _model(problem))
    assert cambered.ay == plain.ay and cambered.Fz == plain.Fz


def test_each_wheel_gets_its_camber_thrust(problem):
    """The model's lateral forces are the tyre law's at each wheel's own camber, gamma_0 on a
    left wheel, -gamma_0 on a right one, less k_g phi for the roll (sampled outputs against
    the law evaluated by hand at the steady turn)."""
    case = uo.override(problem, {**CAMBER, "tyre.law.camber_stiffness": 1.0})
    model = _model(case)
    ss = steady_state.numerical(case, model)
    p = model.param_values(case)
    q = model.p.unpack(p)
    x = model.x.pack({n: ss.values.get(n, 0.0) for n in model.x.names})
    y = model.y.unpack(model.f(x=x, u=np.zeros(model.u.size), z=model.z.pack(ss.values),
                               p=p)["y"])
    phi = ss.values["phi"]
    expected = {"fl": -0.026 - 0.6 * phi, "fr": 0.026 - 0.6 * phi,
                "rl": -0.017 - 0.7 * phi, "rr": 0.017 - 0.7 * phi}
    tyre = model.tyre
    for w, gamma in expected.items():
        assert y[f"gamma_{w}"] == pytest.approx(gamma, rel=1e-12)
        alpha = y["alpha_f"] if w[0] == "f" else y["alpha_r"]
        Fy = float(tyre.force(alpha, y[f"Fz_{w}"], q, gamma))
        assert y[f"Fy_{w}"] == pytest.approx(Fy, rel=1e-12)
    # the camber thrust is the difference to the force at zero camber, c_gamma F_z gamma to
    # first order at the small slips of a front tyre
    assert float(tyre.force(y["alpha_f"], y["Fz_fr"], q, expected["fr"])) > float(
        tyre.force(y["alpha_f"], y["Fz_fr"], q, 0.0))


@pytest.mark.parametrize("overrides, key, words", [
    ({"vehicle.suspension.unsprung_mass_front": 190.0}, "vehicle.suspension.unsprung_mass_front",
     "sprung mass of at least 0.5"),
    ({"vehicle.suspension.wheel_rate_front": 10.0, "vehicle.suspension.wheel_rate_rear": 10.0,
      "vehicle.suspension.anti_roll_front": 0.0, "vehicle.suspension.anti_roll_rear": 0.0},
     "vehicle.suspension.wheel_rate_front", "the body falls over"),
    ({"vehicle.suspension.unsprung_cg_height": 0.99, "vehicle.cg_height": 0.1},
     "vehicle.suspension.unsprung_cg_height", "above the ground"),
])
def test_a_suspension_that_cannot_hold_the_car_is_one_line(overrides, key, words, capsys):
    """A car whose suspension cannot stand is refused in one line naming the key changed,
    exit 2, before any solve; a roll model on a car without a suspension likewise."""
    sets = [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]
    code, out, err = run_cli(["solve", bundled("nvf_roll"), *sets], capsys)
    assert code == 2 and not out and len(err.strip().splitlines()) == 1, err
    assert key in err and words in err, err
    code, out, err = run_cli(["solve", "--model", ROLL], capsys)
    assert code == 2 and "needs the problem's vehicle.suspension section" in err, err


@pytest.mark.slow
def test_the_roll_model_verifies_on_the_default_mesh(capsys):
    """`solve problems/nvf_roll.yaml --model four_wheel_roll --verify` passes on the default
    mesh: the IDAS re-integration of the optimal steer stays on the collocated path."""
    code, out, err = run_cli(["solve", bundled("nvf_roll"), "--model", ROLL, "--verify",
                              "--json"], capsys)
    assert code == 0, err
    verification = json.loads(out)["results"][ROLL]["verification"]
    assert verification["passed"], verification
