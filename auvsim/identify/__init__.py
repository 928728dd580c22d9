"""Vehicle identification from bus logs (`auvsim identify`, docs/identify.md).

A log's measured navigation (AUV_NAV) and the thrusters' measured thrust (AUV_THRUSTER_STATE) or
commands (AUV_THRUSTER_CMD) become per-DOF series (`series`); per excited DOF (surge, sway, heave,
yaw) the decoupled model of docs/physics.md,

    (m + m_a) v' = tau + c - d_1 v - d_2 v |v| - B_net [heave only],

is fitted: start values by least squares on the equation of motion (`model.equation_error`), then
its simulated velocity against the logs (`fit`), with confidence intervals and the parameters the
logs cannot tell apart. `lag` fits the thrusters' lag, `overlay` writes the result as a vehicle
overlay for `vehicle.overrides`. `model`, `series`, `fit`, `lag` and `overlay` are pure (arrays
in, numbers out); `logs` reads bus logs and run folders, `plots` draws PNGs, `run` is the command.
"""
