"""Free speed (issue 12): the physics of the free-speed models and manoeuvres, against oracles
that do not share the OCP's code: the acceleration time from the traction- or power-limited
speed ODE, the skidpad lap from the steady free-speed circle, the hairpin against a point
mass with the car's peak grip, and the bicycle against the four-wheel model."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp import cli
from uturn_ocp.models import G, TyreModel, registry
from uturn_ocp.models.blocks import free_speed_loads
from uturn_ocp.models.free_steady import steady_circle
from uturn_ocp.ocp import manoeuvre
from uturn_ocp.ocp.free_speed import JUMP_WEIGHT

from helpers import bundled, road as road_of

HAIRPIN, SKIDPAD, ACCEL = (bundled(n) for n in ("nvf_hairpin", "nvf_skidpad",
                                                  "nvf_acceleration"))
FREE = registry.FREE_PAIR
AERO = {"vehicle.aero.drag_area": 1.2, "vehicle.aero.lift_area": 3.0,
        "vehicle.aero.balance_front": 0.45}
"""An FS car's aero package (C_d A, C_l A [m^2]), for the oracles with aero."""
COMBINED_MF = {"tyre.combined.type": "magic_formula"}
"""The combined-slip magic formula instead of the friction ellipse (its default values)."""


# --- oracles written from the physics, with numpy only -----------------------------------------

def acceleration_oracle(problem, steps: int = 4000) -> tuple[float, float]:
    """(time [s], final speed [m/s]) over the straight: RK4 in s of dV/ds = (F(V) - R(V))/(m V)
    and dt/ds = 1/V, where F(V) is the largest drive force that the power, the per-wheel force
    limit and every driven tyre's grip lambda D(F_z) allow, with the loads at the acceleration
    that force gives (longitudinal transfer (m a h + F_D h_cp) / L, downforce), found by
    bisection."""
    v, grip = problem.vehicle, problem.tyre.grip
    m, wf, h, L, aero, pt = v.mass, v.weight_front, v.cg_height, v.wheelbase, v.aero, v.powertrain
    front = 0.0 if pt.driven == "rear" else wf
    shares = np.array([front / 2, front / 2, (1 - front) / 2, (1 - front) / 2])
    F_total = pt.max_drive_force / shares.max()

    def D(Fz):
        return Fz * (grip.mu_nom + grip.k_mu * (Fz - grip.fz_nom) / grip.fz_nom)

    def lift(V):
        return 0.5 * aero.air_density * aero.lift_area * V * V

    def resist(V):
        return 0.5 * aero.air_density * aero.drag_area * V * V \
            + v.rolling_resistance * (m * G + lift(V))

    def drag(V):
        return 0.5 * aero.air_density * aero.drag_area * V * V

    def fits(F, V):
        # pitch moments about the CG: m a h from the ground forces, F_D h_cp from the drag
        dx = ((F - resist(V)) * h + drag(V) * v.aero_cp_height) / (2 * L)
        f = wf * m * G / 2 - dx + aero.balance_front * lift(V) / 2
        r = (1 - wf) * m * G / 2 + dx + (1 - aero.balance_front) * lift(V) / 2
        return np.all(shares * F <= grip.longitudinal_ratio * D(np.array([f, f, r, r])))

    def force(V):
        cap = min(F_total, pt.max_power / V)
        if fits(cap, V):
            return cap
        lo, hi = 0.0, cap
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if fits(mid, V) else (lo, mid)
        return lo

    def rhs(y):
        return np.array([(force(y[0]) - resist(y[0])) / (m * y[0]), 1 / y[0]])

    y = np.array([problem.manoeuvre.entry_speed, 0.0])
    ds = problem.manoeuvre.length / steps
    for _ in range(steps):
        k1 = rhs(y)
        k2 = rhs(y + ds / 2 * k1)
        k3 = rhs(y + ds / 2 * k2)
        k4 = rhs(y + ds * k3)
        y = y + ds / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return float(y[1]), float(y[0])


