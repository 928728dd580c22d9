# Gavia AUV as tested at low speed in Helgason (2012), chapter 5: 63 kg, 2.3 m, 0.2 m, Seabotix
# BTD150 tunnel-thruster pairs on brackets for sway, heave and yaw, the Gavia stern propeller for
# surge. Coefficients are the validated values of tables 5.3, 5.5 and 5.7 (ellipse column).
# Every value: SNAME symbol, unit, source; ASSUMPTION marks values the thesis does not give.
# Frames: body FRD (x forward, y starboard, z down), origin at the centre of gravity (CG).
name: gavia_tested
description: Gavia AUV as tested in the thesis (ch. 5), Seabotix pairs plus stern propeller
hull:
  length_m: 2.3        # L, thesis ch. 5
  diameter_m: 0.2      # D
mass_kg: 63.0          # m, table 5.3 / 5.5
inertia_kgm2:          # principal moments of inertia about the CG, body axes
  roll: 0.315          # I_x [kg m^2] ASSUMPTION: solid cylinder, 0.5 m r^2
  pitch: 28.5          # I_y [kg m^2] ASSUMPTION: equal to I_z (body of revolution)
  yaw: 28.5            # I_z [kg m^2] table 5.7 (thin-shell formula, sec. 3.7, gives 28.09)
centre_of_buoyancy_body_m: [0.0, 0.0, -0.02]  # CB relative to CG [m] ASSUMPTION: 2 cm above CG
net_buoyancy_n: 0.0    # B - W [N]; the thesis trims the test vehicle neutral (sec. 5.4)
added_mass:
  method: table        # table | ellipse | strip (docs/vehicles.md); table = the validated values below
  coriolis: false      # C_A(nu_r) Munk terms off: the thesis's decoupled model neglects them
  table:               # magnitudes of -X_udot, -Y_vdot, ... [kg, kg m^2]
    surge: 0.05        # X_udot', table 5.3 (ellipse)
    sway: 59.6         # Y_vdot', table 5.5 (ellipse)
    heave: 59.6        # Z_wdot', sec. 5.4: as sway
    roll: 0.0          # K_pdot', zero for a body of revolution
    pitch: 13.3        # M_qdot', as yaw by symmetry
    yaw: 13.3          # N_rdot', table 5.7 (ellipse)
damping:               # linear [kg/s | kg m^2/s], quadratic [kg/m | kg m^2], tuner [-] (eq. 2.22, sec. 3.4.4)
  surge: {linear: 9.0, quadratic: 0.0, tuner: 0.0}     # X_u, X_u|u|, table 5.3
  sway: {linear: 12.0, quadratic: 123.9, tuner: 0.45}  # Y_v, Y_v|v|, table 5.5
  heave: {linear: 12.0, quadratic: 123.9, tuner: 0.45} # Z_w, Z_w|w|, sec. 5.4: as sway
  roll: {linear: 1.0, quadratic: 0.0, tuner: 1.0}      # K_p ASSUMPTION: light roll damping, not in the thesis
  pitch: {linear: 12.0, quadratic: 15.0, tuner: 1.5}   # M_q, M_q|q|: as yaw by symmetry
  yaw: {linear: 12.0, quadratic: 15.0, tuner: 1.5}     # N_r, N_r|r|, table 5.7
thruster_models:
  gavia_stern:         # Gavia stern propeller; its thrust-vs-RPM curve (fig. 3.7) is not in the text
    curve: quadratic   # ASSUMPTION: propeller law T = T_max c|c|
    forward_max_n: 60.0    # ASSUMPTION. With the linear-only surge drag of table 5.3 (fitted at low speed) the top speed would be 60 / 9 = 6.7 m/s; the real Gavia's is about 2.5 m/s, which the case-study vehicle's C_D gives: keep this model to low speed
    backward_max_n: 30.0   # ASSUMPTION: half thrust astern
    lag: {type: second_order, omega_n_rad_s: 0.2, zeta: 1.0}  # table 5.2: (1/5)^2 / (s^2 + 2 (1/5) s + (1/5)^2)
    rated_thrust_n: 60.0
    rated_power_w: 250.0   # ASSUMPTION
    max_rpm: 600.0         # ASSUMPTION: maps table 4.1's 187-242 RPM to c = 0.31-0.40
  seabotix_btd150:     # Seabotix BTD150 (appendix C); its rated thrust is not in the text
    curve: linear      # thesis fig. 3.7: linear slopes per direction
    forward_max_n: 22.0    # ASSUMPTION: about 2.2 kgf bollard thrust
    backward_max_n: 13.0   # ASSUMPTION: reduced backward slope, sec. 3.4.2
    lag: {type: first_order, time_constant_s: 0.1}  # ASSUMPTION: motor spin-up
    rated_thrust_n: 22.0
    rated_power_w: 80.0    # ASSUMPTION
    max_rpm: 3000.0        # ASSUMPTION
thrusters:             # site relative to CG and unit direction of positive thrust, body frame
  stern: {model: gavia_stern, position_body_m: [-1.15, 0.0, 0.0], direction_body: [1.0, 0.0, 0.0]}
  sway_fore: {model: seabotix_btd150, position_body_m: [0.6, 0.0, 0.0], direction_body: [0.0, 1.0, 0.0]}   # ASSUMPTION: bracket 0.6 m fore of CG
  sway_aft: {model: seabotix_btd150, position_body_m: [-0.6, 0.0, 0.0], direction_body: [0.0, 1.0, 0.0]}
  heave_fore: {model: seabotix_btd150, position_body_m: [0.6, 0.0, 0.0], direction_body: [0.0, 0.0, 1.0]}
  heave_aft: {model: seabotix_btd150, position_body_m: [-0.6, 0.0, 0.0], direction_body: [0.0, 0.0, 1.0]}
