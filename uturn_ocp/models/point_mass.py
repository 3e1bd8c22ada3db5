"""A point mass with the car's peak grip: a lower bound on the free-speed manoeuvre times.

The car's total horizontal tyre force lies in the Minkowski sum of its four friction ellipses,
the ellipse with semi-axes lambda sum D_i and sum D_i. D is concave in the load, so
sum D_i <= 4 D(sum F_zi / 4) (Jensen): the point mass is given the ellipse of that bound,
(F_lon / lambda)^2 + F_lat^2 <= (4 D((m g + F_L) / 4))^2, the car's mass, power, drive and
brake limits, drag and rolling resistance, and none of its yaw, steer, load transfer or rate
limits. No car can do better, so its time is a bound (tests/test_free_speed.py).

States (s, n, xi, V, t); controls: the longitudinal and lateral forces; xi is the heading of
its velocity relative to the road.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .base import PathLimit, VehicleModel
from .blocks import G, WHEELS, downforce, drag
from .free_speed import ALGEBRAICS, PARAMS, POWER, SPEED, drive_force_max, spatial
from .free_speed import STATES as FREE_STATES
from .layout import Entry, Layout
from .tyres import TyreModel

STATES = Layout(tuple(e for e in FREE_STATES if e.name in ("s", "n", "xi", "V", "t")))
CONTROLS = Layout.of(
    Entry("F_lon", "N", "force along the velocity (drive > 0, brake < 0)", limit="F_lon_max",
          label="longitudinal_force"),
    Entry("F_lat", "N", "force normal to the velocity, to the left", limit="F_lat_max",
          label="lateral_force"),
)
OWN = Layout.of(
    Entry("F_lon_max", "N", "scale of F_lon: the larger of the drive and brake limits",
          source="vehicle.powertrain.max_drive_force",
          derive=lambda p: max(p.vehicle.brakes.max_force, drive_force_max(p))),
    Entry("F_lat_max", "N", "scale of F_lat: 4 m g", source="vehicle.mass",
          derive=lambda p: 4 * p.vehicle.mass * G),
)
OUTPUTS = Layout.of(
    *(Entry(f"Fz_{w}", "N", f"a quarter of the total load ({w})") for w in WHEELS),
    Entry("grip", "-", "use of the point mass's friction ellipse"),
    Entry("kappa_road", "1/m", "road curvature at s"),
    Entry("power", "W", "drive power max(F_lon, 0) V"),
)
ELLIPSE = PathLimit("ellipse", "-", 1, -np.inf, 0.0,
                    "(F_lon/lambda)^2 + F_lat^2 <= (4 D(F_z/4))^2 in units of (m g)^2")
DRIVE = PathLimit("drive", "-", 2, -np.inf, 1.0,
                  "F_lon <= F_drive,max and -F_lon <= F_brake,max (in units of each)",
                  ("drive", "brake"))
LIMITS = (ELLIPSE, DRIVE, POWER, SPEED)


def build(tyre: TyreModel) -> VehicleModel:
    params = PARAMS + OWN + tyre.params
    x, xs = STATES.symbols("x")
    u, us = CONTROLS.symbols("u")
    z, zs = ALGEBRAICS.symbols("z")
    p, q = params.symbols("p")
    V, n, xi = xs["V"], xs["n"], xs["xi"]
    m = q["m"]
    load = m * G + downforce(V, q)
    grip = 4 * tyre.grip(load / 4, q)
    resist = drag(V, q) + q["c_rr"] * load
    kappa = q["kappa"]
    ds_dt = V * ca.cos(xi) / (1 - n * kappa)
    per_time = {"n": V * ca.sin(xi), "xi": us["F_lat"] / (m * V) - kappa * ds_dt,
                "V": zs["ax"]}
    per_s, _ = spatial(per_time, V, xi, n, kappa)
    xdot = STATES.stack(per_s)
    alg = ca.vertcat(zs["ax"] - (us["F_lon"] - resist) / m, zs["ay"] - us["F_lat"] / m)
    lam = q["mu_ratio"]
    F_lon, F_lat = us["F_lon"], us["F_lat"]
    h = ca.vertcat(((F_lon / lam) ** 2 + F_lat ** 2 - grip ** 2) / (m * G) ** 2,
                   F_lon / q["F_drive_max"], -F_lon / q["F_brake_max"],
                   F_lon * V / q["P_max"], V)
    h_scale = ca.vertcat(1.0, q["F_drive_max"], q["F_brake_max"], q["P_max"], 1.0)
    use = ca.sqrt((F_lon / lam) ** 2 + F_lat ** 2) / ca.fmax(grip, 1e-6)
    y = ca.vertcat(ca.repmat(load / 4, 4, 1), use, kappa, ca.fmax(F_lon, 0) * V)
    f = ca.Function("point_mass_free", [x, u, z, p], [xdot, alg, h, h_scale, y],
                    ["x", "u", "z", "p"], ["xdot", "alg", "h", "h_scale", "y"])
    assert not f.has_free()
    return VehicleModel("point_mass_free", tyre, STATES, CONTROLS, ALGEBRAICS, params, OUTPUTS,
                        LIMITS, f, traits={"speed": "free", "lateral": False})