def point_mass_time(problem):
    return uo.solve_robust(problem, "point_mass_free").final_time


# --- cheap checks: schema, road, loads, model equations ------------------------------------------

@pytest.mark.parametrize("key, value, words", [
    ("vehicle.powertrain.driven", "front", ["vehicle.powertrain.driven", "'rear'", "'all'"]),
    ("vehicle.powertrain.max_power", -1.0, ["vehicle.powertrain.max_power", ">= 1000", "W"]),
    ("vehicle.brakes.balance_front", 1.5, ["vehicle.brakes.balance_front", "<= 1"]),
    ("vehicle.aero.lift_area", "big", ["vehicle.aero.lift_area", "a number"]),
    ("vehicle.rolling_resistance", -0.01, ["vehicle.rolling_resistance", ">= 0"]),
    ("tyre.grip.longitudinal_ratio", 0.0, ["tyre.grip.longitudinal_ratio", "> 0.2"]),
    ("road.width", 1.3, ["road.width", "must be > 1.4", "footprint"]),
    ("road.inner_radius", 0.0, ["road.inner_radius", "> 0.5"]),
    ("manoeuvre.entry_speed", 0.0, ["manoeuvre.entry_speed", "> 0.5"]),
    ("manoeuvre.speed", 10.0, ["manoeuvre.speed", "unknown key"]),
    ("manoeuvre.type", "figure_eight", ["manoeuvre.type", "'hairpin'", "'skidpad'"]),
    ("vehicle.powertrain", None, ["vehicle.powertrain", "required", "free speed"]),
    ("transcription.jump_weight", -1e-5, ["transcription.jump_weight", ">= 0", "<= 0.01"]),
    ("transcription.jump_weight", 0.1, ["transcription.jump_weight", "<= 0.01", "got 0.1"]),
    ("transcription.jump_weight", "small", ["transcription.jump_weight", "a number"]),
])
def test_bad_free_speed_input_is_one_line_naming_the_key(key, value, words):
    with pytest.raises(uo.ProblemError) as info:
        uo.load_problem(HAIRPIN, {key: value})
    text = str(info.value)
    assert "\n" not in text and info.value.path == key
    for word in words:
        assert word in text, text


def test_the_uturn_refuses_a_free_speed_model_and_the_hairpin_a_constant_speed_one():
    with pytest.raises(uo.ArgumentError, match="free speed"):
        uo.solve(uo.load_problem(HAIRPIN), "bicycle")
    with pytest.raises(uo.ArgumentError, match="constant speed"):
        uo.solve(uo.load_problem(), "four_wheel_free")


def test_the_road_is_straight_arc_straight():
    problem = uo.load_problem(HAIRPIN)
    road = road_of(problem)
    Rc = problem.road.inner_radius + problem.road.width / 2
    assert road.length == pytest.approx(40 + math.pi * Rc)
    assert road.n_max == pytest.approx(3.5 / 2 - 0.6 - 0.1)
    x, y = road.xy(np.array([0.0, 20.0, 20 + math.pi * Rc, road.length]), np.zeros(4))
    assert np.allclose(x, [0, 20, 20, 0]) and np.allclose(y, [0, 0, 2 * Rc, 2 * Rc])
    # left of the centre line is inside the arc
    xi, yi = road.xy(np.array([20 + math.pi * Rc / 2]), np.array([1.0]))
    assert math.hypot(xi[0] - 20, yi[0] - Rc) == pytest.approx(Rc - 1.0)


def test_the_mesh_has_nodes_on_the_arc_ends():
    problem = uo.load_problem(HAIRPIN)
    road = road_of(problem)
    nodes = road.length * np.r_[0, np.cumsum(manoeuvre(problem).fractions(problem, 40))]
    for s in (road.arc_start, road.arc_end):
        assert np.min(np.abs(nodes - s)) < 1e-9
    assert nodes.size == 41 and nodes[-1] == pytest.approx(road.length)


