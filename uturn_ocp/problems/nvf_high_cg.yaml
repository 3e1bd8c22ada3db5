# The NVF car with its CG raised to 0.40 m (h/t = 0.33): more load transfer, wider turn.
name: nvf_high_cg
description: NVF car with a 0.40 m CG height; all else as nvf.yaml.
vehicle:
  mass: 400.0
  yaw_inertia: 110.0
  wheelbase: 1.53
  weight_front: 0.42
  cg_height: 0.40
  track_front: 1.20
  track_rear: 1.20
  max_steer: 0.45
  max_steer_rate: 2.0
tyre:
  grip: {type: linear_load_sensitivity, mu_nom: 1.6, k_mu: -0.2, fz_nom: 1000.0}
  law: {type: magic_formula, shape: 1.45, alpha_peak: 0.13962634}
manoeuvre:
  speed: 10.0
