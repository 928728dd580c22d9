"""The autopilot's config file (autopilot.json, written by `auvsim run`) -> the core's AutopilotConfig.

Keys (SI units; a null limit means "none"):

    thrusters               the resolved vehicle thrusters, as the core's allocation reads them
                            (name, position_m, direction, max_thrust_n, ...: see the vehicle file)
    output                  "force" (PID demands in N and N m, allocated) or "command" (normalized [-1, 1])
    nav_timeout_s           navigation older than this is a fault [s]
    command_period_s        time between command updates; 0 = every tick [s]
    track_line_feedforward  true: the track-line guidance feeds the line's heading forward
    thruster_weights        allocation weight by thruster name [-] (a missing name weighs 1)
    nav_delay_s             {horizontal_s, vertical_s, heading_s}: the computational delay of the
                            navigation per channel group [s]
    dofs                    {surge, sway, heave, yaw, surge_speed}, each:
        kp, ki, kd                         PID gains [N or N m per m, m/s or rad; ki per s, kd times s]
        derivative_filter_time_constant_s  low-pass on the measured rate [s]
        max_demand                         limit of |demand| [N, N m, or - for "command"]; null: the
                                           thrusters' limit (force) or 1 (command)
        reference                          {kind: step | first_order | second_order, omega_n_rad_s,
                                           zeta [-], max_rate, max_acceleration (null: none),
                                           time_constant_s}

Reads nothing but this file: no scenario schema, no launcher.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from auvbus.configfile import ConfigFile
from autopilot.core.autopilot import OUTPUT_LAWS, AutopilotConfig, DofControl, NavDelay
from autopilot.core.pid import PidGains
from autopilot.core.reference_models import ReferenceModelSpec

DOFS = ("surge", "sway", "heave", "yaw", "surge_speed")
REFERENCE_KINDS = ("second_order", "first_order", "step")


@dataclass(frozen=True)
class AutopilotProcessConfig:
    """What `python -m autopilot` runs with: the core's config and the thrusters it allocates to."""

    core: AutopilotConfig
    thrusters: list[dict[str, Any]]


def _reference(c: ConfigFile) -> ReferenceModelSpec:
    max_rate, max_acceleration = c.optional_float("max_rate"), c.optional_float("max_acceleration")
    spec = ReferenceModelSpec(
        kind=c.str("kind", REFERENCE_KINDS), omega_n_rad_s=c.float("omega_n_rad_s"), zeta=c.float("zeta"),
        max_rate=max_rate if max_rate is not None else math.inf,
        max_acceleration=max_acceleration if max_acceleration is not None else math.inf,
        time_constant_s=c.float("time_constant_s"))
    c.done()
    return spec


def _dof(c: ConfigFile, output: str) -> DofControl:
    # A force or moment is limited by the thrusters (the allocation) unless max_demand says less;
    # a normalized command (output "command") never exceeds 1.
    unlimited = 1.0 if output == "command" else math.inf
    max_demand = c.optional_float("max_demand")
    limit = max_demand if max_demand is not None else unlimited
    control = DofControl(
        gains=PidGains(kp=c.float("kp"), ki=c.float("ki"), kd=c.float("kd"),
                       derivative_filter_time_constant_s=c.float("derivative_filter_time_constant_s"),
                       output_min=-limit, output_max=limit),
        reference_model=_reference(c.section("reference")))
    c.done()
    return control


def autopilot_config(c: ConfigFile) -> AutopilotProcessConfig:
    """autopilot.json (read as a ConfigFile) -> the process's config; ConfigError names a bad key."""
    out = c.str("output", tuple(OUTPUT_LAWS))
    dofs = c.section("dofs")
    controls = {name: _dof(dofs.section(name), out) for name in DOFS}
    dofs.done()
    delay = c.section("nav_delay_s")
    nav_delay = NavDelay(horizontal_s=delay.float("horizontal_s"), vertical_s=delay.float("vertical_s"),
                         heading_s=delay.float("heading_s"))
    delay.done()
    thrusters = c.raw("thrusters")
    if not isinstance(thrusters, list) or not all(isinstance(t, dict) for t in thrusters):
        raise c.error("thrusters", "a list of thruster objects", thrusters)
    core = AutopilotConfig(
        **controls, nav_timeout_s=c.float("nav_timeout_s"), output=out, nav_delay=nav_delay,
        command_period_s=c.float("command_period_s"), track_line_feedforward=c.bool("track_line_feedforward"),
        thruster_weights=c.float_map("thruster_weights"))
    c.done()
    return AutopilotProcessConfig(core, thrusters)


def read(path: str) -> AutopilotProcessConfig:
    """The autopilot's config file at `path`."""
    return autopilot_config(ConfigFile.read(path))
