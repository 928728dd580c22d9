# Open-loop sway (thesis sec. 4.3.1, table 4.2): the Gavia test vehicle's horizontal Seabotix pair
# driven together, thrust values 0.25 to 0.8, each held for 60 s (about five time constants of
# (m + Y_vdot') / Y_v = 122.6 / 12 = 10 s), no feedback.
name: open_loop_sway
description: Gavia sway, open loop, table 4.2 thrust values 0.25-0.8
seed: 1
duration_s: 360
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  water_density_kg_m3: 1000.0
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:                 # thesis table 6.3
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
clock:
  mode: lockstep
  control_period_s: 0.1    # commands change only at whole seconds; physics and sensors run faster
  physics_timestep_s: 0.005
processes:
  commander: open_loop
open_loop:
  schedule:
    - {t_s: 0, commands: {sway_fore: 0.25, sway_aft: 0.25}}
    - {t_s: 60, commands: {sway_fore: 0.3, sway_aft: 0.3}}
    - {t_s: 120, commands: {sway_fore: 0.4, sway_aft: 0.4}}
    - {t_s: 180, commands: {sway_fore: 0.5, sway_aft: 0.5}}
    - {t_s: 240, commands: {sway_fore: 0.7, sway_aft: 0.7}}
    - {t_s: 300, commands: {sway_fore: 0.8, sway_aft: 0.8}}
