# A small example: case study 1's sway step (scenarios/cs1_sway_100mm.yaml) cut to 10 s, at three
# P gains, with 5 cm of Gaussian noise on the position reading so that the two replicates of each
# gain (each its own scenario seed) differ; the runs keep metrics.json and a 10 Hz log. The
# criterion is an example: a run passes when its sway error's RMS over the 10 s is under 0.7 m
# (a 1 m step that the vehicle has not finished in 10 s keeps the RMS well above zero).
description: sway P gain of case study 1 with position noise, two replicates each
base: ../scenarios/cs1_sway_100mm.yaml
grid:
  duration_s: [10]
  sensors.position.noise_std_m: [0.05]
  autopilot.dofs.sway.kp: {start: 0.2, stop: 0.4, num: 3}
replicates: {count: 2, seed: 16}
keep: metrics
criteria:
  - {metric: tracking.sway.rms, max: 0.7}
timeout_s: 300
