# Closed-loop sway of the Gavia test vehicle (thesis sec. 4.3.2, table 4.4 experiment 4:
# P = 40, I = 0, D = 20, reference 0.8 m), Seabotix pair at x = +/-0.6 m.
# Gain conversion: the thesis's PID outputs servo degrees per metre of error (90 deg = one
# thruster's full thrust, sec. 3.4.2) and both sway thrusters get the same signal, so
#   kp = P * 2 * T_max / 90 = 40 * 2 * 22 N / 90 = 19.56 N/m
#   kd = D * 2 * T_max / 90 = 20 * 2 * 22 N / 90 = 9.78 N s/m
# with T_max = 22 N, the assumed forward slope of the Seabotix BTD150 (vehicles/gavia_tested.yaml).
# The thesis applies the reduced backward slope (13 N) to a backward servo signal; our allocator
# delivers the demanded force in either direction (up to 13 N per thruster backward), so
# backward thrust is up to 22/13 times the thesis's for the same error.
# Sensors: the validated sway link delay 0.4 s (table 5.5), 0.1 m resolution and 0.01 s rate
# (table 6.3); the DVL velocity that feeds the D term carries the same delay, as the thesis
# differentiates the delayed position.
name: closed_loop_sway
description: Gavia sway 0.8 m, table 4.4 exp. 4 (P 40, D 20 -> kp 19.56 N/m, kd 9.78 N s/m)
seed: 1
duration_s: 90
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:
  position: {sample_period_s: 0.01, delay_s: 0.4, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.4, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.4, resolution_deg: 0.6}
  velocity: {sample_period_s: 0.01, delay_s: 0.4}
clock:
  control_period_s: 0.01   # table 6.3 rate
  physics_timestep_s: 0.005
processes:
  commander: autopilot
  references: scripted_references
autopilot:
  dofs:
    sway: {kp: 19.56, kd: 9.78}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 0.8, 2.0], heading_deg: 0,
     enable: {surge: false, sway: true, heave: false, yaw: false}}
