# Case-study vehicle of Helgason (2012) sec. 6.1 (tables 6.1, 6.2): a custom Gavia, 95 kg,
# 3.5 m, 0.2 m, with a horizontal and a vertical pair of TSL Technology tunnel thrusters and the
# Gavia stern propeller. Default: 100 mm thrusters (test Case 2) 0.5 m fore and aft of the CG;
# scenarios switch to 50 mm (Case 1) or 1.0 m through vehicle.overrides, e.g.
#   thrusters: {sway_fore: {model: tsl_50mm}, sway_aft: {model: tsl_50mm}}
# Frames: body FRD, origin at the CG. ASSUMPTION marks values the thesis does not give.
name: case_study
description: Sec. 6.1 case-study vehicle, 95 kg, 3.5 m, TSL tunnel thruster pairs
hull:
  length_m: 3.5        # tables 6.1 / 6.2
  diameter_m: 0.2
mass_kg: 95.0          # tables 6.1 / 6.2
inertia_kgm2:
  roll: 0.475          # I_x ASSUMPTION: solid cylinder 0.5 m r^2
  pitch: 97.45         # I_y ASSUMPTION: equal to I_z
  yaw: 97.45           # I_z: thin cylindrical shell m (6 r^2 + L^2) / 12 (sec. 3.7)
centre_of_buoyancy_body_m: [0.0, 0.0, -0.02]  # ASSUMPTION: 2 cm above CG
net_buoyancy_n: 0.0    # B - W [N]; neutral in fresh water (sec. 6.3); case study 3 sweeps 0-30 N
added_mass:
  method: ellipse      # the thesis found the ellipse method fits yaw better (sec. 5.5)
  coriolis: false      # thesis-faithful decoupled model
damping:               # linear [kg/s | kg m^2/s]; quadratic from C_D (eq. 2.29); tuner [-]
  surge: {linear: 9.0, drag_coefficient: 0.37, tuner: 1.0}    # X_u table 5.3 ASSUMPTION: same as tested Gavia
  sway: {linear: 18.3, drag_coefficient: 1.2, tuner: 0.45}    # Y_v ASSUMPTION: table 5.5 scaled by length 3.5/2.3; tuner table 5.5
  heave: {linear: 18.3, drag_coefficient: 1.2, tuner: 0.45}   # as sway (sec. 5.4)
  roll: {linear: 1.5, quadratic: 0.0}                          # ASSUMPTION
  pitch: {linear: 27.8, drag_coefficient: 0.55, tuner: 1.5}   # as yaw
  yaw: {linear: 27.8, drag_coefficient: 0.55, tuner: 1.5}     # N_r ASSUMPTION: table 5.7 scaled by (3.5/2.3)^2; C_D sec. 2.3.4
thruster_models:
  # The TSL thrust curves (appendix C) are figures, not numbers: thrust against the input of a
  # propeller, whose thrust grows with the square of its speed. ASSUMPTION: the propeller law
  # T = T_max c|c|, as sec. 6.1 implies: its P = 70 (50 mm) and P = 30 (100 mm), servo degrees
  # sent as they are, give "similar" thrust with the 50 mm "slightly" higher only so:
  # 12 N (70/90)^2 = 7.3 N against 56 N (30/90)^2 = 6.2 N (a linear curve: 9.3 N against 18.7 N).
  # A force-valued autopilot inverts the curve, so its thrust does not depend on the curve's shape.
  tsl_50mm:            # TSL IntegratedThruster 50 mm (sec. 6.1, appendix C): 100 W / 12 N rated
    curve: quadratic
    forward_max_n: 12.0
    backward_max_n: 12.0   # ASSUMPTION: symmetric tunnel thruster
    lag: {type: first_order, time_constant_s: 0.1}  # ASSUMPTION: motor spin-up
    rated_thrust_n: 12.0
    rated_power_w: 100.0
    max_rpm: 6000.0        # ASSUMPTION
  tsl_100mm:           # TSL IntegratedThruster 100 mm (sec. 6.1, appendix C): 300 W / 56 N rated
    curve: quadratic     # ASSUMPTION: propeller law, as tsl_50mm
    forward_max_n: 56.0
    backward_max_n: 56.0   # ASSUMPTION: symmetric tunnel thruster
    lag: {type: first_order, time_constant_s: 0.15}  # ASSUMPTION
    rated_thrust_n: 56.0
    rated_power_w: 300.0
    max_rpm: 4000.0        # ASSUMPTION
  gavia_stern:         # Gavia stern propeller (sec. 6.1: all Gavias use it for surge)
    curve: quadratic   # ASSUMPTION: propeller law T = T_max c|c|
    forward_max_n: 60.0
    backward_max_n: 30.0   # ASSUMPTION
    lag: {type: second_order, omega_n_rad_s: 0.2, zeta: 1.0}  # table 5.2
    rated_thrust_n: 60.0
    rated_power_w: 250.0   # ASSUMPTION
    max_rpm: 600.0         # ASSUMPTION
thrusters:             # sec. 6.1: pairs 0.5 m (or 1.0 m) fore and aft of the CG
  stern: {model: gavia_stern, position_body_m: [-1.75, 0.0, 0.0], direction_body: [1.0, 0.0, 0.0]}
  sway_fore: {model: tsl_100mm, position_body_m: [0.5, 0.0, 0.0], direction_body: [0.0, 1.0, 0.0]}
  sway_aft: {model: tsl_100mm, position_body_m: [-0.5, 0.0, 0.0], direction_body: [0.0, 1.0, 0.0]}
  heave_fore: {model: tsl_100mm, position_body_m: [0.5, 0.0, 0.0], direction_body: [0.0, 0.0, 1.0]}
  heave_aft: {model: tsl_100mm, position_body_m: [-0.5, 0.0, 0.0], direction_body: [0.0, 0.0, 1.0]}
