# Variant of poi_survey.yaml (see there for the mission, sensors and clock) with the 50 mm TSL
# tunnel thrusters of case study 1's test Case 1 (12 N each instead of 56 N): at most 24 N of sway
# or heave and 2 x 12 N x 0.5 m = 12 N m of yaw, shared by sway and yaw on the horizontal pair.
# Gains (SI) placed lower, at omega = 0.4 rad/s, zeta = 0.9, so small errors stay unsaturated:
#   sway, heave: kp = 188 kg x 0.4^2 = 30 N/m, kd = 2 x 0.9 x 0.4 x 188 - 18.3 = 117 N s/m, ki 1.5;
#   yaw: kp = 153 kg m^2 x 0.4^2 = 24.5 N m/rad, kd = 2 x 0.9 x 0.4 x 153 - 27.8 = 82 N m s/rad, ki 1.
# Reference models slowed to what the thrusters can deliver: sway/heave 0.15 m/s (drag 7 N),
# 0.03 m/s^2 (5.6 N); yaw 0.1 rad/s (4.7 N m of damping), 0.02 rad/s^2 (3 N m): a 180 deg turn
# takes ~35 s. Surge (the stern propeller) is unchanged.
extends: poi_survey.yaml
name: poi_survey_50mm
description: Case study 1 mission as poi_survey with the 50 mm TSL thrusters (12 N each)
vehicle:
  overrides:
    thrusters:
      sway_fore: {model: tsl_50mm}
      sway_aft: {model: tsl_50mm}
      heave_fore: {model: tsl_50mm}
      heave_aft: {model: tsl_50mm}
autopilot:
  dofs:
    sway:
      kp: 30.0
      ki: 1.5
      kd: 117.0
      reference: {omega_n_rad_s: 0.4, max_rate: 0.15, max_acceleration: 0.03}
    heave:
      kp: 30.0
      ki: 1.5
      kd: 117.0
      reference: {omega_n_rad_s: 0.4, max_rate: 0.15, max_acceleration: 0.03}
    yaw:
      kp: 24.5
      ki: 1.0
      kd: 82.0
      reference: {omega_n_rad_s: 0.4, max_rate: 0.1, max_acceleration: 0.02}
