# Case study 1 (thesis sec. 6.1, fig. 6.3): the 3.5 m case-study vehicle turns 90 deg on the spot
# with its horizontal 100 mm TSL pair 0.5 m fore and aft of the CG, driven differentially (the
# allocator holds the sway force at zero); P only, I = D = 0, the same P = 1 (servo deg per
# heading deg) as cs1_yaw_1p0m.yaml. The thesis does not print its P; P = 1 is the smallest
# value whose servo signal is full scale (90 deg) at the initial 90 deg error, so
# the demand starts at the pair's rated moment 2 * 56 N * 0.5 m = 56 N m (fig. 6.3b; the delivered
# peak is 1.5-2 % lower, as the error shrinks while the 0.15 s thruster lag builds up).
# Gain conversion: the thesis's PID outputs servo degrees (90 deg = one thruster's full thrust
# T_max, sec. 3.4.2); one thruster pushes, the other pulls, so a servo signal s gives the moment
# N = 2 * (s / 90) * T_max * lever, and per radian of heading error
#   kp = P * (180/pi) * 2 * T_max * lever / 90 = 1 * 57.296 * 2 * 56 N * 0.5 m / 90 = 35.65 N m/rad.
# The same P is therefore a kp proportional to the lever: the 1.0 m pair has twice the 0.5 m
# pair's kp in N m/rad, which is why it turns faster and overshoots more (fig. 6.3a).
# Sensors: table 6.3 (heading 0.6 deg, 0.25 s delay, 0.01 s); no computational delay, as in
# cs1_sway_100mm.yaml (case study 2 studies delay). The heave pair stays at 0.5 m (unused).
name: cs1_yaw_0p5m
description: Case study 1, yaw 90 deg on the spot, 100 mm pair at 0.5 m, P = 1 (35.65 N m/rad)
seed: 1
duration_s: 60
vehicle:
  file: ../vehicles/case_study.yaml
  overrides:
    thrusters:
      sway_fore: {position_body_m: [0.5, 0.0, 0.0]}
      sway_aft: {position_body_m: [-0.5, 0.0, 0.0]}
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:                 # thesis table 6.3
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
  attitude: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
clock:
  control_period_s: 0.01   # table 6.3 rate
  physics_timestep_s: 0.005
processes:
  commander: autopilot
  references: scripted_references
autopilot:
  dofs:
    yaw: {kp: 35.65}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 0.0, 2.0], heading_deg: 90,
     enable: {surge: false, sway: false, heave: false, yaw: true}}
