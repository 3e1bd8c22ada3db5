"""The physics blocks the models are built from, each testable alone: geometry, loads, slips,
chassis (dymos' racecar: NormalForceODE -> TireODE -> CarODE).

Every function is pure and works on floats and CasADi symbols alike. ``q`` is a parameter
mapping (``m``, ``wf``, ``L``, ``h``, ``tf``, ``tr``, ``lambda_f``, ``V``, ``Iz``; SI units),
``x`` a state mapping by name (``models.base.STATES``).
"""
from __future__ import annotations

import casadi as ca

G = 9.81
"""Gravitational acceleration g [m/s^2] (the paper's value)."""

WHEELS = ("fl", "fr", "rl", "rr")
"""Wheel suffixes: front-left, front-right, rear-left, rear-right."""
SIDES = (1.0, -1.0, 1.0, -1.0)
"""The side of each of the ``WHEELS``: +1 left, -1 right (a handed tyre's mirror image)."""


def cg_distances(q):
    """(a, b): CG to front and to rear axle [m] from the wheelbase L and weight split w_f."""
    return (1 - q["wf"]) * q["L"], q["wf"] * q["L"]


def static_loads(q):
    """(F_zf0, F_zr0): static vertical load of one front and of one rear tyre [N]."""
    m_g = q["m"] * G
    return q["wf"] * m_g / 2, (1 - q["wf"]) * m_g / 2


def lateral_load_transfer(ay, q):
    """(dF_zf, dF_zr): load gained by each outer (lost by each inner) tyre [N].

    dF_zf = lambda_f m a_y h / t_f, dF_zr = (1 - lambda_f) m a_y h / t_r; a_y > 0 is a left
    turn, so the right wheels are outer.
    """
    moment = q["m"] * ay * q["h"]
    return q["lambda_f"] * moment / q["tf"], (1 - q["lambda_f"]) * moment / q["tr"]


def wheel_loads(front, rear, dFf, dFr):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N] of one front and one rear tyre's load ``front``,
    ``rear`` before the lateral transfer and each axle's transfer per tyre ``dFf``, ``dFr``
    (a_y > 0, a left turn: the right, outer, tyres gain)."""
    return ca.vertcat(front - dFf, front + dFf, rear - dFr, rear + dFr)


def transferred_loads(ay, q):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N]: the static loads with the lateral transfer at a_y."""
    return wheel_loads(*static_loads(q), *lateral_load_transfer(ay, q))


def slip_angles(x, q):
    """Axle slip angles (alpha_f, alpha_r) [rad] of the single-track kinematics at speed V."""
    beta, r, delta = x["beta"], x["r"], x["delta"]
    V = q["V"]
    a, b = cg_distances(q)
    alpha_f = delta - ca.atan2(V * ca.sin(beta) + a * r, V * ca.cos(beta))
    alpha_r = -ca.atan2(V * ca.sin(beta) - b * r, V * ca.cos(beta))
    return alpha_f, alpha_r


def lateral_acceleration(delta, Fyf, Fyr, q):
    """a_y = (F_yf cos delta + F_yr) / m [m/s^2] (body-lateral)."""
    return (Fyf * ca.cos(delta) + Fyr) / q["m"]


