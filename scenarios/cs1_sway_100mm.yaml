# Case study 1 (thesis sec. 6.1, fig. 6.2): the 95 kg, 3.5 m vehicle moves 1 m in sway with
# 100 mm TSL tunnel thrusters (test Case 2), P control only.
# Gain conversion: the thesis's PID outputs servo degrees (90 deg = full thrust of one thruster,
# sec. 3.4.2) per metre of error, P = 30 for the 100 mm pair. With two 56 N thrusters sharing
# sway: kp = 30 deg/m * 2 * 56 N / 90 deg = 37.33 N/m.
name: cs1_sway_100mm
description: Case study 1, sway 1 m, 100 mm TSL thrusters, P = 30 (37.3 N/m)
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
  references: scripted
autopilot:
  dofs:
    sway: {kp: 37.33}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 1.0, 2.0], heading_deg: 0,
     enable: {surge: false, sway: true, heave: false, yaw: false}}
