"""The suspension: the sprung mass rolling on springs, anti-roll bars and dampers about the
axis through the roll centres, and the lateral load transfer that follows, part at once
(through the roll centres and the unsprung masses) and part through the roll (docs/model.md
§15); at free speed also pitching on the springs and dampers about their elastic centre, and
the longitudinal load transfer that follows, part at once (the unsprung masses, the anti-dive
and anti-squat links, the aerodynamic moment) and part through the pitch. Pure functions of a
parameter mapping ``q`` (``PARAMS``, ``PITCH_PARAMS`` and the chassis' ``m``, ``wf``, ``L``,
``h``, ``tf``, ``tr``; SI units), on floats and CasADi symbols alike, as ``blocks``.
"""
from __future__ import annotations

import casadi as ca

from ..config.errors import ProblemError
from ..config.schema import value_at
from .blocks import (G, cg_distances, downforce, drag, free_speed_loads, lateral_load_transfer,
                     static_loads, wheel_loads)
from .layout import Entry, Layout


def _key(key: str, symbol: str, unit: str, description: str) -> Entry:
    return Entry(symbol, unit, description, source=f"vehicle.suspension.{key}")


PARAMS = Layout.of(
    _key("unsprung_mass_front", "m_uf", "kg", "unsprung mass, front axle"),
    _key("unsprung_mass_rear", "m_ur", "kg", "unsprung mass, rear axle"),
    _key("unsprung_cg_height", "h_u", "m", "height of the unsprung CG"),
    _key("roll_centre_front", "h_rcf", "m", "front roll-centre height"),
    _key("roll_centre_rear", "h_rcr", "m", "rear roll-centre height"),
    _key("wheel_rate_front", "k_wf", "N/m", "front wheel rate"),
    _key("wheel_rate_rear", "k_wr", "N/m", "rear wheel rate"),
    _key("anti_roll_front", "K_bf", "N m/rad", "front anti-roll bar"),
    _key("anti_roll_rear", "K_br", "N m/rad", "rear anti-roll bar"),
    _key("damping_front", "c_wf", "N s/m", "front wheel damping"),
    _key("damping_rear", "c_wr", "N s/m", "rear wheel damping"),
    _key("roll_inertia", "Ixs", "kg m^2", "roll inertia of the sprung mass"),
    _key("static_camber_front", "gamma_0f", "rad", "front static camber (< 0: top inwards)"),
    _key("static_camber_rear", "gamma_0r", "rad", "rear static camber"),
    _key("roll_camber_front", "k_gf", "rad/rad", "front camber change per body roll"),
    _key("roll_camber_rear", "k_gr", "rad/rad", "rear camber change per body roll"),
)
"""The suspension's parameters, each from its ``vehicle.suspension`` key."""
PITCH_PARAMS = Layout.of(
    _key("pitch_inertia", "Iys", "kg m^2", "pitch inertia of the sprung mass about its CG"),
    _key("anti_dive", "A_d", "-", "share of the braking pitch moment the links carry"),
    _key("anti_squat", "A_s", "-", "share of the driving pitch moment the links carry"),
)
"""The pitch's parameters (the free-speed model with roll and pitch reads them)."""
CHASSIS_KEYS = {"m": "vehicle.mass", "wf": "vehicle.weight_front", "L": "vehicle.wheelbase",
                "h": "vehicle.cg_height", "tf": "vehicle.track_front",
                "tr": "vehicle.track_rear"}
"""The chassis values the suspension's formulas read, by their YAML keys."""


def values(problem) -> dict:
    """``q`` of ``problem``'s suspension and chassis (numeric), for the closed forms."""
    layout = PARAMS + PITCH_PARAMS
    q = layout.unpack(layout.values(problem))
    q.update({name: value_at(problem, key) for name, key in CHASSIS_KEYS.items()})
    return q


