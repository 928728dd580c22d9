# Identification log for surge, the tested Gavia (vehicles/gavia_tested.yaml): open-loop steps of
# several sizes both ways (the thesis's step tables 4.1-4.3 went one way only), then a seeded
# pseudo-random multi-level sequence of the same thrusters. Surge time constant (m + X_udot') / X_u
# = 63 / 9 = 7 s behind the stern propeller's second-order lag (table 5.2, omega_n = 0.2 rad/s: 90 %
# of a step in about 20 s), so each step holds 40 s. `auvsim identify` fits the run's log
# (docs/identify.md). The vehicle starts at rest and holds still for 2 s, so the fit starts from a
# known state.
name: identify_surge_gavia
description: surge identification, gavia, steps both ways and PRBS
seed: 1
duration_s: 402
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
    - {t_s: 0, commands: {stern: 0}}
    - {t_s: 2, commands: {stern: 0.3}}
    - {t_s: 42, commands: {stern: 0.6}}
    - {t_s: 82, commands: {stern: -0.5}}
    - {t_s: 122, commands: {stern: 0.45}}
    - {t_s: 162, commands: {stern: -0.7}}
    - {t_s: 202, commands: {stern: 0}}
  prbs:
    - {start_s: 242, end_s: 362, bit_period_s: 12, seed: 1,
       levels: [-0.7, -0.4, 0.3, 0.5, 0.7],
       gains: {stern: 1}}
