# Case study 2 (thesis sec. 6.2, fig. 6.4): case study 1's 1 m sway step with the 100 mm TSL pair
# and P = 30 (kp = 30 deg/m * 2 * 56 N / 90 deg = 37.33 N/m, see cs1_sway_100mm.yaml), with a
# total feedback delay of 1.00 s: the position sensor's transport delay 0.25 s (table 6.3) plus
# a computational delay of the autopilot's horizontal navigation of 0.75 s. The cs2_delay_*
# files differ only in that computational delay (total 0.25, 0.5, 0.75, 1.0 s).
extends: cs2_delay_0p25.yaml
name: cs2_delay_1p00
description: Case study 2, sway 1 m, 100 mm, P = 30, feedback delay 1.00 s (0.25 sensor + 0.75 computation)
autopilot:
  computational_delay: {horizontal_s: 0.75}
