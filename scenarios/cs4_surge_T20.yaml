# Case study 4 (thesis sec. 6.4, fig. 6.6): the case-study vehicle moves 2 m in surge with the
# Gavia stern propeller (quadratic law, 60 N ahead / 30 N astern, table 5.2's second-order thrust
# lag, omega_n = 0.2 rad/s), the setpoint passed through the first-order reference model
# 1/(20 s + 1) (eq. 6.2). The cs4_surge_T* files differ only in T (10, 20, 30 s).
# Gains: the thesis gives no surge PID (its surge input is RPM, sec. 3.5; there was no closed-loop
# surge test, sec. 4.1). ASSUMPTION: kp = 2 N/m, kd = 15 N s/m, chosen so that a plain step
# overshoots by about 40 % ("huge overshoot", sec. 6.4). The D term acts on the DVL surge
# speed and feeds the reference rate forward (autopilot/core/pid.py): with T = kd / kp = 7.5 s a
# first-order reference would give exactly the step's response, so the three T are all slower.
# Sensors: table 6.3 (0.1 m, 0.25 s delay, 0.01 s); no computational delay, as in case study 1.
extends: cs4_surge_T10.yaml
name: cs4_surge_T20
description: Case study 4, surge 2 m, first-order reference T = 20 s, stern propeller, kp 2 N/m kd 15 N s/m
autopilot:
  dofs:
    surge:
      reference: {time_constant_s: 20}
