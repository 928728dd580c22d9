# Open-loop heave with net buoyancy (thesis sec. 2.3.3, 5.4): the Gavia test vehicle trimmed 5 N
# positive rises freely for 30 s, then the vertical Seabotix pair pushes down with table 4.2
# values 0.25 to 0.8 (net downward force 2 * 22 N * c - 5 N), each held 40 s.
name: open_loop_heave_buoyant
description: Gavia heave, open loop, 5 N positive buoyancy, table 4.2 thrust values
seed: 1
duration_s: 270
vehicle:
  file: ../vehicles/gavia_tested.yaml
  overrides:
    net_buoyancy_n: 5.0
environment:
  # Deep enough for the whole table in free water: the hull rises to 4.2 m in the first 30 s, then
  # sinks at the terminal heave speed of each step (about 0.24, 0.38, 0.46, 0.58 and 0.64 m/s, 40 s
  # each, the last one 80 s) and is at 118.7 m at the final tick; at 60 m it landed at 176.3 s.
  seabed_depth_m: 150.0
initial_state:
  position_ned_m: [0.0, 0.0, 10.0]
sensors:
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
clock:
  control_period_s: 0.1    # commands change only at whole seconds; physics and sensors run faster
  physics_timestep_s: 0.005
processes:
  commander: open_loop
open_loop:
  schedule:
    - {t_s: 0, commands: {heave_fore: 0.0, heave_aft: 0.0}}
    - {t_s: 30, commands: {heave_fore: 0.25, heave_aft: 0.25}}
    - {t_s: 70, commands: {heave_fore: 0.4, heave_aft: 0.4}}
    - {t_s: 110, commands: {heave_fore: 0.5, heave_aft: 0.5}}
    - {t_s: 150, commands: {heave_fore: 0.7, heave_aft: 0.7}}
    - {t_s: 190, commands: {heave_fore: 0.8, heave_aft: 0.8}}
