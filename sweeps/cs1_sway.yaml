# Case study 1, thruster size (Helgason 2012, sec. 6.1, fig. 6.2): the 95 kg, 3.5 m vehicle moves
# 1 m in sway with P control only, once with the 50 mm TSL pair and P = 70, once with the 100 mm
# pair and P = 30 (the thesis's test Cases 1 and 2, tables 6.1-6.3). A thruster size goes with its
# gain, so the two are cases, not a grid (a grid would also run the 50 mm pair at P = 30).
# The base is scenarios/cs1_sway_100mm.yaml; each case states the thruster model of all four
# tunnel thrusters (tables 6.1/6.2 differ only in it) and the sway gain kp = P / 90 per metre (the
# autopilot's output is the servo command, as the base scenario explains). The two variants are
# the runs of scenarios/cs1_sway_50mm.yaml and cs1_sway_100mm.yaml: the same metrics.json.
# Thesis direction: nearly the same motion and thrust, the small pair's peak a little higher, and
# the large pair on much less power (10 W against 5 W on average in the thesis).
description: Case study 1, sway 1 m, the 50 mm TSL pair at P = 70 against the 100 mm pair at P = 30
base: ../scenarios/cs1_sway_100mm.yaml
cases:
  - name: 50 mm pair, P = 70
    vehicle.overrides.thrusters.sway_fore.model: tsl_50mm
    vehicle.overrides.thrusters.sway_aft.model: tsl_50mm
    vehicle.overrides.thrusters.heave_fore.model: tsl_50mm
    vehicle.overrides.thrusters.heave_aft.model: tsl_50mm
    autopilot.dofs.sway.kp: 0.777777777778      # 70 / 90 per m
  - name: 100 mm pair, P = 30
    vehicle.overrides.thrusters.sway_fore.model: tsl_100mm
    vehicle.overrides.thrusters.sway_aft.model: tsl_100mm
    vehicle.overrides.thrusters.heave_fore.model: tsl_100mm
    vehicle.overrides.thrusters.heave_aft.model: tsl_100mm
    autopilot.dofs.sway.kp: 0.333333333333      # 30 / 90 per m
timeout_s: 600
