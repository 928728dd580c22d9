# Identification log for heave, the case-study vehicle (vehicles/case_study.yaml): open-loop steps
# of several sizes both ways (the thesis's step tables 4.1-4.3 went one way only), then a seeded
# pseudo-random multi-level sequence of the same thrusters. Heave as sway, 20 s holds. `auvsim
# identify` fits the run's log (docs/identify.md). The vehicle starts at rest and holds still for 2
# s, so the fit starts from a known state. Trimmed 10 N buoyant (vehicle.overrides), so the log
# holds a net buoyancy to identify.
name: identify_heave_case_study
description: heave identification, case study, steps both ways and PRBS
seed: 1
duration_s: 222
vehicle:
  file: ../vehicles/case_study.yaml
  overrides: {net_buoyancy_n: 10}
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
    - {t_s: 0, commands: {heave_fore: 0, heave_aft: 0}}
    - {t_s: 2, commands: {heave_fore: 0.3, heave_aft: 0.3}}
    - {t_s: 22, commands: {heave_fore: 0.8, heave_aft: 0.8}}
    - {t_s: 42, commands: {heave_fore: -0.5, heave_aft: -0.5}}
    - {t_s: 62, commands: {heave_fore: 0.5, heave_aft: 0.5}}
    - {t_s: 82, commands: {heave_fore: -0.8, heave_aft: -0.8}}
    - {t_s: 102, commands: {heave_fore: -0.25, heave_aft: -0.25}}
    - {t_s: 122, commands: {heave_fore: 0, heave_aft: 0}}
  prbs:
    - {start_s: 142, end_s: 202, bit_period_s: 4, seed: 1,
       levels: [-0.8, -0.5, -0.25, 0.25, 0.5, 0.8],
       gains: {heave_fore: 1, heave_aft: 1}}
