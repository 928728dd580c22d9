# Variant of poi_survey.yaml (see there for the mission, sensors and clock) flown by the Gavia AUV
# as tested in the thesis (vehicles/gavia_tested.yaml: 63 kg, 2.3 m, Seabotix BTD150 pairs at
# +-0.6 m, 22 N ahead / 13 N astern each, the same stern propeller).
# Gains (SI) placed as in the demo (omega = 0.6 rad/s, zeta = 0.9) on the Gavia's mass plus added
# mass (table 5.5 / 5.7: sway/heave 63 + 59.6 = 122.6 kg, yaw 28.5 + 13.3 = 41.8 kg m^2) and
# linear damping (12 kg/s, 12 kg m^2/s):
#   sway, heave: kp = 122.6 x 0.36 = 44 N/m, kd = 2 x 0.9 x 0.6 x 122.6 - 12 = 120 N s/m, ki 2.6;
#   yaw: kp = 41.8 x 0.36 = 15 N m/rad, kd = 2 x 0.9 x 0.6 x 41.8 - 12 = 33 N m s/rad, ki 0.5.
# The pair's yaw moment is at most 2 x 13 N x 0.6 m = 15.6 N m (astern-limited); a 0.2 rad/s turn
# needs 3.3 N m. Surge: the demo's loop (the stern propeller and its lag are the same; the lighter
# hull, 63 kg, tracks it as well in the 1-D model the gains were tuned on).
name: poi_survey_gavia
description: The poi_survey mission flown by the Gavia test vehicle (63 kg, 2.3 m, Seabotix pairs)
seed: 1
duration_s: 2400
vehicle:
  file: ../vehicles/gavia_tested.yaml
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
    surge:
      kp: 2.0
      kd: 30.0
      reference: {kind: second_order, omega_n_rad_s: 0.3, zeta: 1.0, max_rate: 0.8, max_acceleration: 0.05}
    sway:
      kp: 44.0
      ki: 2.6
      kd: 120.0
      reference: {kind: second_order, omega_n_rad_s: 0.5, zeta: 1.0, max_rate: 0.3, max_acceleration: 0.1}
    heave:
      kp: 44.0
      ki: 2.6
      kd: 120.0
      reference: {kind: second_order, omega_n_rad_s: 0.5, zeta: 1.0, max_rate: 0.3, max_acceleration: 0.1}
    yaw:
      kp: 15.0
      ki: 0.5
      kd: 33.0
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
  coverage_min: 0.95
  mapping_cross_track_rms_max_m: 0.15
