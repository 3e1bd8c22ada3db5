# The NVF hairpin of nvf_hairpin.yaml with the suspension of nvf_roll.yaml and its pitch: the
# free-speed comparison of bicycle_free, four_wheel_free and four_wheel_roll_free (the load
# transfer timed by the sprung mass' roll and pitch). From the paper: mass, 42/58 weight
# split; aero off, as in the paper. The chassis, tyre, powertrain, brakes and road are those of
# nvf_hairpin.yaml (assumptions there); the suspension's values are FS-typical, each derived
# on its line (nvf_roll.yaml's, plus the pitch inertia and the anti fractions; pitch 4.3 Hz,
# damping ratio 0.82). SI units throughout: m, kg, s, N, W, rad.
name: nvf_roll_hairpin
description: >
  NVF Formula Student car (paper's 400 kg, 42/58, aero off) at free speed through the default
  hairpin with an FS-typical suspension (roll gradient 0.78 deg/g, roll 5.8 Hz, pitch 4.3 Hz,
  anti-dive 25 %, anti-squat 15 %): the timing of the load transfer against the quasi-static
  split.
vehicle:
  mass: 400.0                # m [kg] (paper)
  yaw_inertia: 110.0         # I_z [kg m^2] (assumed)
  wheelbase: 1.53            # L [m] (assumed)
  weight_front: 0.42         # w_f [-] (paper)
  cg_height: 0.30            # h [m] (assumed)
  track_front: 1.20          # t_f [m] (assumed)
  track_rear: 1.20           # t_r [m] (assumed)
  load_transfer_front: null  # lambda_f [-]; null with a suspension = its steady split (0.466 here)
  max_steer: 0.45            # delta_max [rad] road-wheel (assumed)
  max_steer_rate: 2.0        # delta_rate_max [rad/s] road-wheel (assumed)
  suspension:                # FS-typical assumptions (10-inch wheels, pushrod springs)
    unsprung_mass_front: 30.0   # m_uf [kg]: 15 kg a corner (wheel and tyre 5, upright, hub, brake 6, half the links and damper 4)
    unsprung_mass_rear: 32.0    # m_ur [kg]: the same with the drive shafts' half
    unsprung_cg_height: 0.23    # h_u [m]: the wheel centre, loaded radius of an 18x6-10 tyre
    roll_centre_front: 0.03     # h_rcf [m]: FS practice 20-60 mm
    roll_centre_rear: 0.05      # h_rcr [m]: a little higher at the rear
    wheel_rate_front: 24500.0   # k_wf [N/m]: ride frequency 3.0 Hz on the 69 kg front corner sprung mass
    wheel_rate_rear: 40400.0    # k_wr [N/m]: 3.2 Hz on the 100 kg rear corner sprung mass
    anti_roll_front: 15000.0    # K_bf [N m/rad]: with the springs' 17.6 kN m/rad, 49 % of the roll stiffness at the front
    anti_roll_rear: 5000.0      # K_br [N m/rad]: total K = 66.7 kN m/rad, a roll gradient of 0.78 deg/g
    damping_front: 1760.0       # c_wf [N s/m]: roll damping 2.53 kN m s/rad, damping ratio 0.70 in roll
    damping_rear: 1760.0        # c_wr [N s/m]: ride damping ratios 0.68 front, 0.44 rear
    roll_inertia: 25.0          # I_xs [kg m^2]: sprung mass with driver about its CG; roll natural frequency 5.8 Hz
    pitch_inertia: 65.0         # I_ys [kg m^2]: the 338 kg sprung mass with a 0.44 m radius of gyration (0.9 of its yaw inertia, 110 less the axles' 37)
    anti_dive: 0.25             # A_d [-]: FS practice 10-40 %; a quarter of the braking pitch moment through the wishbones' inclination
    anti_squat: 0.15            # A_s [-]: FS practice 0-30 % at the driven rear; less than the anti-dive
  aero:                      # off, as in the paper
    drag_area: 0.0           # C_d A [m^2]
    lift_area: 0.0           # C_l A [m^2]
    balance_front: 0.5       # [-] (unused with no downforce)
    air_density: 1.2         # rho [kg/m^3]
  rolling_resistance: 0.015  # c_rr [-] (assumed, a racing tyre on asphalt)
  powertrain:
    driven: rear             # rear-wheel drive, open differential (assumed)
    max_power: 80000.0       # P_max [W]: the FS electric limit (80 kW at the battery; losses neglected)
    max_drive_force: 1750.0  # per rear wheel [N] (assumed: ~230 N m motor x 3.5 ratio / 0.23 m wheel / 2)
    rise_time: 0.05          # 0 to full drive force [s] (assumed)
  brakes:
    balance_front: 0.60      # front share of the brake force [-] (assumed, typical FS)
    max_force: 8000.0        # total brake force [N] (assumed: enough to lock every wheel)
    rise_time: 0.05          # 0 to full brake force [s] (assumed)
tyre:
  grip:
    type: linear_load_sensitivity
    mu_nom: 1.6              # mu at F_z,nom [-] (assumed, nvf.yaml)
    k_mu: -0.2               # load sensitivity [-] (assumed, nvf.yaml)
    fz_nom: 1000.0           # F_z,nom [N] (assumed, nvf.yaml)
    longitudinal_ratio: 1.0  # mu_x / mu_y [-] (assumed: a circle)
  law:
    type: magic_formula
    shape: 1.45              # C [-] (assumed, nvf.yaml)
    alpha_peak: 0.13962634   # 8 deg [rad] (assumed, nvf.yaml)
road:
  inner_radius: 2.5          # [m]: 12 m outside diameter, 3.5 m wide
  width: 3.5                 # w [m]
  entry_length: 20.0         # [m]
  exit_length: 20.0          # [m]
  margin: 0.1                # tyre centre to road edge beyond half the track [m] (half a tyre width)
manoeuvre:
  type: hairpin
  entry_speed: 15.0          # V at the entry line [m/s]
  entry: fixed
transcription:
  scheme: radau
  degree: 4                  # collocation points per interval
  intervals: 40              # N (nodes on the arc's ends, the arc twice as dense)
