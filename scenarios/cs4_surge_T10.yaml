# Case study 4 (thesis sec. 6.4, fig. 6.6): the case-study vehicle moves 2 m in surge with the
# Gavia stern propeller (quadratic law, 60 N ahead / 30 N astern, table 5.2's second-order thrust
# lag, omega_n = 0.2 rad/s), the setpoint passed through the first-order reference model
# 1/(10 s + 1) (eq. 6.1). The cs4_surge_T* files differ only in T (10, 20, 30 s).
# Gains: the thesis gives no surge PID (its surge input is RPM, sec. 3.5; there was no closed-loop
# surge test, sec. 4.1). ASSUMPTION: kp = 2 N/m, kd = 15 N s/m, chosen so that a plain step
# overshoots by about 40 % ("huge overshoot", sec. 6.4). The D term acts on the DVL surge
# speed and feeds the reference rate forward (autopilot/core/pid.py): with T = kd / kp = 7.5 s a
# first-order reference would give exactly the step's response, so the three T are all slower.
# Sensors: table 6.3 (0.1 m, 0.25 s delay, 0.01 s); no computational delay, as in case study 1.
name: cs4_surge_T10
description: Case study 4, surge 2 m, first-order reference T = 10 s, stern propeller, kp 2 N/m kd 15 N s/m
seed: 1
duration_s: 120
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
  dofs:
    surge:
      kp: 2.0
      kd: 15.0
      reference: {kind: first_order, time_constant_s: 10}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [2.0, 0.0, 2.0], heading_deg: 0,
     enable: {surge: true, sway: false, heave: false, yaw: false}}
