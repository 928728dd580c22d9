# Gavia base vehicle (Helgason 2012, table 1.1: 49 kg, 1.8 m, 0.2 m): nose, battery, control and
# propulsion modules, stern propeller only (no tunnel thrusters: it cannot hover or sway).
# Added mass from geometry (ellipse method); damping per unit length as the tested vehicle.
# Frames: body FRD, origin at the CG. ASSUMPTION marks values the thesis does not give.
name: gavia_base
description: Gavia base vehicle (table 1.1), stern propeller only
hull:
  length_m: 1.8        # table 1.1
  diameter_m: 0.2      # table 1.1
mass_kg: 49.0          # table 1.1
inertia_kgm2:
  roll: 0.245          # I_x ASSUMPTION: solid cylinder 0.5 m r^2
  pitch: 13.35         # I_y ASSUMPTION: equal to I_z
  yaw: 13.35           # I_z: thin cylindrical shell m (6 r^2 + L^2) / 12 (sec. 3.7)
centre_of_buoyancy_body_m: [0.0, 0.0, -0.02]  # ASSUMPTION: 2 cm above CG
net_buoyancy_n: 0.0    # B - W [N]
added_mass:
  method: ellipse      # prolate spheroid (Fossen 2011): X_u' 1.195 kg, Y_v' 46.72 kg, N_r' 6.945 kg m^2
  coriolis: false
damping:               # linear [kg/s | kg m^2/s]; quadratic from C_D (eq. 2.29); tuner [-]
  surge: {linear: 9.0, drag_coefficient: 0.37, tuner: 1.0}    # X_u table 5.3; C_D CFD (Hauksson), sec. 2.3.1
  sway: {linear: 9.4, drag_coefficient: 1.2, tuner: 0.45}     # Y_v ASSUMPTION: table 5.5 scaled by length 1.8/2.3; C_D long cylinder
  heave: {linear: 9.4, drag_coefficient: 1.2, tuner: 0.45}    # as sway (sec. 5.4)
  roll: {linear: 1.0, quadratic: 0.0}                          # ASSUMPTION
  pitch: {linear: 7.3, drag_coefficient: 0.55, tuner: 1.5}    # as yaw
  yaw: {linear: 7.3, drag_coefficient: 0.55, tuner: 1.5}      # N_r ASSUMPTION: table 5.7 scaled by (1.8/2.3)^2; C_D sec. 2.3.4
thruster_models:
  gavia_stern:
    curve: quadratic   # ASSUMPTION: propeller law T = T_max c|c|
    forward_max_n: 60.0
    backward_max_n: 30.0   # ASSUMPTION
    lag: {type: second_order, omega_n_rad_s: 0.2, zeta: 1.0}  # table 5.2
    rated_thrust_n: 60.0
    rated_power_w: 250.0   # ASSUMPTION
    max_rpm: 600.0         # ASSUMPTION
thrusters:
  stern: {model: gavia_stern, position_body_m: [-0.9, 0.0, 0.0], direction_body: [1.0, 0.0, 0.0]}