def front_share(problem) -> float:
    """lambda_f the quasi-static models use [-]: ``vehicle.load_transfer_front`` if given,
    else, for a car with a ``vehicle.suspension``, its steady split (:func:`roll_steady`: the
    quasi-static model of the same car), else w_f (each axle transfers its own share)."""
    v = problem.vehicle
    if v.load_transfer_front is not None or v.suspension is None:
        return v.lambda_f
    return float(roll_steady(values(problem))[1])


def sprung_mass(q):
    """(m_s, a_s, h_s, h_ra): the sprung mass [kg], its CG's distance behind the front axle
    [m] and height [m], and the height of the roll axis (the line through the two roll
    centres) under that CG [m]. The unsprung masses ``m_uf``, ``m_ur`` sit on the axles at
    height ``h_u``; the whole car's CG is (a, h) (``cg_distances``, ``h``)."""
    m_u = q["m_uf"] + q["m_ur"]
    m_s = q["m"] - m_u
    a, _ = cg_distances(q)
    a_s = (q["m"] * a - q["m_ur"] * q["L"]) / m_s
    h_s = (q["m"] * q["h"] - m_u * q["h_u"]) / m_s
    h_ra = q["h_rcf"] + (q["h_rcr"] - q["h_rcf"]) * a_s / q["L"]
    return m_s, a_s, h_s, h_ra


def roll_stiffness(q):
    """(K_f, K_r): each axle's roll stiffness, springs and anti-roll bar, at the wheels
    [N m/rad]: K_i = k_wi t_i^2 / 2 + K_bi."""
    return (q["k_wf"] * q["tf"] ** 2 / 2 + q["K_bf"], q["k_wr"] * q["tr"] ** 2 / 2 + q["K_br"])


def roll_damping(q):
    """(C_f, C_r): each axle's roll damping [N m s/rad]: C_i = c_wi t_i^2 / 2."""
    return q["c_wf"] * q["tf"] ** 2 / 2, q["c_wr"] * q["tr"] ** 2 / 2


def roll_acceleration(phi, phi_rate, ay, q):
    """d^2 phi / dt^2 [rad/s^2] of the sprung mass rolling about the roll axis (small roll;
    phi > 0 rolls towards the right, the outside of a left turn at a_y > 0):
    (I_xs + m_s h'^2) phi'' = m_s h' (a_y + g phi) - K phi - C phi', h' = h_s - h_ra the roll
    arm, K and C the two axles' sums. The lateral shift of the sprung CG (g phi) adds to the
    moment; its effect on a_y and the inertia coupling with yaw are neglected."""
    m_s, _, h_s, h_ra = sprung_mass(q)
    arm = h_s - h_ra
    (K_f, K_r), (C_f, C_r) = roll_stiffness(q), roll_damping(q)
    moment = m_s * arm * (ay + G * phi) - (K_f + K_r) * phi - (C_f + C_r) * phi_rate
    return moment / (q["Ixs"] + m_s * arm ** 2)


def roll_transfer_parts(phi, phi_rate, ay, q):
    """((geometric, elastic) front, (geometric, elastic) rear): each axle's lateral load
    transfer per tyre [N] in its two parts, dF_zi t_i = m_si a_y h_rci + m_ui a_y h_u (the
    sprung mass' share on the axle through its roll centre, m_sf = m_s b_s / L, and the
    unsprung mass': at once) + K_i phi + C_i phi' (the suspension's moment: through the
    roll)."""
    m_s, a_s, _, _ = sprung_mass(q)
    (K_f, K_r), (C_f, C_r) = roll_stiffness(q), roll_damping(q)
    geometric = (m_s * (q["L"] - a_s) / q["L"] * ay * q["h_rcf"] + q["m_uf"] * ay * q["h_u"],
                 m_s * a_s / q["L"] * ay * q["h_rcr"] + q["m_ur"] * ay * q["h_u"])
    elastic = (K_f * phi + C_f * phi_rate, K_r * phi + C_r * phi_rate)
    return ((geometric[0] / q["tf"], elastic[0] / q["tf"]),
            (geometric[1] / q["tr"], elastic[1] / q["tr"]))


