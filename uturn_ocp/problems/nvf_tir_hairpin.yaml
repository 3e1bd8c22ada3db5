# problems/nvf_hairpin.yaml on the bundled Magic Formula 6.1 tyre (tyres/fs_10in.tir): the
# file's grip curve and lateral law, with the friction ellipse for combined slip (as
# nvf_hairpin.yaml) so that --verify can re-integrate; `combined: null` takes the file's
# combined slip (slip ratios as algebraics), which solves but cannot be re-integrated at a
# tyre's longitudinal limit (docs/hairpin.md section 7).
# The NVF car of the paper at free speed through a hairpin: 12 m outside diameter, 3.5 m
# wide, 20 m straights, 15 m/s at the entry line; minimum time to the exit line.
# From the paper: mass, 42/58 weight split; aero off, as in the paper. The chassis and tyre
# values are those of nvf.yaml (assumptions there); every value added for free speed is an
# assumption, stated on its line. SI units throughout: m, kg, s, N, W, rad.
name: nvf_tir_hairpin
description: >
  NVF Formula Student car (paper's 400 kg, 42/58, aero off) at free speed through the default
  hairpin; rear-wheel drive with an open differential, 80 kW. Powertrain, brakes, rolling
  resistance are assumptions typical of an FS car; the tyre is problems/tyres/fs_10in.tir.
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
  tir: tyres/fs_10in.tir     # relative to this file's folder: grip, law and combined slip
  pressure: null             # [Pa]; null = the file's INFLPRES (83 kPa)
  grip:
    type: mf61
    longitudinal_ratio: null # mu_x / mu_y [-]; null = the file's at FNOMIN (1.0)
  combined:
    type: ellipse            # null: the file's combined slip (type mf61)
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
