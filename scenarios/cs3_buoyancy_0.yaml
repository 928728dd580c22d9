# Case study 3 (thesis sec. 6.3, fig. 6.5): the case-study vehicle dives from the surface to
# 1 m with the 100 mm TSL vertical pair (0.5 m fore and aft of the CG; heave with zero pitch
# moment), P control only; net buoyancy B - W = 0 N. The cs3_buoyancy_* files differ only in
# vehicle.overrides.net_buoyancy_n (0, 10, 20, 30 N).
# Gain: kp = 37.33 N/m, i.e. P = 30 converted as in case study 1 (servo degrees per metre, 90 deg
# = one thruster's full thrust: kp = 30 * 2 * 56 N / 90), whose settings sec. 6.3 says it reuses.
# The text of sec. 6.3 says P = 150, which the same rule makes 186.67 N/m; in this model that
# gain with the 0.25 s sensor delay limit-cycles +/-0.35 m about 1 m even when neutral, and its
# steady shortfall at 30 N would be 30/186.67 = 0.16 m, while sec. 6.3 reports a good dive when
# neutral and only 0.2 m depth (0.8 m shortfall) at 30 N. A P controller's shortfall is
# (B - W) / kp, and 30 N / 0.8 m = 37.5 N/m: the figure fits kp = 37.33 N/m, so it is used here.
# Start: CG 0.1 m deep (the hull's top at the surface). Sensors: table 6.3.
name: cs3_buoyancy_0
description: Case study 3, dive to 1 m, 100 mm vertical pair, kp 37.33 N/m (P = 30), net buoyancy 0 N
seed: 1
duration_s: 60
vehicle:
  file: ../vehicles/case_study.yaml
  overrides:
    net_buoyancy_n: 0.0
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 0.1]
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
    heave: {kp: 37.33}
references:
  - {t_s: 0, mode: hold_pose, pose_ned_m: [0.0, 0.0, 1.0], heading_deg: 0,
     enable: {surge: false, sway: false, heave: true, yaw: false}}