def roll_load_transfer(phi, phi_rate, ay, q):
    """(dF_zf, dF_zr): load gained by each outer (lost by each inner) tyre [N], per axle: the
    sum of its two parts (:func:`roll_transfer_parts`)."""
    (geo_f, el_f), (geo_r, el_r) = roll_transfer_parts(phi, phi_rate, ay, q)
    return geo_f + el_f, geo_r + el_r


def cambers(phi, q):
    """(gamma_fl, gamma_fr, gamma_rl, gamma_rr): each wheel's camber relative to the road
    [rad], > 0 the top of the wheel leaning to the left (+y), so that its camber thrust pushes
    left (``ForceLaw.force``). A static camber gamma_0 (< 0: top inwards) is gamma_0 on a left
    wheel and -gamma_0 on a right one; a body roll phi (> 0: towards the right) leans both
    wheels of an axle to the right by k_g phi (k_g = 1: with the body; 0: camber gain holds
    them)."""
    return (q["gamma_0f"] - q["k_gf"] * phi, -q["gamma_0f"] - q["k_gf"] * phi,
            q["gamma_0r"] - q["k_gr"] * phi, -q["gamma_0r"] - q["k_gr"] * phi)


def roll_steady(q):
    """The steady roll per lateral acceleration (the roll gradient) phi / a_y [rad s^2/m] and
    the quasi-static model with the same steady loads, (lambda_f, h_eq): its front share of
    the transfer and the CG height whose m a_y h_eq is the total (the sprung CG's lateral
    shift makes h_eq > h). Closed forms: phi / a_y = m_s h' / (K - m_s g h'),
    dF_zi t_i / a_y = m_si h_rci + m_ui h_u + K_i phi / a_y."""
    m_s, a_s, h_s, h_ra = sprung_mass(q)
    arm = h_s - h_ra
    K_f, K_r = roll_stiffness(q)
    gradient = m_s * arm / (K_f + K_r - m_s * G * arm)
    front = m_s * (q["L"] - a_s) / q["L"] * q["h_rcf"] + q["m_uf"] * q["h_u"] + K_f * gradient
    rear = m_s * a_s / q["L"] * q["h_rcr"] + q["m_ur"] * q["h_u"] + K_r * gradient
    return gradient, front / (front + rear), (front + rear) / q["m"]


def pitch_centre(q):
    """(a_e, b_e): the elastic centre of the springs, its distance behind the front axle and
    ahead of the rear axle [m], where k_wf a_e = k_wr b_e: the springs' forces of a pitch about
    it are a pure couple (no heave)."""
    a_e = q["L"] * q["k_wr"] / (q["k_wf"] + q["k_wr"])
    return a_e, q["L"] - a_e


def pitch_stiffness(q):
    """K_theta = 2 (k_wf a_e^2 + k_wr b_e^2) [N m/rad], about the elastic centre (the bars do
    not act in pitch: both sides move together)."""
    a_e, b_e = pitch_centre(q)
    return 2 * (q["k_wf"] * a_e ** 2 + q["k_wr"] * b_e ** 2)


def pitch_damping(q):
    """C_theta = 2 (c_wf a_e^2 + c_wr b_e^2) [N m s/rad], the dampers' moment about the elastic
    centre. Where c_wf a_e != c_wr b_e the dampers also push the body up or down; with no
    heave degree of freedom that force is neglected (its moment is kept, as a couple)."""
    a_e, b_e = pitch_centre(q)
    return 2 * (q["c_wf"] * a_e ** 2 + q["c_wr"] * b_e ** 2)


def pitch_inertia(q):
    """I_theta = I_ys + m_s (h_s^2 + (a_s - a_e)^2) [kg m^2]: the sprung mass about the pitch
    axis, the lateral line through the elastic centre at the ground, where the tyres' forces
    act (the roll's I_xs + m_s h'^2 with the roll axis at the ground: h' = h_s)."""
    m_s, a_s, h_s, _ = sprung_mass(q)
    a_e, _ = pitch_centre(q)
    return q["Iys"] + m_s * (h_s ** 2 + (a_s - a_e) ** 2)


