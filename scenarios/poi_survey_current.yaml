# Variant of poi_survey.yaml (see there for the sensors, clock and gains): a uniform 0.1 m/s current
# towards east, across the north-south mapping lanes. Sway (PID, integral time 17 s) holds the
# lanes, transfers and turns on the spot against it. Surge (PD, no integral: see poi_survey.yaml)
# sits drag / kp ~ 0.5 m off a point it holds against the current; the legs flown along the
# current end on their pass through the 0.5 m arrival circle, and the holds that follow them face
# north or south. Pass criterion: coverage >= 90 % (issue); 99 % is reached.
name: poi_survey_current
description: Case study 1 mission as poi_survey, with a 0.1 m/s current across the lanes (east)
seed: 1
duration_s: 2400
vehicle:
  file: ../vehicles/case_study.yaml
environment:
  seabed_depth_m: 8.0
  current_ned_m_s: [0.0, 0.1, 0.0]   # 0.1 m/s east: across the north-south lanes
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
    surge:
      kp: 2.0
      kd: 30.0
      reference: {kind: second_order, omega_n_rad_s: 0.3, zeta: 1.0, max_rate: 0.8, max_acceleration: 0.05}
    sway:
      kp: 68.0
      ki: 4.0
      kd: 185.0
      reference: {kind: second_order, omega_n_rad_s: 0.5, zeta: 1.0, max_rate: 0.3, max_acceleration: 0.1}
    heave:
      kp: 68.0
      ki: 4.0
      kd: 185.0
      reference: {kind: second_order, omega_n_rad_s: 0.5, zeta: 1.0, max_rate: 0.3, max_acceleration: 0.1}
    yaw:
      kp: 55.0
      ki: 2.0
      kd: 137.0
      reference: {kind: second_order, omega_n_rad_s: 0.6, zeta: 1.0, max_rate: 0.2, max_acceleration: 0.05}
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
  coverage_min: 0.90
  mapping_cross_track_rms_max_m: 0.15
