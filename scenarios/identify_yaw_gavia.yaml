# Identification log for yaw, the tested Gavia (vehicles/gavia_tested.yaml): open-loop steps of
# several sizes both ways (the thesis's step tables 4.1-4.3 went one way only), then a seeded
# pseudo-random multi-level sequence of the same thrusters. Yaw time constant (I_z + N_rdot') / N_r
# = 41.8 / 12 = 3.5 s at rest (table 5.7), shorter when turning, so 15 s holds. `auvsim identify`
# fits the run's log (docs/identify.md). The vehicle starts at rest and holds still for 2 s, so the
# fit starts from a known state.
name: identify_yaw_gavia
description: yaw identification, gavia, steps both ways and PRBS
seed: 1
duration_s: 182
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  seabed_depth_m: 200.0   # free water: the hull never reaches the seabed nor the surface
initial_state:
  position_ned_m: [0.0, 0.0, 100.0]
sensors:                 # thesis table 6.3, plus a DVL and a gyro with white noise
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
  velocity: {sample_period_s: 0.01, noise_std_m_s: 0.01}          # ASSUMPTION: a DVL's 1 cm/s
  angular_velocity: {sample_period_s: 0.01, noise_std_deg_s: 0.2}  # ASSUMPTION: a MEMS gyro's 0.2 deg/s
clock:
  control_period_s: 0.1
  physics_timestep_s: 0.005
processes:
  commander: open_loop
open_loop:
  schedule:
    - {t_s: 0, commands: {sway_fore: 0, sway_aft: 0}}
    - {t_s: 2, commands: {sway_fore: 0.3, sway_aft: -0.3}}
    - {t_s: 17, commands: {sway_fore: 0.9, sway_aft: -0.9}}
    - {t_s: 32, commands: {sway_fore: -0.5, sway_aft: 0.5}}
    - {t_s: 47, commands: {sway_fore: 0.5, sway_aft: -0.5}}
    - {t_s: 62, commands: {sway_fore: -0.9, sway_aft: 0.9}}
    - {t_s: 77, commands: {sway_fore: -0.3, sway_aft: 0.3}}
    - {t_s: 92, commands: {sway_fore: 0, sway_aft: 0}}
  prbs:
    - {start_s: 107, end_s: 167, bit_period_s: 3, seed: 1,
       levels: [-0.9, -0.5, -0.25, 0.25, 0.5, 0.9],
       gains: {sway_fore: 1, sway_aft: -1}}