ANTI_BLEND = 0.01
"""eps of the anti fractions' blend, in units of m g [-]: (A_d F_b + A_s F_d) / (F_b + F_d
+ eps). Smooth where neither force acts (it is 0 there, both forces being >= 0); a larger eps
blurs the blend where the forces are small, a smaller one steepens it (dA/dF ~ A / eps at
zero force). At eps = 0.01 m g (39 N for a 400 kg car, below the rolling resistance) the
fraction is within 1 % of A_d or A_s from 100 eps on, and an error of A in the blend moves at
most A m_s h_s (eps / m) / L of load (2 N on the NVF car)."""


def anti_fraction(F_drive, F_brake, q):
    """A [-]: the share of the sprung mass' pitch moment the links carry at once, the
    anti-dive fraction A_d while braking, the anti-squat fraction A_s while driving, blended
    by the two forces [N] (``ANTI_BLEND``)."""
    eps = ANTI_BLEND * q["m"] * G
    return (q["A_d"] * F_brake + q["A_s"] * F_drive) / (F_brake + F_drive + eps)


def pitch_acceleration(theta, theta_rate, ax, anti, q):
    """d^2 theta / dt^2 [rad/s^2] of the sprung mass pitching about its pitch axis (small
    pitch; theta > 0 nose down, ISO; ``anti`` the fraction A of :func:`anti_fraction`):
    I_theta theta'' = -(1 - A) m_s a_x h_s - K_theta theta - C_theta theta'. The forward shift
    of the sprung CG (h_s theta) and its gravity moment m_s g h_s theta are left out, unlike
    in the roll: so the pitch's steady transfer is exactly the quasi-static (m a_x h +
    F_D,x h_cp) / L that every free-speed model shares (the term is m_s g h_s / K_theta,
    1.5 % of the springs' moment on the NVF car), where the roll's twin takes h_eq instead.
    The aerodynamic pitch moment acts at once, as the downforce: it does not pitch the body."""
    m_s, _, h_s, _ = sprung_mass(q)
    moment = (-(1 - anti) * m_s * ax * h_s - pitch_stiffness(q) * theta
              - pitch_damping(q) * theta_rate)
    return moment / pitch_inertia(q)


def pitch_load_transfer(theta, theta_rate, ax, anti, drag_x, q):
    """dF_z [N]: the load each rear tyre gains (each front tyre loses) at body-longitudinal
    acceleration a_x, the drag's body-longitudinal component ``drag_x`` [N] at h_cp:
    [m_u a_x h_u + A m_s a_x h_s - K_theta theta - C_theta theta' + F_D,x h_cp] / (2 L), the
    unsprung masses', the links' (``anti``) and the aerodynamic moments at once, the springs'
    and dampers' couple through the pitch (nose down unloads the rear). In a steady state
    (-K_theta theta = (1 - A) m_s a_x h_s) it is ``blocks.longitudinal_load_transfer``,
    m_s h_s + m_u h_u being m h."""
    m_s, _, h_s, _ = sprung_mass(q)
    moment = ((q["m_uf"] + q["m_ur"]) * ax * q["h_u"] + anti * m_s * ax * h_s
              - pitch_stiffness(q) * theta - pitch_damping(q) * theta_rate
              + drag_x * q["h_cp"])
    return moment / (2 * q["L"])


def pitch_steady(ax, anti, q):
    """theta [rad] of a steady pitch at a_x with the anti fraction A: -(1 - A) m_s a_x h_s /
    K_theta."""
    m_s, _, h_s, _ = sprung_mass(q)
    return -(1 - anti) * m_s * ax * h_s / pitch_stiffness(q)


