# Case study 3 (Helgason 2012, sec. 6.3, fig. 6.5): the dive to 1 m with the 100 mm vertical pair
# and P only (kp 37.33 N/m; scenarios/cs3_buoyancy_0.yaml says why that gain), the net buoyancy
# B - W alone changed: 0, 10, 20 and 30 N (the cs3_buoyancy_*.yaml files, as one sweep).
# Thesis direction: neutral, the pair reaches 1 m; the more buoyant, the shallower it stays (about
# 0.2 m at 30 N): a P controller holds where kp times the depth error equals the buoyancy.
description: Case study 3, dive to 1 m with the 100 mm pair, P only, net buoyancy 0 ... 30 N
base: ../scenarios/cs3_buoyancy_0.yaml
grid:
  vehicle.overrides.net_buoyancy_n: [0.0, 10.0, 20.0, 30.0]
timeout_s: 600
