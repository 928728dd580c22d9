# Open-loop surge (thesis sec. 4.3.1, table 4.1): stern propeller steps at 187, 197, 203, 218 and
# 242 RPM, i.e. commands RPM / max_rpm with the vehicle file's assumed max_rpm of 600, each held
# 120 s (surge time constant (m + X_udot') / X_u = 63 / 9 = 7 s, plus the table 5.2 lag).
name: open_loop_surge
description: Gavia surge, open loop, table 4.1 RPM steps
seed: 1
duration_s: 600
vehicle:
  file: ../vehicles/gavia_tested.yaml
environment:
  seabed_depth_m: 20.0
initial_state:
  position_ned_m: [0.0, 0.0, 2.0]
sensors:
  position: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  depth: {sample_period_s: 0.01, delay_s: 0.25, resolution_m: 0.1}
  heading: {sample_period_s: 0.01, delay_s: 0.25, resolution_deg: 0.6}
clock:
  control_period_s: 0.1    # commands change only at whole seconds; physics and sensors run faster
  physics_timestep_s: 0.005
processes:
  commander: open_loop
open_loop:
  schedule:
    - {t_s: 0, commands: {stern: 0.3117}}     # 187 RPM
    - {t_s: 120, commands: {stern: 0.3283}}   # 197 RPM
    - {t_s: 240, commands: {stern: 0.3383}}   # 203 RPM
    - {t_s: 360, commands: {stern: 0.3633}}   # 218 RPM
    - {t_s: 480, commands: {stern: 0.4033}}   # 242 RPM
