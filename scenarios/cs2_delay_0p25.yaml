# Case study 2 (thesis sec. 6.2, fig. 6.4): case study 1's 1 m sway step with the 100 mm TSL pair
# and P = 30 (kp = 30 deg/m * 2 * 56 N / 90 deg = 37.33 N/m, see cs1_sway_100mm.yaml), with a
# total feedback delay of 0.25 s: the position sensor's transport delay 0.25 s (table 6.3) plus
# a computational delay of the autopilot's horizontal navigation of 0.0 s. The cs2_delay_*
# files differ only in that computational delay (total 0.25, 0.5, 0.75, 1.0 s).
name: cs2_delay_0p25
description: Case study 2, sway 1 m, 100 mm, P = 30, feedback delay 0.25 s (0.25 sensor + 0.0 computation)
seed: 1
duration_s: 60
vehicle:
  file: ../vehicles/case_study.yaml
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:                 # thesis table 6.3
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
clock:
  control_period_s: 0.01   # table 6.3 rate
  physics_timestep_s: 0.005
processes:
  commander: autopilot
  references: scripted_references
autopilot:
  computational_delay: {horizontal_s: 0.0}
  dofs:
    sway: {kp: 37.33}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 1.0, 2.0], heading_deg: 0,
     enable: {surge: false, sway: true, heave: false, yaw: false}}
