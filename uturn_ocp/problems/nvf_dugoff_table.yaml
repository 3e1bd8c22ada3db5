# The NVF car on the paper's Dugoff ("lambda") tyre, with a measured-style grip table
# (peak lateral force per tyre vs load, concave like the paper's Fig. 5).
name: nvf_dugoff_table
description: NVF car, Dugoff tyre law over a tabulated grip curve D(F_z).
vehicle:
  mass: 400.0
  yaw_inertia: 110.0
  wheelbase: 1.53
  weight_front: 0.42
  cg_height: 0.30
  track_front: 1.20
  track_rear: 1.20
  max_steer: 0.45
  max_steer_rate: 2.0
tyre:
  grip:
    type: table
    fz:     [0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0]   # F_z [N]
    fy_max: [0.0, 850.0, 1600.0, 2250.0, 2800.0, 3250.0, 3600.0]  # D [N]
  law:
    type: dugoff
    cornering_stiffness: 18.0  # c_alpha = C_alpha / F_z [1/rad]
    slip_limit: 0.20           # |alpha| bound [rad]
manoeuvre:
  speed: 10.0
