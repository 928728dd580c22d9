# Case study 1 (thesis sec. 6.1, fig. 6.2): the 95 kg, 3.5 m vehicle moves 1 m in sway with
# 100 mm TSL tunnel thrusters (test Case 2), P control only.
# Gain law: the thesis's PID outputs servo degrees (90 deg = full command) and they go to the
# thrusters as they are (sec. 3.4.2), so the autopilot's output is the command itself
# (autopilot.output: command, no inversion of the thrust curve) and kp = P / 90 per metre:
# P = 30 for the 100 mm pair gives kp = 30/90 = 0.3333 /m; each thruster of the pair gets that
# command per metre of error, and its thrust is 56 N c|c| (case_study.yaml, propeller law).
name: cs1_sway_100mm
description: Case study 1, sway 1 m, 100 mm TSL thrusters, P = 30 servo deg/m (kp 30/90 /m, command output)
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
  output: command          # the PID's output is the servo command / 90, as the thesis's
  dofs:
    sway: {kp: 0.333333333333}   # P = 30 servo deg per m over 90 deg
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 1.0, 2.0], heading_deg: 0,
     enable: {surge: false, sway: true, heave: false, yaw: false}}
