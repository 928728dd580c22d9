# Closed-loop yaw of the Gavia test vehicle (thesis sec. 4.3.2, table 4.5 experiment 3:
# P = 2, I = 0, D = 0.4, reference 40 deg), Seabotix sway pair at x = +/-0.6 m driven
# differentially (the allocator holds the sway force at zero).
# Gain conversion: the thesis's PID outputs servo degrees per degree of heading error (90 deg =
# one thruster's full thrust T_max, sec. 3.4.2), one thruster pushing, the other pulling, so a
# servo signal s [deg] gives the moment N = 2 * (s / 90) * T_max * lever; per radian of error:
#   kp = P * (180/pi) * 2 * T_max * lever / 90 = 2 * 57.296 * 2 * 22 N * 0.6 m / 90 = 33.61 N m/rad
#   kd = D * (180/pi) * 2 * T_max * lever / 90 = 0.4 * 57.296 * 0.2933 N m      = 6.72 N m s/rad
# with T_max = 22 N, the assumed forward slope of the Seabotix BTD150 (vehicles/gavia_tested.yaml).
# The pulling thruster gives at most 13 N (assumed backward slope) and the sway force must stay
# zero, so the pair saturates at 2 * 13 N * 0.6 m = 15.6 N m, reached while |error| > 26.6 deg.
# Sensors: the validated yaw link delay 0.35 s (table 5.7), 0.6 deg resolution and 0.01 s rate
# (table 6.3); the gyro rate that feeds the D term carries the same delay.
name: closed_loop_yaw
description: Gavia yaw 40 deg, table 4.5 exp. 3 (P 2, D 0.4 -> kp 33.61 N m/rad, kd 6.72 N m s/rad)
seed: 1
duration_s: 60
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:
  position: {sample_period_s: 0.01, delay_s: 0.35, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.35, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.35, resolution_deg: 0.6}
  attitude: {sample_period_s: 0.01, delay_s: 0.35, resolution_deg: 0.6}
  angular_velocity: {sample_period_s: 0.01, delay_s: 0.35}
clock:
  control_period_s: 0.01   # table 6.3 rate
  physics_timestep_s: 0.005
processes:
  commander: autopilot
  references: scripted_references
autopilot:
  dofs:
    yaw: {kp: 33.61, kd: 6.72}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 0.0, 2.0], heading_deg: 40,
     enable: {surge: false, sway: false, heave: false, yaw: true}}