def tyre_force_sums(delta, Fx, Fy, q):
    """(F_X, F_Y, M_z): the four tyres' forces summed in the body frame [N] and their yaw
    moment about the CG [N m]; ``Fx``, ``Fy`` (4,) in each tyre's own frame, in ``WHEELS``
    order, the front tyres steered by delta.

    Each tyre sits at (a, +-t_f/2) or (-b, +-t_r/2) (x forward, y left); its body-frame force
    is (F_x cos delta_i - F_y sin delta_i, F_x sin delta_i + F_y cos delta_i) and its moment
    x_i F_y,i - y_i F_x,i. So M_z = a (F_xf sin delta + F_yf cos delta) - b F_yr
    + (t_f/2) sin delta (F_y,fl - F_y,fr) + (t_f/2) cos delta (F_x,fr - F_x,fl)
    + (t_r/2) (F_x,rr - F_x,rl): the steered front track's moment (the third term) is the
    four-wheel model's own; it vanishes where both tyres of an axle carry the same force (the
    bicycle).
    """
    a, b = cg_distances(q)
    c, s = ca.cos(delta), ca.sin(delta)
    position = ((a, q["tf"] / 2), (a, -q["tf"] / 2), (-b, q["tr"] / 2), (-b, -q["tr"] / 2))
    FX = FY = Mz = 0
    for i, (x_i, y_i) in enumerate(position):
        steered = i < 2
        fx = Fx[i] * c - Fy[i] * s if steered else Fx[i]
        fy = Fx[i] * s + Fy[i] * c if steered else Fy[i]
        FX, FY, Mz = FX + fx, FY + fy, Mz + x_i * fy - y_i * fx
    return FX, FY, Mz


def chassis(x, u, Fy, q) -> dict:
    """State derivatives {name: d/dt} of the constant-speed planar rigid body [SI] under the
    tyres' lateral forces ``Fy`` (4,) (``WHEELS`` order): a_y from the axle sums, the yaw
    moment of :func:`tyre_force_sums` (with the steered front track's term)."""
    psi, beta, r, delta = x["psi"], x["beta"], x["r"], x["delta"]
    V = q["V"]
    _, _, Mz = tyre_force_sums(delta, [0, 0, 0, 0], Fy, q)
    course = psi + beta
    return {"x": V * ca.cos(course),
            "y": V * ca.sin(course),
            "psi": r,
            "beta": lateral_acceleration(delta, Fy[0] + Fy[1], Fy[2] + Fy[3], q) / V - r,
            "r": Mz / q["Iz"],
            "delta": u["delta_rate"]}


# --- free speed: longitudinal transfer, aero, resistance ---------------------------------------

def longitudinal_load_transfer(ax, drag_x, q):
    """dF_z: load each rear tyre gains (each front tyre loses) at body-longitudinal
    acceleration a_x with the drag's body-longitudinal component ``drag_x`` acting at the
    aerodynamic centre of pressure, height h_cp [N]: (m a_x h + F_D,x h_cp) / L for the axle,
    half of it per tyre (pitch moments about the CG: the ground forces carry m a_x + F_D,x at
    -h, the drag -F_D,x at h_cp - h)."""
    return (q["m"] * ax * q["h"] + drag_x * q["h_cp"]) / (2 * q["L"])


def downforce(V, q):
    """Aerodynamic downforce 1/2 rho C_l A V^2 [N]."""
    return 0.5 * q["rho"] * q["ClA"] * V * V


def drag(V, q):
    """Aerodynamic drag 1/2 rho C_d A V^2 [N]."""
    return 0.5 * q["rho"] * q["CdA"] * V * V


def free_speed_loads(ax, ay, V, beta, q, lateral: bool):
    """(F_zfl, F_zfr, F_zrl, F_zrr) [N]: static loads, the longitudinal transfer at a_x (with
    the drag's pitch moment, the drag along the velocity at sideslip beta), the downforce
    split by its balance and (``lateral``: the four-wheel model) the lateral transfer at
    a_y."""
    Nf, Nr = static_loads(q)
    dx = longitudinal_load_transfer(ax, drag(V, q) * ca.cos(beta), q)
    lift = downforce(V, q)
    front = Nf - dx + q["aero_front"] * lift / 2
    rear = Nr + dx + (1 - q["aero_front"]) * lift / 2
    if not lateral:
        return ca.vertcat(front, front, rear, rear)
    return wheel_loads(front, rear, *lateral_load_transfer(ay, q))


def wheel_shares(front):
    """Shares (fl, fr, rl, rr) of a total force with ``front`` on the front axle, split evenly
    left/right (an open differential, a fixed brake balance) [-]."""
    return ca.vertcat(front / 2, front / 2, (1 - front) / 2, (1 - front) / 2)
