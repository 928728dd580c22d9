# Case study 1 (thesis sec. 6.1, fig. 6.2): the 95 kg, 3.5 m vehicle moves 1 m in sway with
# 50 mm TSL tunnel thrusters (test Case 1, table 6.1), P control only; compare cs1_sway_100mm.yaml.
# Gain law: the thesis's PID outputs servo degrees (90 deg = full command) and they go to the
# thrusters as they are (sec. 3.4.2), so the autopilot's output is the command itself
# (autopilot.output: command, no inversion of the thrust curve) and kp = P / 90 per metre:
# P = 70 for the 50 mm pair gives kp = 70/90 = 0.7778 /m; each thruster of the pair gets that
# command per metre of error, and its thrust is 12 N c|c| (case_study.yaml, propeller law).
# Every tunnel thruster is switched to the 50 mm model (tables 6.1/6.2 differ only in the
# thruster size). Sensors as cs1_sway_100mm.yaml (table 6.3 resolution, delay and rate).
extends: cs1_sway_100mm.yaml
name: cs1_sway_50mm
description: Case study 1, sway 1 m, 50 mm TSL thrusters, P = 70 servo deg/m (kp 70/90 /m, command output)
vehicle:
  overrides:
    thrusters:
      sway_fore: {model: tsl_50mm}
      sway_aft: {model: tsl_50mm}
      heave_fore: {model: tsl_50mm}
      heave_aft: {model: tsl_50mm}
autopilot:
  dofs:
    sway: {kp: 0.777777777778}
