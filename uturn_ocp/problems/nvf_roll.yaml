# The NVF car of nvf.yaml with a suspension: the U-turn for the bicycle, the quasi-static
# four-wheel model and the four-wheel model whose load transfer is timed by the roll.
# From the paper: mass, 42/58 weight split, speed. Everything else is a stated assumption;
# the suspension's values are FS-typical, each derived on its line.
# SI units throughout: m, kg, s, N, rad.
name: nvf_roll
description: >
  NVF Formula Student car (paper's 400 kg, 42/58, 10 m/s) with an FS-typical suspension
  (roll gradient 0.78 deg/g, ride 3.0 / 3.2 Hz, roll damping ratio 0.70): the timing of the
  lateral load transfer against the quasi-static split.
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
    pitch_inertia: 65.0         # I_ys [kg m^2]: the 338 kg sprung mass with a 0.44 m radius of gyration (0.9 of its yaw inertia, 110 less the axles' 37); read at free speed only
tyre:
  grip:
    type: linear_load_sensitivity
    mu_nom: 1.6              # mu at F_z,nom [-]
    k_mu: -0.2               # load sensitivity [-]
    fz_nom: 1000.0           # F_z,nom [N]
  law:
    type: magic_formula
    shape: 1.45              # C [-]
    alpha_peak: 0.13962634   # 8 deg [rad]
manoeuvre:
  type: uturn
  speed: 10.0                # V [m/s] (paper)
  heading_change: 3.14159265358979  # 180 deg [rad]
  exit: straight
  objective: time
transcription:
  scheme: radau
  degree: 4                  # collocation points per interval
  intervals: 40              # N
  grading: 0.6               # entry/exit intervals 1/4 of the mid-turn ones (0 = uniform)
