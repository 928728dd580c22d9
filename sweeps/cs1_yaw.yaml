# Case study 1, lever arm (Helgason 2012, sec. 6.1, fig. 6.3): the 3.5 m vehicle turns 90 deg on
# the spot with its horizontal 100 mm TSL pair 0.5 m or 1.0 m fore and aft of the CG, driven
# differentially, P only (I = D = 0) and the same P = 1 servo deg per heading deg for both.
# The same P is a kp in N m/rad proportional to the lever (scenarios/cs1_yaw_0p5m.yaml derives
# kp = P (180/pi) 2 T_max lever / 90 = 35.65 N m/rad at 0.5 m, 71.3 at 1.0 m), so a lever goes with
# its kp: two cases, not a grid. The base is scenarios/cs1_yaw_0p5m.yaml; each case sets the x of
# both sway thrusters' sites (body frame, m) and the yaw gain. The two variants are the runs of
# scenarios/cs1_yaw_0p5m.yaml and cs1_yaw_1p0m.yaml: the same metrics.json.
# Thesis direction: the 1.0 m pair turns sooner with a little more overshoot, from a peak moment
# twice the 0.5 m pair's (56 N m there, one thruster's rated 56 N times the lever), and uses less
# power for the turn.
description: Case study 1, yaw 90 deg on the spot, the 100 mm pair 0.5 m or 1.0 m from the CG, same P = 1
base: ../scenarios/cs1_yaw_0p5m.yaml
cases:
  - name: pair 0.5 m from the CG
    vehicle.overrides.thrusters.sway_fore.position_body_m.0: 0.5
    vehicle.overrides.thrusters.sway_aft.position_body_m.0: -0.5
    autopilot.dofs.yaw.kp: 35.65                # N m/rad, P = 1 at 0.5 m
  - name: pair 1.0 m from the CG
    vehicle.overrides.thrusters.sway_fore.position_body_m.0: 1.0
    vehicle.overrides.thrusters.sway_aft.position_body_m.0: -1.0
    autopilot.dofs.yaw.kp: 71.3                 # N m/rad, P = 1 at 1.0 m
timeout_s: 600