def test_loads_carry_the_weight_the_downforce_and_the_transfers():
    problem = uo.load_problem(HAIRPIN, AERO)
    model = registry.build("four_wheel_free", TyreModel.of(problem.tyre))
    q = model.p.unpack(model.param_values(problem))
    ax, ay, V, beta = -8.0, 12.0, 20.0, 0.05
    lift = 0.5 * q["rho"] * q["ClA"] * V * V
    drag_x = 0.5 * q["rho"] * q["CdA"] * V * V * math.cos(beta)
    for lateral in (False, True):
        Fz = np.asarray(free_speed_loads(ax, ay, V, beta, q, lateral)).ravel()
        assert Fz.sum() == pytest.approx(q["m"] * G + lift)
        # pitch: rear minus front axle load, against the static split and aero balance
        shift = (Fz[2] + Fz[3]) - (1 - q["wf"]) * q["m"] * G - (1 - q["aero_front"]) * lift
        assert shift == pytest.approx((q["m"] * ax * q["h"] + drag_x * q["h_cp"]) / q["L"])
    Fz = np.asarray(free_speed_loads(ax, ay, V, beta, q, True)).ravel()
    roll = (Fz[1] - Fz[0]) * q["tf"] / 2 + (Fz[3] - Fz[2]) * q["tr"] / 2
    assert roll == pytest.approx(q["m"] * ay * q["h"])


@pytest.mark.parametrize("cp_height", [None, 0.5])
def test_drag_at_constant_speed_moves_load_to_the_rear_by_its_pitch_moment(cp_height):
    """A straight run at constant speed with drag on a 50/50 car without downforce: the drive
    force holds the drag, a_x = 0, and each axle carries m g / 2 -+ F_D h_cp / L (moments
    about the front contact: the ground forces at h = 0, the drag at h_cp); h_cp defaults to
    the CG height."""
    overrides = {**AERO, "vehicle.aero.lift_area": 0.0, "vehicle.weight_front": 0.5,
                 "vehicle.rolling_resistance": 0.0, "vehicle.aero.cp_height": cp_height}
    problem = uo.load_problem(ACCEL, overrides)
    h_cp = problem.vehicle.cg_height if cp_height is None else cp_height
    for name in FREE:
        model = registry.build(name, TyreModel.of(problem.tyre))
        p = model.param_values(problem)
        q = model.p.unpack(p)
        V = 25.0
        F_D = 0.5 * q["rho"] * q["CdA"] * V * V
        x = model.x.pack({"s": 10.0, "V": V, "F_drive": F_D}, default=0.0)
        u = np.zeros(model.u.size)
        z = model.solve_algebraic(np.zeros(2), x, u, p)
        assert abs(z[0]) < 1e-9 and abs(z[1]) < 1e-9  # a_x = a_y = 0
        y = model.y.unpack(model.f(x=x, u=u, z=z, p=p)["y"])
        mg2, moment = q["m"] * G / 2, F_D * h_cp / q["L"]
        assert y["Fz_fl"] + y["Fz_fr"] == pytest.approx(mg2 - moment, rel=1e-12)
        assert y["Fz_rl"] + y["Fz_rr"] == pytest.approx(mg2 + moment, rel=1e-12)
        assert moment > 0.02 * mg2  # the term is not negligible at this speed


def test_straight_running_follows_newton_in_distance():
    """At beta = r = delta = 0 on a straight: dV/ds = a_x / V, dt/ds = 1 / V, a_x = (F_d -
    F_b - drag - rolling) / m, and no lateral motion."""
    problem = uo.load_problem(ACCEL, AERO)
    for name in FREE:
        model = registry.build(name, TyreModel.of(problem.tyre))
        p = model.param_values(problem)
        q = model.p.unpack(p)
        V, Fd = 20.0, 2000.0
        x = model.x.pack({"s": 10.0, "V": V, "F_drive": Fd}, default=0.0)
        u = np.zeros(model.u.size)
        resist = 0.5 * q["rho"] * V * V * q["CdA"] + q["c_rr"] * (q["m"] * G + 0.5 * q["rho"]
                                                                   * q["ClA"] * V * V)
        ax = (Fd - resist) / q["m"]
        z = model.solve_algebraic(np.zeros(2), x, u, p)
        assert z[0] == pytest.approx(ax, rel=1e-10) and abs(z[1]) < 1e-9
        xdot = model.x.unpack(model.f(x=x, u=u, z=z, p=p)["xdot"])
        assert xdot["V"] == pytest.approx(ax / V, rel=1e-10)
        assert xdot["t"] == pytest.approx(1 / V, rel=1e-12) and xdot["s"] == 1.0
        assert abs(xdot["n"]) < 1e-12 and abs(xdot["r"]) < 1e-9


