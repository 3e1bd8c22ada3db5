"""The paper reproduced: its arithmetic, and the same fixed input on both models
(``analysis.paper``), and the script that writes them (``scripts/reproduce_paper.py``, run as
docs/paper.md says, never imported)."""
import json
import subprocess
import sys

import numpy as np
import pytest

import uturn_ocp as uo
from uturn_ocp.analysis import paper
from uturn_ocp.models import TyreModel, build

from helpers import ROOT, bundled, env

SCRIPT = ROOT / "scripts" / "reproduce_paper.py"
NVF = uo.load_problem()


@pytest.mark.slow
def test_script_runs_headless_and_reproduces_the_weight_transfer(tmp_path):
    headless = env()
    headless.pop("DISPLAY", None)
    proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path)], env=headless,
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("fixed_input.png", "optimal_turns.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads((tmp_path / "paper.json").read_text())
    a = data["arithmetic"]
    for ours, theirs in zip(a["paper"]["transfer_per_wheel"], (470.0, 717.0)):
        assert ours == pytest.approx(theirs, rel=0.01)
    for ours, theirs in zip(a["paper"]["transfer_per_axle"], (940.0, 1434.0)):
        assert ours == pytest.approx(theirs, rel=0.01)
    assert a["radius_at_1p2g"] == pytest.approx(8.495, rel=0.01)
    assert a["static_load_per_wheel"] == pytest.approx([824.04, 1137.96], rel=1e-6)
    # the paper's 17 m radii are ~0.6 g: far below either model's grip limit
    assert all(0.55 < g < 0.65 for g in a["paper_fixed_input_ay_g"].values())
    opt = data["optimal"]
    assert opt["four_wheel"]["effective_radius"] > opt["bicycle"]["effective_radius"]


def test_implied_ratio_is_the_inverse_of_the_transfer():
    ay = 1.2 * 9.81
    ratios = (paper.implied_h_over_t(470.0, 168.0, ay), paper.implied_h_over_t(717.0, 232.0, ay))
    assert paper.transfer(400.0, 0.42, ay, ratios) == pytest.approx((470.0, 717.0), rel=1e-12)
    # one ratio for both axles cannot give both of the paper's figures
    assert abs(ratios[0] - ratios[1]) / ratios[1] > 0.05


def test_grip_loss_is_the_quadratic_closed_form():
    g = NVF.tyre.grip
    k = -g.k_mu / g.fz_nom
    def D(F):
        return F * (g.mu_nom + g.k_mu * (F - g.fz_nom) / g.fz_nom)
    assert paper.grip_loss(D, 1137.96, 717.0) == pytest.approx(2 * k * 717.0 ** 2, rel=1e-9)


def test_same_input_near_the_limit_the_bicycle_turns_tighter():
    """Steer held at 0.21 rad: both cars settle inside their slip limits, the bicycle at
    1.43 g; the four-wheel car, with less axle grip and the steered front track's moment
    turning it out of the turn, settles at a lower a_y with the front working harder than the
    bicycle's (it understeers), so its course angle falls behind."""
    sims = paper.fixed_input(NVF, 0.21)
    bike, four = sims["bicycle"], sims["four_wheel"]
    assert bike.success and four.success
    slip = paper.slip_limit(NVF)
    assert slip == NVF.tyre.law.alpha_peak
    assert np.abs(paper.slip_angles(bike)).max() < slip
    assert np.abs(paper.slip_angles(four)).max() < slip
    assert four["ay"][-1] < 0.95 * bike["ay"][-1]
    assert np.abs(four["alpha_f"][-1]) > np.abs(bike["alpha_f"][-1])
    assert np.abs(four["alpha_f"][-1]) - np.abs(four["alpha_r"][-1]) > \
        np.abs(bike["alpha_f"][-1]) - np.abs(bike["alpha_r"][-1])
    assert bike.course_angle[-1] > four.course_angle[-1] + 0.1


def test_same_small_input_the_models_agree():
    """Far below the limit (0.09 rad, ~0.6 g, the paper's radii) the load transfer changes
    the path by well under 1 %: grip loss is quadratic in the transfer."""
    sims = paper.fixed_input(NVF, 0.09)
    chi_b, chi_f = (sims[m].course_angle[-1] for m in ("bicycle", "four_wheel"))
    assert chi_f == pytest.approx(chi_b, rel=0.01)


def test_dugoff_linear_range_is_blind_to_load_transfer():
    """Dugoff's linear range has C_alpha proportional to F_z, so an axle's force does not
    depend on how its load is shared: along the four-wheel run, the bicycle at the same state
    gives the same axle forces and a_y, and the yaw accelerations differ only by the steered
    front track's moment (t_f/2) sin delta (F_y,fl - F_y,fr) / I_z; the paths stay within
    2 cm over the 2 s."""
    dugoff = uo.load_problem(bundled("nvf_dugoff_table"))
    sims = paper.fixed_input(dugoff, 0.05, duration=2.0)
    b, f = sims["bicycle"], sims["four_wheel"]
    assert np.abs(f["Fz_fr"] - f["Fz_fl"]).max() > 100  # the load does move ...
    tyre = TyreModel.of(dugoff.tyre)
    states = np.column_stack([f[s] for s in ("x", "y", "psi", "beta", "r", "delta")])
    out = {}
    for m in ("bicycle", "four_wheel"):
        model = build(m, tyre)
        res = model.evaluate(states, np.zeros((states.shape[0], 1)), f["ay"][:, None],
                             model.param_values(dugoff))
        out[m] = (res["xdot"], dict(zip(model.y.names, res["y"].T)))
    (xb, yb), (xf, yf) = out["bicycle"], out["four_wheel"]
    for axle in (("fl", "fr"), ("rl", "rr")):  # ... and the axle forces do not see it
        np.testing.assert_allclose(yf[f"Fy_{axle[0]}"] + yf[f"Fy_{axle[1]}"],
                                   yb[f"Fy_{axle[0]}"] + yb[f"Fy_{axle[1]}"],
                                   rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(xf[:, :4], xb[:, :4], rtol=1e-10, atol=1e-12)
    track = dugoff.vehicle.track_front / 2 * np.sin(f["delta"]) * (yf["Fy_fl"] - yf["Fy_fr"])
    np.testing.assert_allclose(xf[:, 4] - xb[:, 4], track / dugoff.vehicle.yaw_inertia,
                               rtol=1e-9, atol=1e-12)
    assert np.abs(track).max() > 1.0  # [N m]
    for state in ("x", "y"):
        assert np.abs(b[state] - f[state]).max() < 2e-2, state


