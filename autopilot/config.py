"""Scenario `autopilot` section (auvsim.schema.Autopilot) -> the core's AutopilotConfig."""
from __future__ import annotations

import math

from auvsim.schema import Autopilot, DofGains
from autopilot.core.autopilot import AutopilotConfig, DofControl, NavDelay
from autopilot.core.pid import PidGains
from autopilot.core.reference_models import ReferenceModelSpec


def _dof(g: DofGains, output: str) -> DofControl:
    # A force or moment is limited by the thrusters (the allocation) unless max_demand says less;
    # a normalized command (output "command") never exceeds 1.
    unlimited = 1.0 if output == "command" else math.inf
    limit = g.max_demand if g.max_demand is not None else unlimited
    r = g.reference
    return DofControl(
        gains=PidGains(kp=g.kp, ki=g.ki, kd=g.kd, derivative_filter_time_constant_s=g.derivative_filter_s,
                       output_min=-limit, output_max=limit),
        reference_model=ReferenceModelSpec(
            kind=r.kind, omega_n_rad_s=r.omega_n_rad_s, zeta=r.zeta,
            max_rate=r.max_rate if r.max_rate is not None else math.inf,
            max_acceleration=r.max_acceleration if r.max_acceleration is not None else math.inf,
            time_constant_s=r.time_constant_s))


def autopilot_config(a: Autopilot) -> AutopilotConfig:
    d = a.dofs
    delay = a.computational_delay
    out = a.output
    return AutopilotConfig(
        surge=_dof(d.surge, out), sway=_dof(d.sway, out), heave=_dof(d.heave, out), yaw=_dof(d.yaw, out),
        surge_speed=_dof(d.surge_speed, out), nav_timeout_s=a.nav_timeout_s, output=out,
        nav_delay=NavDelay(horizontal_s=delay.horizontal_s, vertical_s=delay.vertical_s, heading_s=delay.heading_s),
        command_period_s=a.command_period_s, track_line_feedforward=a.track_line_feedforward,
        thruster_weights=dict(a.thruster_weights))
