"""Pure control core of the autopilot (no LCM, no I/O): PID, reference models, thrust
allocation, guidance and the per-period Autopilot that composes them."""