def timed_loads(ax, ay, V, beta, x, q):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N] with the load transfer timed by the suspension: the
    static loads, the downforce split by its balance, the longitudinal transfer through the
    pitch (:func:`pitch_load_transfer`, the anti fraction from the states ``F_drive`` and
    ``F_brake``), the lateral transfer through the roll (:func:`roll_load_transfer`); ``x``
    the states by name (``phi``, ``phi_rate``, ``theta``, ``theta_rate``)."""
    Nf, Nr = static_loads(q)
    lift = downforce(V, q)
    anti = anti_fraction(x["F_drive"], x["F_brake"], q)
    dx = pitch_load_transfer(x["theta"], x["theta_rate"], ax, anti, drag(V, q) * ca.cos(beta),
                             q)
    front = Nf - dx + q["aero_front"] * lift / 2
    rear = Nr + dx + (1 - q["aero_front"]) * lift / 2
    return wheel_loads(front, rear, *roll_load_transfer(x["phi"], x["phi_rate"], ay, q))


def steady_loads(ax, ay, V, beta, q):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N] of the timed loads in a steady state (roll and pitch
    settled): the quasi-static free-speed loads (``blocks.free_speed_loads``) with the lateral
    transfer split and raised as the roll's steady state has it (lambda_f and h_eq of
    :func:`roll_steady`), the longitudinal transfer the quasi-static one."""
    _, lam, h_eq = roll_steady(q)
    Fz = free_speed_loads(ax, ay, V, beta, q, False)
    return wheel_loads(Fz[0], Fz[2], *lateral_load_transfer(ay, {**q, "lambda_f": lam,
                                                                   "h": h_eq}))


MIN_SPRUNG_SHARE = 0.5
"""The sprung mass is at least this share of the car's [-] (an FS car's unsprung masses are
about 15 % of it)."""


def check(problem, changed=()) -> None:
    """A ProblemError unless the suspension makes a car that stands: the unsprung masses
    leave a sprung mass of at least MIN_SPRUNG_SHARE of the car, its CG above the ground and
    between the axles, and the roll stiffness exceeds the sprung mass' gravity moment about
    the roll axis (m_s g h' per radian). The key named is an overridden one (``changed``) if
    one is involved."""
    if problem.vehicle.suspension is None:
        return
    q = values(problem)
    base = "vehicle.suspension."

    def blame(keys, allowed):
        key = next((k for k in keys if k in changed), keys[0])
        raise ProblemError(key, value_at(problem, key), allowed)

    masses = (base + "unsprung_mass_front", base + "unsprung_mass_rear", "vehicle.mass")
    if q["m_uf"] + q["m_ur"] > (1 - MIN_SPRUNG_SHARE) * q["m"]:
        blame(masses, f"must leave a sprung mass of at least {MIN_SPRUNG_SHARE:g} of "
              f"the car: unsprung masses {q['m_uf']:.6g} + {q['m_ur']:.6g} kg together at most "
              f"{(1 - MIN_SPRUNG_SHARE) * q['m']:.6g} kg (vehicle.mass = {q['m']:.6g} kg)")
    m_s, a_s, h_s, h_ra = sprung_mass(q)
    if not 0 < a_s < q["L"]:
        blame(masses, f"must put the sprung mass' CG between the axles: it is "
              f"{a_s:.6g} m behind the front axle (wheelbase {q['L']:.6g} m)")
    if h_s <= 0:
        blame((base + "unsprung_cg_height", "vehicle.cg_height") + masses,
              f"must leave the sprung mass' CG above the ground: h_s = {h_s:.6g} m (the CG "
              f"height {q['h']:.6g} m less the unsprung masses at {q['h_u']:.6g} m)")
    K = sum(roll_stiffness(q))
    gravity = m_s * G * (h_s - h_ra)
    if K <= gravity:
        stiffness = tuple(base + k for k in ("wheel_rate_front", "wheel_rate_rear",
                                             "anti_roll_front", "anti_roll_rear"))
        blame(stiffness, f"must give a roll stiffness K (k_w t^2 / 2 per axle plus the "
              f"bars) above the sprung mass' gravity moment m_s g h' = {gravity:.6g} N m/rad, "
              f"or the body falls over: K = {K:.6g} N m/rad")
