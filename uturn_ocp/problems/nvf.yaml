# The Nanyang Venture Formula car of the paper (aero off), at its 10 m/s U-turn.
# From the paper: mass, 42/58 weight split, speed. Everything else is a stated assumption.
# SI units throughout: m, kg, s, N, rad.
name: nvf
description: >
  NVF Formula Student car (paper's 400 kg, 42/58, 10 m/s); CG height, tracks, yaw inertia,
  steering limits and tyre coefficients are assumptions typical of an FS car.
vehicle:
  mass: 400.0                # m [kg] (paper)
  yaw_inertia: 110.0         # I_z [kg m^2] (assumed)
  wheelbase: 1.53            # L [m] (assumed)
  weight_front: 0.42         # w_f [-] (paper)
  cg_height: 0.30            # h [m] (assumed)
  track_front: 1.20          # t_f [m] (assumed)
  track_rear: 1.20           # t_r [m] (assumed)
  load_transfer_front: null  # lambda_f [-]; null = w_f, the paper's split
  max_steer: 0.45            # delta_max [rad] road-wheel (assumed)
  max_steer_rate: 2.0        # delta_rate_max [rad/s] road-wheel (assumed)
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
