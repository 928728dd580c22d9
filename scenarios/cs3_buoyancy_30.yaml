# Case study 3 (thesis sec. 6.3, fig. 6.5): the case-study vehicle dives from the surface to
# 1 m with the 100 mm TSL vertical pair (0.5 m fore and aft of the CG; heave with zero pitch
# moment), P control only; net buoyancy B - W = 30 N. The cs3_buoyancy_* files differ only in
# vehicle.overrides.net_buoyancy_n (0, 10, 20, 30 N).
# Gain: kp = 37.33 N/m, i.e. P = 30 converted as in case study 1 (servo degrees per metre, 90 deg
# = one thruster's full thrust: kp = 30 * 2 * 56 N / 90), whose settings sec. 6.3 says it reuses.
# The text of sec. 6.3 says P = 150, which the same rule makes 186.67 N/m; in this model that
# gain with the 0.25 s sensor delay limit-cycles +/-0.35 m about 1 m even when neutral, and its
# steady shortfall at 30 N would be 30/186.67 = 0.16 m, while sec. 6.3 reports a good dive when
# neutral and only 0.2 m depth (0.8 m shortfall) at 30 N. A P controller's shortfall is
# (B - W) / kp, and 30 N / 0.8 m = 37.5 N/m: the figure fits kp = 37.33 N/m, so it is used here.
# Start: CG 0.1 m deep (the hull's top at the surface). Sensors: table 6.3.
extends: cs3_buoyancy_0.yaml
name: cs3_buoyancy_30
description: Case study 3, dive to 1 m, 100 mm vertical pair, kp 37.33 N/m (P = 30), net buoyancy 30 N
vehicle:
  overrides: {net_buoyancy_n: 30.0}
