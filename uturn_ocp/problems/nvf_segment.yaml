# The NVF car of the paper at free speed along an FS-like open segment read from a file:
# nvf_segment.csv (x_m, y_m, w_tr_right_m, w_tr_left_m; made by scripts/make_segment.py):
# a 10 m straight, a left 90 deg of 6 m radius, 6 m, a right 135 deg of 8 m, 8 m, a left
# 45 deg of 10 m, 10 m; 4 m wide. 15 m/s at the entry line; minimum time to the exit line.
# The car is nvf_hairpin.yaml's. SI units throughout: m, kg, s, N, W, rad.
name: nvf_segment
description: >
  NVF Formula Student car (as nvf_hairpin.yaml) at free speed along an FS-like segment of three
  corners read from a centre-line file.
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
  margin: 0.1                # tyre centre to road edge beyond half the track [m] (half a tyre width)
manoeuvre:
  type: road_file
  file: nvf_segment.csv      # relative to this file's folder
  entry_speed: 15.0          # V at the entry line [m/s]
  entry: fixed
  smoothing: 0.0             # a designed line of straights and arcs: the points as given
transcription:
  scheme: radau
  degree: 4                  # collocation points per interval
  intervals: 40              # N (nodes where the curvature jumps, the corners twice as dense)
                             # three corners in 70 m: the first solve's re-integration drifts
                             # 2-13 cm, so the default mesh placement splits on the collocation
                             # defect (to 1e-3) as well as on the path limits
