# Variant of poi_survey.yaml (see there for the mission, sensors and clock) with the 50 mm TSL
# tunnel thrusters of case study 1's test Case 1 (12 N each instead of 56 N): at most 24 N of sway
# or heave and 2 x 12 N x 0.5 m = 12 N m of yaw, shared by sway and yaw on the horizontal pair.
# Gains (SI) placed lower, at omega = 0.4 rad/s, zeta = 0.9, so small errors stay unsaturated:
#   sway, heave: kp = 188 kg x 0.4^2 = 30 N/m, kd = 2 x 0.9 x 0.4 x 188 - 18.3 = 117 N s/m, ki 1.5;
#   yaw: kp = 153 kg m^2 x 0.4^2 = 24.5 N m/rad, kd = 2 x 0.9 x 0.4 x 153 - 27.8 = 82 N m s/rad, ki 1.
# Reference models slowed to what the thrusters can deliver: sway/heave 0.15 m/s (drag 7 N),
# 0.03 m/s^2 (5.6 N); yaw 0.1 rad/s (4.7 N m of damping), 0.02 rad/s^2 (3 N m): a 180 deg turn
# takes ~35 s. Surge (the stern propeller) is unchanged.
name: poi_survey_50mm
description: Case study 1 mission as poi_survey with the 50 mm TSL thrusters (12 N each)
seed: 1
duration_s: 2400
vehicle:
  file: ../vehicles/case_study.yaml
  overrides:
    thrusters:
      sway_fore: {model: tsl_50mm}
      sway_aft: {model: tsl_50mm}
      heave_fore: {model: tsl_50mm}
      heave_aft: {model: tsl_50mm}
environment:
  seabed_depth_m: 8.0
initial_state:
  position_ned_m: [0.0, 0.0, 1.0]
sensors:                 # thesis table 6.3
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
  attitude: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
  velocity: {sample_period_s: 0.01, delay_s: 0.25}
  angular_velocity: {sample_period_s: 0.01, delay_s: 0.25}
clock:
  control_period_s: 0.05
  physics_timestep_s: 0.005
processes:
  commander: autopilot
  references: planner
autopilot:
  dofs:
    surge:                 # the stern propeller is unchanged: the demo's surge loop
      kp: 2.0
      kd: 30.0
      reference: {kind: second_order, omega_n_rad_s: 0.3, zeta: 1.0, max_rate: 0.8, max_acceleration: 0.05}
    sway:
      kp: 30.0
      ki: 1.5
      kd: 117.0
      reference: {kind: second_order, omega_n_rad_s: 0.4, zeta: 1.0, max_rate: 0.15, max_acceleration: 0.03}
    heave:
      kp: 30.0
      ki: 1.5
      kd: 117.0
      reference: {kind: second_order, omega_n_rad_s: 0.4, zeta: 1.0, max_rate: 0.15, max_acceleration: 0.03}
    yaw:
      kp: 24.5
      ki: 1.0
      kd: 82.0
      reference: {kind: second_order, omega_n_rad_s: 0.4, zeta: 1.0, max_rate: 0.1, max_acceleration: 0.02}
mission:
  origin: {latitude_deg: 64.1466, longitude_deg: -21.9426}   # display only: NED (0, 0)
  transit: {depth_m: 3.0, speed_m_s: 0.5}
  survey:
    area: {center_ne_m: [25.0, 0.0], length_m: 40.0, width_m: 20.0, heading_deg: 0.0}
    swath_width_m: 8.0
    overlap: 0.1
    speed_m_s: 0.5
  detection: {probability: 1.0}   # seeded with the scenario's seed
  hidden_targets:
    - {id: 0, position_ne_m: [15.0, -4.0]}
    - {id: 1, position_ne_m: [28.0, 5.0]}
    - {id: 2, position_ne_m: [38.0, -3.0]}
  rectangle: {length_m: 20.0, width_m: 4.0, heading_deg: 0.0}
  # footprint at 2.5 m altitude: 2.33 m along x 3.19 m across the vehicle -> two lanes 0.81 m apart
  camera: {fov_along_deg: 50.0, fov_across_deg: 65.0, altitude_m: 2.5, overlap: 0.2, cell_size_m: 0.1}
  lanes: {policy: turn_on_spot, speed_m_s: 0.3}
  tolerances: {position_m: 0.5, depth_m: 0.3, heading_deg: 3.0, settle_time_s: 1.0}
  leg_timeout: {fixed_s: 90.0, scale: 2.0}
  end_action: surface
  surface_depth_m: 0.5   # CG 0.5 m down: the hull's top (0.1 m above the CG) just under the surface
success:
  coverage_min: 0.95
  mapping_cross_track_rms_max_m: 0.15
