# Case study 4 (Helgason 2012, sec. 6.4, fig. 6.6): the 2 m surge move with the Gavia stern
# propeller (scenarios/cs4_surge_T10.yaml: gains, thrust lag), its setpoint passed through the
# first-order reference model 1 / (T s + 1) of eqs. 6.1-6.3, T alone changed: 10, 20 and 30 s
# (the cs4_surge_T*.yaml files, as one sweep).
# Thesis direction: the slower the reference, the slower the vehicle goes and the less it
# overshoots the 2 m.
description: Case study 4, surge 2 m with the stern propeller, first-order reference T = 10, 20, 30 s
base: ../scenarios/cs4_surge_T10.yaml
grid:
  autopilot.dofs.surge.reference.time_constant_s: [10.0, 20.0, 30.0]
timeout_s: 900