# --- the oracles ---------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("changes", [
    {}, {**AERO, "vehicle.powertrain.driven": "all"},
    # straight ahead (alpha = 0, G_xa = 1) the combined magic formula's traction limit is
    # F_x0(kappa_peak) = lambda D(F_z), the ellipse's: the same oracle
    {**AERO, "vehicle.powertrain.driven": "all", **COMBINED_MF}],
    ids=["nvf", "aero_all_wheel_drive", "aero_all_wheel_drive_combined_mf"])
def test_acceleration_time_is_the_limited_speed_ode(changes):
    problem = uo.load_problem(ACCEL, changes)
    T, V_end = acceleration_oracle(problem)
    for name in FREE:
        r = uo.solve_robust(problem, name)
        assert r.success, r.status
        assert r.final_time == pytest.approx(T, rel=1e-3)
        assert r.extra["exit_speed"] == pytest.approx(V_end, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("changes", [{}, AERO, COMBINED_MF],
                         ids=["nvf", "aero", "combined_mf"])
def test_skidpad_lap_is_the_steady_circle(changes):
    problem = uo.load_problem(SKIDPAD, changes)
    road = road_of(problem)
    R = road.centre_radius - road.n_max
    for name in FREE:
        model = registry.build(name, TyreModel.of(problem.tyre))
        circle = steady_circle(problem, model, R)
        assert circle.success
        r = uo.solve_robust(problem, name)
        assert r.success, r.status
        assert r.final_time == pytest.approx(2 * math.pi * R / circle.V, rel=1e-3)
        assert np.allclose(r.trajectory["n"], road.n_max, atol=1e-4)  # on the inner edge


@pytest.mark.slow
def test_downforce_makes_the_skidpad_faster_and_lateral_transfer_slower():
    plain, aero = uo.load_problem(SKIDPAD), uo.load_problem(SKIDPAD, AERO)
    road = road_of(plain)
    R = road.centre_radius - road.n_max
    V = {}
    for name in FREE:
        model = registry.build(name, TyreModel.of(plain.tyre))
        V[name] = (steady_circle(plain, model, R).V, steady_circle(aero, model, R).V)
        assert V[name][1] > V[name][0]
    assert V["four_wheel_free"][0] < V["bicycle_free"][0]


@pytest.mark.slow
def test_the_hairpin_is_bounded_by_the_point_mass_and_the_four_wheel_is_slower():
    problem = uo.load_problem(HAIRPIN)
    results = uo.solve_models(problem, FREE)
    b, f = results["bicycle_free"], results["four_wheel_free"]
    assert b.success and f.success
    assert point_mass_time(problem) < b.final_time <= f.final_time


@pytest.mark.slow
def test_the_hairpin_brakes_before_the_arc_and_trail_brakes_into_it():
    problem = uo.load_problem(HAIRPIN)
    for name in FREE:
        r = uo.solve_robust(problem, name)
        assert r.success
        assert r.extra["braking_start"] < r.extra["arc_start"]
        assert r.extra["braking_end"] > r.extra["arc_start"]  # still braking in the arc
        assert r.extra["trail_braking_time"] > 0.1
        assert r.extra["entry_speed"] == pytest.approx(problem.manoeuvre.entry_speed)
        assert r.extra["peak_grip_use"] == pytest.approx(1.0, abs=1e-3)


# --- the command line ----------------------------------------------------------------------------

@pytest.mark.slow
def test_solve_hairpin_from_the_command_line(tmp_path, capsys):
    import json
    out = tmp_path / "run"
    code = cli.main(["solve", str(HAIRPIN), "-N", "20", "--json", "--out", str(out), "--plot"])
    assert code == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    assert list(data["results"]) == list(FREE)
    for name in FREE:
        r = data["results"][name]
        assert r["success"] and r["manoeuvre"] == "hairpin"
        for key in ("final_time", "min_speed", "exit_speed", "entry_speed", "braking_start",
                    "trail_braking_time", "peak_grip_use", "limited_by"):
            assert key in r, key
        assert r["entry_speed"] == pytest.approx(15.0, abs=1e-9)  # a constraint, to tolerance
        assert r["min_speed"] < r["entry_speed"]
        header = (out / f"trajectory_{name}.csv").read_text().splitlines()[0].split(",")
        for column in ("s", "n", "V", "ax", "t", "Fx_fl", "Fx_fr", "Fx_rl", "Fx_rr"):
            assert column in header, column
        assert header[0] == "s" and data["trajectory_columns"][name]["s"] == "m"
        assert data["trajectory_columns"][name]["t"] == "s"
    for figure in ("path.png", "speed.png", "gg.png", "ellipse_use.png"):
        assert (out / figure).stat().st_size > 10_000, figure
    assert cli.main(["solve", str(HAIRPIN), "-N", "20"]) == 0
    table = capsys.readouterr().out
    for row in ("entry speed", "min speed", "exit speed", "braking starts at",
                "trail-braking overlap", "peak combined grip use", "limited by",
                "four-wheel / bicycle time ratio"):
        assert row in table, row


@pytest.mark.slow
def test_the_tightest_fs_hairpin_is_steer_limited_and_says_so(capsys):
    assert cli.main(["solve", str(bundled("nvf_min_hairpin")), "--json"]) == 0
    import json
    data = json.loads(capsys.readouterr().out)
    for name in FREE:
        assert data["results"][name]["limited_by"] == "steer_limit"


@pytest.mark.slow
def test_free_speed_runs_reintegrate_within_a_centimetre():
    problem = uo.load_problem(HAIRPIN)
    for name in FREE:
        r = uo.solve_robust(problem, name)
        v = uo.verify(r, problem)
        assert v.max_position_deviation < 0.01, v.reason
        assert v.max_heading_deviation < 1e-3 and v.max_time_deviation < 1e-3
        assert v.violation("wheel_load") == 0.0 and v.violation("steer") <= 1e-9


@pytest.mark.parametrize("free, constant, tol", [("bicycle_free", "bicycle", 0.005),
                                                 ("four_wheel_free", "four_wheel", 0.01)])
def test_the_steady_circle_reduces_to_the_constant_speed_steady_state(free, constant, tol):
    """With no rolling resistance and a longitudinal grip ratio of 3 (the drive force that
    balances the front tyres' induced drag then barely uses grip), the free-speed steady circle
    at R = 7 m and the constant-speed steady state at its speed agree on the radius; what is
    left is the terms the constant-speed chassis drops (the body-frame a_x = -a_n sin(beta) and
    its longitudinal transfer, cos(beta)) - a fraction of a percent."""
    from uturn_ocp.models import steady_state
    free_problem = uo.load_problem(HAIRPIN, {"tyre.grip.longitudinal_ratio": 3.0,
                                             "vehicle.rolling_resistance": 0.0})
    tyre = TyreModel.of(free_problem.tyre)
    circle = steady_circle(free_problem, registry.build(free, tyre), 7.0)
    assert circle.success
    uturn = uo.override(uo.load_problem(), {"manoeuvre.speed": circle.V})
    ss = steady_state.numerical(uturn, registry.build(constant, tyre))
    assert ss.success
    assert ss.radius == pytest.approx(7.0, rel=tol)


@pytest.mark.slow
def test_with_the_wheels_footprint_every_tyre_stays_on_the_road():
    """``road.footprint: wheels``: every tyre centre, with the yaw relative to the road, keeps
    the margin from the edge (at the samples, to the second-order curvature term); the run is
    no faster than with the track footprint it refines."""
    problem = uo.load_problem(HAIRPIN, {"road.footprint": "wheels"})
    v, road = problem.vehicle, problem.road
    a, b = (1 - v.weight_front) * v.wheelbase, v.weight_front * v.wheelbase
    for name in FREE:
        r = uo.solve_robust(problem, name)
        assert r.success
        t = r.trajectory
        for x_i, y_i in ((a, v.track_front / 2), (a, -v.track_front / 2),
                         (-b, v.track_rear / 2), (-b, -v.track_rear / 2)):
            u = x_i * np.cos(t["xi"]) - y_i * np.sin(t["xi"])
            n_i = t["n"] + x_i * np.sin(t["xi"]) + y_i * np.cos(t["xi"]) \
                - t["kappa_road"] * u * u / 2
            assert np.max(np.abs(n_i)) <= road.width / 2 - road.margin + 1e-6
        track = uo.solve_robust(uo.load_problem(HAIRPIN), name)
        assert r.final_time >= track.final_time * (1 - 1e-6)


@pytest.mark.slow
def test_a_free_speed_sweep_writes_its_states_figure_and_time_ratio(tmp_path, capsys):
    """`sweep --out --plot` on a free-speed problem: every point's state is saved (the road
    is not part of it), the figure is of T, the summary has the four-wheel/bicycle time ratio
    and no radius, and `--resume` of the finished sweep solves nothing again."""
    import json
    out = tmp_path / "sweep"
    argv = ["sweep", str(SKIDPAD), "--param", "vehicle.mass=380:420:2", "-N", "10",
            "--workers", "1", "--out", str(out)]
    assert cli.main(argv + ["--plot"]) == 0, capsys.readouterr().err
    assert (out / "sweep_time.png").stat().st_size > 10_000
    summary = json.loads((out / "sweep.json").read_text())["summary"]
    assert summary["radius_ratio_min"] is None
    times = {m: (v["final_time_min"], v["final_time_max"]) for m, v in summary["models"].items()}
    assert summary["time_ratio_min"] == pytest.approx(
        times["four_wheel_free"][0] / times["bicycle_free"][0], rel=1e-9)
    assert summary["time_ratio_min"] > 1.0
    capsys.readouterr()
    assert cli.main(argv + ["--resume"]) == 0, capsys.readouterr().err
    assert "0 failed" in capsys.readouterr().out


@pytest.mark.slow
def test_a_mesh_independent_time_is_reported_as_such(capsys):
    """The skidpad's periodic optimum is the steady circle on every mesh: the convergence
    table says so instead of an order read from the solver's round-off, and prints no R_eff
    row (the manoeuvre has none)."""
    assert cli.main(["convergence", str(SKIDPAD), "--intervals", "10,20,40",
                     "--model", "bicycle_free"]) == 0
    text = capsys.readouterr().out
    assert "T: the same on every mesh" in text
    assert "R_eff:" not in text and "note:" not in text


@pytest.mark.slow
def test_convergence_and_sweep_run_on_a_free_speed_problem(tmp_path, capsys):
    """The skidpad's steady circle is a polynomial of every degree: the same lap time on every
    mesh; a mass sweep solves every point, heavier being slower (no aero: V_ss does not depend
    on the mass through the loads alone, but D(F_z) is concave, so it falls)."""
    import json
    code = cli.main(["convergence", str(SKIDPAD), "--intervals", "10,20,40", "--json"])
    assert code == 0, capsys.readouterr().err
    data = json.loads(capsys.readouterr().out)
    for name in FREE:
        times = [level["final_time"] for level in data["studies"][name]["levels"]]
        assert max(times) == pytest.approx(min(times), rel=1e-8)
    sweep = uo.run_sweep(uo.load_problem(SKIDPAD), [uo.Axis("vehicle.mass", (380.0, 420.0))],
                         models=FREE)
    assert not sweep.failed and len(sweep.rows) == 4
    for name in FREE:
        light, heavy = (r["final_time"] for r in sweep.rows if r["model"] == name)
        assert heavy > light


# --- the combined-slip magic formula ---------------------------------------------------------

def test_the_combined_slip_magic_formula_needs_the_magic_formula_law():
    with pytest.raises(uo.ProblemError) as info:
        uo.load_problem(HAIRPIN, {**COMBINED_MF, "tyre.law": {
            "type": "dugoff", "cornering_stiffness": 12.0, "slip_limit": 0.2}})
    text = str(info.value)
    assert "\n" not in text and info.value.path == "tyre.combined.type"
    assert "'magic_formula'" in text and "'ellipse'" in text, text
    with pytest.raises(uo.ProblemError) as info:
        uo.load_problem(HAIRPIN, {**COMBINED_MF, "tyre.combined.kappa_peak": 0.0})
    assert info.value.path == "tyre.combined.kappa_peak"


@pytest.mark.parametrize("name", FREE)
def test_the_combined_model_at_pure_slip_is_the_ellipse_model(name):
    """With no longitudinal force the slip ratios are 0 and G_yk = 1: the combined model's
    lateral forces are the ellipse model's; with a drive force the residual fixes kappa on
    F_x = G_xa F_x0(kappa), and side slip lowers F_y below the pure-slip value."""
    problem = uo.load_problem(HAIRPIN)
    combined = uo.load_problem(HAIRPIN, COMBINED_MF)
    plain = registry.build(name, TyreModel.of(problem.tyre))
    model = registry.build(name, TyreModel.of(combined.tyre))
    assert [e.name for e in model.z] == ["ax", "ay", "kappa_fl", "kappa_fr", "kappa_rl",
                                         "kappa_rr"]
    assert "ellipse" not in model.h.names and "ellipse" in plain.h.names
    x = plain.x.pack({"s": 25.0, "n": 0.3, "xi": 0.1, "V": 10.0, "beta": -0.02, "r": 1.2,
                      "delta": 0.12, "F_drive": 0.0, "F_brake": 0.0, "t": 2.0})
    u = np.zeros(plain.u.size)
    z = np.array([0.5, 9.0])
    out0 = plain.evaluate(x[None], u[None], z[None], plain.param_values(problem))
    zc = np.r_[z, np.zeros(4)]
    out = model.evaluate(x[None], u[None], zc[None], model.param_values(combined))
    y0, y = plain.y.columns(out0["y"]), model.y.columns(out["y"])
    for w in ("fl", "fr", "rl", "rr"):
        assert y[f"Fy_{w}"][0] == pytest.approx(y0[f"Fy_{w}"][0], rel=1e-14)
    assert np.allclose(out["alg"][0, 2:], 0.0, atol=1e-14)
    # a drive force: the rear slip ratios that carry it close the residual
    x[plain.x.index("F_drive")] = 600.0
    out = model.evaluate(x[None], u[None], zc[None], model.param_values(combined))
    assert np.all(out["alg"][0, 4:] > 0)  # the rear tyres must slip to drive
    kappa_r = model.solve_algebraic(zc, x, u, model.param_values(combined))[4:]
    assert np.all((kappa_r > 0) & (kappa_r < combined.tyre.combined.kappa_peak))
    zk = np.r_[z, 0.0, 0.0, kappa_r]
    yk = model.y.columns(model.evaluate(x[None], u[None], zk[None],
                                        model.param_values(combined))["y"])
    assert abs(yk["Fy_rl"][0]) < abs(y0["Fy_rl"][0])


@pytest.mark.slow
def test_the_hairpin_solves_with_the_combined_slip_magic_formula():
    problem = uo.load_problem(HAIRPIN, COMBINED_MF)
    times = {}
    for name in FREE:
        r = uo.solve_robust(problem, name)
        assert r.success, (name, r.status)
        times[name] = r.final_time
        traj = r.trajectory
        limit = problem.tyre.combined.kappa_peak
        for w in ("fl", "fr", "rl", "rr"):
            assert np.max(np.abs(traj[f"kappa_{w}"])) <= limit * (1 + 1e-6)
    assert times["four_wheel_free"] >= times["bicycle_free"]
    assert times["bicycle_free"] >= point_mass_time(problem)


# --- the control regularisations -----------------------------------------------------------------

def _fixed_mesh_solve(name: str, model: str, N: int, weight: float | None):
    """The problem's cold solve on its fixed default mesh of N intervals with
    ``transcription.jump_weight`` = ``weight`` (None: the manoeuvre's own)."""
    from uturn_ocp.solve import nlp
    problem = uo.override(uo.load_problem(bundled(name)), {"transcription.place": False,
                                                             "transcription.jump_weight": weight})
    solution = nlp.solve(problem, model, N)
    assert solution.success, solution.status
    assert solution.transcription.ocp.jump_weight == (JUMP_WEIGHT if weight is None else weight)
    U = solution.w[solution.transcription.index["U"]]  # (N, controls), scaled
    return solution.final_time, np.sum(np.diff(U, axis=0) ** 2, axis=0)


def test_the_jump_weight_is_the_manoeuvres_unless_the_problem_sets_it():
    """``transcription.jump_weight`` null leaves each manoeuvre's own weight in its NLP (the
    free-speed JUMP_WEIGHT, none on the U-turn), a value replaces it (0 switches the term
    off), and the two are different NLPs: the objective at one point differs by the weight
    times the summed squared jumps there."""
    from uturn_ocp.solve import nlp
    hairpin, uturn = uo.load_problem(HAIRPIN), uo.load_problem()
    assert nlp.transcription(hairpin, "bicycle_free", 8).ocp.jump_weight == JUMP_WEIGHT
    assert nlp.transcription(uturn, "bicycle", 8).ocp.jump_weight == 0.0
    for weight in (0.0, 3e-5):
        for problem, model in ((hairpin, "bicycle_free"), (uturn, "bicycle")):
            changed = uo.override(problem, {"transcription.jump_weight": weight})
            assert nlp.transcription(changed, model, 8).ocp.jump_weight == weight
    plain = nlp.transcription(uo.override(hairpin, {"transcription.jump_weight": 0.0}),
                              "bicycle_free", 8)
    weighted = nlp.transcription(hairpin, "bicycle_free", 8)
    P, w = nlp.default_start(hairpin, weighted)
    jumps = float(ca.Function("jumps", [weighted.nlp["x"], weighted.nlp["p"]],
                              [weighted.jumps])(w, P))
    assert jumps > 0
    assert weighted.objective(w, P) - plain.objective(w, P) == pytest.approx(
        JUMP_WEIGHT * jumps, rel=1e-9)


@pytest.mark.slow
def test_the_jump_regularisation_removes_a_chattering_steer_and_moves_no_smooth_optimum():
    """Without the weight on the control jumps between intervals, the FS EV hairpin's
    bicycle at N = 160 flips its steer rate between intervals (a mesh artefact); with it the
    steer rate's squared jumps fall to a fifth or less, for a time within 3e-4 of itself
    (slower). On the default four-wheel hairpin at N = 40, whose optimum does not chatter, the
    time moves by less than 2e-5 of itself."""
    assert JUMP_WEIGHT > 0
    T_off, jumps_off = _fixed_mesh_solve("fs_ev_hairpin", "bicycle_free", 160, 0.0)
    T_on, jumps_on = _fixed_mesh_solve("fs_ev_hairpin", "bicycle_free", 160, None)
    assert jumps_on[0] <= jumps_off[0] / 5, (jumps_on, jumps_off)
    assert abs(T_on - T_off) / T_off < 3e-4
    T_off, _ = _fixed_mesh_solve("nvf_hairpin", "four_wheel_free", 40, 0.0)
    T_on, _ = _fixed_mesh_solve("nvf_hairpin", "four_wheel_free", 40, None)
    assert abs(T_on - T_off) / T_off < 2e-5
