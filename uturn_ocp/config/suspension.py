"""The ``vehicle.suspension`` section: what a model with roll needs of the car's suspension
(``four_wheel_roll``; the other models do not read it). Per axle: the unsprung mass, the roll
centre's height, the wheel rate of the springs and the wheel damping of the dampers (both at
the wheel, per side, so that the roll stiffness and damping follow from the track), and the
anti-roll bar's roll stiffness, the static camber and how the camber follows the roll;
for the sprung mass its roll and pitch inertias; the anti-dive and anti-squat fractions
of the links (the free-speed model with roll and pitch, ``four_wheel_roll_free``, reads
the pitch's keys). SI units.
"""
from __future__ import annotations

from typing import Annotated

from pydantic import Field

from .frozen import _Frozen

Mass = Annotated[float, Field(ge=0, le=500)]
Height = Annotated[float, Field(ge=-0.5, le=2)]
WheelRate = Annotated[float, Field(gt=0, le=1e9)]
WheelDamping = Annotated[float, Field(ge=0, le=1e8)]
BarStiffness = Annotated[float, Field(ge=0, le=1e9)]
Camber = Annotated[float, Field(ge=-0.2, le=0.2)]
RollCamber = Annotated[float, Field(ge=-1, le=2)]
AntiFraction = Annotated[float, Field(ge=0, le=1)]


class Suspension(_Frozen):
    """Roll of the sprung mass about the axis through the two roll centres (docs/model.md
    §15), against the springs, the anti-roll bars and the dampers; at free speed also its
    pitch about the springs' elastic centre, against the springs and dampers, with the
    anti-dive and anti-squat links carrying a share of the pitch moment at once."""

    unsprung_mass_front: Mass = Field(
        description="m_uf, unsprung mass of the front axle, both corners (wheels, uprights, "
        "brakes, half the links) [kg]")
    unsprung_mass_rear: Mass = Field(description="m_ur, unsprung mass of the rear axle [kg]")
    unsprung_cg_height: Annotated[float, Field(gt=0, le=1)] = Field(
        description="h_u, height of the unsprung masses' CG, about the wheel centre [m]")
    roll_centre_front: Height = Field(
        description="h_rcf, front roll-centre height above ground [m]: the lateral force "
        "through it transfers load geometrically, at once")
    roll_centre_rear: Height = Field(description="h_rcr, rear roll-centre height [m]")
    wheel_rate_front: WheelRate = Field(
        description="k_wf, vertical stiffness of one front spring at the wheel [N/m]; the "
        "springs' roll stiffness is k_wf t_f^2 / 2")
    wheel_rate_rear: WheelRate = Field(description="k_wr, rear wheel rate [N/m]")
    anti_roll_front: BarStiffness = Field(
        default=0.0, description="K_bf, roll stiffness of the front anti-roll bar at the "
        "wheels [N m/rad]")
    anti_roll_rear: BarStiffness = Field(default=0.0,
                                         description="K_br, rear anti-roll bar [N m/rad]")
    damping_front: WheelDamping = Field(
        description="c_wf, damping of one front damper at the wheel [N s/m]; the roll "
        "damping is c_wf t_f^2 / 2")
    damping_rear: WheelDamping = Field(description="c_wr, rear wheel damping [N s/m]")
    roll_inertia: Annotated[float, Field(gt=0, le=5000)] = Field(
        description="I_xs, roll moment of inertia of the sprung mass about its own CG [kg m^2]")
    static_camber_front: Camber = Field(
        default=0.0, description="gamma_0f, static camber of the front wheels [rad]: < 0 the "
        "top of the wheel leans inwards (towards the car's centre line)")
    static_camber_rear: Camber = Field(default=0.0,
                                       description="gamma_0r, rear static camber [rad]")
    roll_camber_front: RollCamber = Field(
        default=1.0, description="k_gf, camber change of a front wheel relative to the road "
        "per radian of body roll [rad/rad]: 1, the wheel leans with the body (no camber gain); "
        "0, the suspension's camber gain keeps it at its static camber")
    roll_camber_rear: RollCamber = Field(default=1.0,
                                         description="k_gr, rear roll camber [rad/rad]")
    pitch_inertia: Annotated[float, Field(gt=0, le=5000)] = Field(
        description="I_ys, pitch moment of inertia of the sprung mass about its own CG "
        "[kg m^2]; required (it sets the pitch frequency), as roll_inertia")
    anti_dive: AntiFraction = Field(
        default=0.0, description="A_d, share of the sprung mass' pitch moment under braking "
        "that the front and rear links carry at once, not through the springs [-] (0: none, "
        "1: no dive)")
    anti_squat: AntiFraction = Field(
        default=0.0, description="A_s, the same under drive [-] (0: none, 1: no squat)")
