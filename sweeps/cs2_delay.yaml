# Case study 2 (Helgason 2012, sec. 6.2, fig. 6.4): case study 1's 1 m sway step with the 100 mm
# pair and the same P (kp 37.33 N/m, see scenarios/cs2_delay_0p25.yaml), the feedback delay alone
# changed: 0.25, 0.5, 0.75 and 1.0 s.
# The thesis's delay is the sensor's and the autopilot's handling of the data together. The
# scenarios cs2_delay_*.yaml keep the position sensor at 0.25 s and add a computational delay;
# this sweep puts the whole delay in the position sensor, which hands the autopilot the same old
# positions: at 1.0 s (0.25 + 0.75 there, 1.0 here) both give the same metrics (energy 764.43 J,
# sway overshoot 0.6111 in a 20 s run at a 0.05 s control period).
# Thesis direction: the longer the delay, the larger and longer the swing about the target
# ("easier to tune a system with low time delay").
description: Case study 2, sway 1 m with the 100 mm pair, P = 30, total feedback delay 0.25 ... 1.0 s
base: ../scenarios/cs2_delay_0p25.yaml
grid:
  sensors.position.delay_s: [0.25, 0.5, 0.75, 1.0]
timeout_s: 600
