# Default demo: thesis case study 1 (sec. 6.1) as a whole mission. The 95 kg, 3.5 m case-study
# vehicle with 100 mm TSL tunnel thrusters dives, surveys a 40 m x 20 m area with a swath sensor
# (8 m swath, three lanes), finds the three hidden points of interest (detection probability 1),
# plans the shortest visit order, maps a 20 m x 4 m rectangle around each with a downward camera
# ("surge 20 m, rotate 180 deg, sway over": lane policy turn_on_spot) and surfaces.
#
# Sensors: thesis table 6.3 (0.1 m position and depth resolution, 0.6 deg heading, 250 ms delay,
# 0.01 s rate); the DVL velocity and gyro rates that feed the D terms carry the same 250 ms delay
# (no quantization). Full quantization is kept: the mapping reaches >= 95 % with it.
# Clock: control period 0.05 s (20 Hz) instead of the table's 0.01 s: the closed loops are slow
# (crossovers <= 0.6 rad/s) and 20 Hz loses nothing measurable (measured at both rates: true
# coverage 0.998 / 1.000 / 0.998, cross-track RMS on the lanes 0.053 m, mission 1090 s vs 1089 s),
# while the run is several times faster: ~1090 s simulated in ~14 s wall (78x real time) on 2 cores
# (docs/missions.md).
#
# Autopilot gains, SI units (N/m, N/(m s), N s/m; yaw N m/rad, N m/(rad s), N m s/rad), from the
# vehicle's mass plus added mass (coefficients.json: sway/heave 95 + 93.4 = 188 kg, yaw 97.5 + 55.5
# = 153 kg m^2, surge 95.8 kg) and linear damping (18.3 kg/s sway/heave, 27.8 kg m^2/s yaw, 9 surge):
# - sway, heave: PD placed at omega = 0.6 rad/s, zeta = 0.9: kp = M omega^2 = 68 N/m,
#   kd = 2 zeta omega M - d = 185 N s/m; the 0.25 s delay then costs ~9 deg of phase margin.
#   ki = 4 N/(m s) (integral time kp/ki = 17 s) removes steady offsets (current, buoyancy).
# - yaw: the same placement with I = 153 kg m^2: kp = 55 N m/rad, kd = 137 N m s/rad, ki = 2.
#   The pair's moment is 2 x 56 N x 0.5 m = 56 N m; the heading reference is limited to 0.2 rad/s
#   and 0.05 rad/s^2 so a 180 deg turn on the spot (~20 s) never saturates it.
# - surge: the stern propeller's thrust lags its command by a critically damped second-order
#   filter with omega_n = 0.2 rad/s (table 5.2: ~10 s of lag), on top of the vehicle's own pole at
#   d/M ~ 0.13 rad/s, so surge can only cross over at ~0.15 rad/s: kp = 2 N/m, kd = 30 N s/m
#   (linear phase margin ~15 deg; the quadratic drag adds damping: no limit cycle, measured).
#   Stronger (kp 4, kd 40) limit-cycles +-2 m around leg ends (measured); kp 1, kd 15 is better
#   damped but leaves drag / kp ~ 1 m of offset against a 0.1 m/s current. No integral: on a lane
#   the vehicle trails its target by drag / kp, an integrator charges to the drag and, carried
#   into the next leg (after a 90 deg turn it pushes along the new heading), holds the vehicle
#   ~1 m past the leg's end for minutes (ki 0.03: survey transfers timed out, measured). Legs end
#   on the pass through the arrival circle; the holds after them (turns on the spot) are north-
#   south, where the current is on sway. The D term feeds the reference rate forward; the
#   reference model (omega_n = 0.3 rad/s, 0.05 m/s^2) smooths the target for the lagging propeller.
# - arrival tolerance 0.5 m (5 position quanta; with 0.3 m legs timed out 0.31 m from their end);
#   turns and transfers then start up to 0.5 m off, which the lanes' footprint overlap absorbs.
name: poi_survey
description: Case study 1 mission, survey 40 x 20 m, 3 hidden POIs, 20 x 4 m rectangles, 100 mm thrusters
seed: 1
duration_s: 2400
vehicle:
  file: ../vehicles/case_study.yaml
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
  references: mission_planner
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
  coverage_min: 0.95
  mapping_cross_track_rms_max_m: 0.15
