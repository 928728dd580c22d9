# Open-loop yaw (thesis sec. 4.3.1, table 4.3): the Gavia test vehicle's horizontal Seabotix pair
# driven differentially (fore +c, aft -c: a pure moment of 2 * 22 N * c * 0.6 m), thrust values
# 0.2 to 0.9, each held 30 s, no feedback.
name: open_loop_yaw
description: Gavia yaw, open loop, table 4.3 thrust values 0.2-0.9
seed: 1
duration_s: 150
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:                 # thesis table 6.3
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
    - {t_s: 0, commands: {sway_fore: 0.2, sway_aft: -0.2}}
    - {t_s: 30, commands: {sway_fore: 0.4, sway_aft: -0.4}}
    - {t_s: 60, commands: {sway_fore: 0.5, sway_aft: -0.5}}
    - {t_s: 90, commands: {sway_fore: 0.6, sway_aft: -0.6}}
    - {t_s: 120, commands: {sway_fore: 0.9, sway_aft: -0.9}}
