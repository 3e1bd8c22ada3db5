# The NVF car of problems/nvf.yaml on the bundled Magic Formula 6.1 tyre (tyres/fs_10in.tir):
# the same car, speed and U-turn; the tyre is the file's (grip curve D_y(F_z), lateral law,
# combined slip), which at zero camber is the NVF tyre's (mu 1.6 at 1000 N, k_mu -0.2,
# C 1.45) with a cornering stiffness of its own (docs/tyres.md). SI units: m, kg, s, N, rad.
name: nvf_tir
description: >
  NVF Formula Student car (paper's 400 kg, 42/58, 10 m/s) on the bundled 10-inch FS tyre's
  Magic Formula 6.1 (problems/tyres/fs_10in.tir).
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
  tir: tyres/fs_10in.tir     # relative to this file's folder
  pressure: null             # [Pa]; null = the file's INFLPRES (83 kPa)
  scaling: {}                # LMUY: 1.05 would be 5 % more lateral grip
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
