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
extends: poi_survey.yaml
name: poi_survey_gavia
description: The poi_survey mission flown by the Gavia test vehicle (63 kg, 2.3 m, Seabotix pairs)
vehicle: {file: ../vehicles/gavia_tested.yaml}
autopilot:
  dofs:
    sway: {kp: 44.0, ki: 2.6, kd: 120.0}
    heave: {kp: 44.0, ki: 2.6, kd: 120.0}
    yaw: {kp: 15.0, ki: 0.5, kd: 33.0}
