"""The scripted references' config file (references.json, written by `auvsim run`) -> the steps.

Keys: {"steps": [...]}, each step (in the order of the schedule):

    t_s                from this simulated time on [s]
    mode               idle | hold_pose | track_line | surge_speed
    pose_ned_m         hold_pose: north, east, depth; surge_speed: [2] depth [m]
    heading_rad        heading to hold, from north clockwise [rad]
    line_start_ned_m, line_end_ned_m   track_line: the line's ends [m]
    speed_m_s          track_line and surge_speed: along-track speed [m/s]
    heading_policy     hold | along_line
    enable             {surge, sway, heave, yaw}: which DOFs are controlled

Reads nothing but this file: no scenario schema, no launcher.
"""
from __future__ import annotations

from auvbus.configfile import ConfigFile
from scripted_references.core import DofEnables, ReferenceStep

MODES = ("idle", "hold_pose", "track_line", "surge_speed")
HEADING_POLICIES = ("hold", "along_line")


def reference_step(c: ConfigFile) -> ReferenceStep:
    e = c.section("enable")
    enable = DofEnables(e.bool("surge"), e.bool("sway"), e.bool("heave"), e.bool("yaw"))
    e.done()
    step = ReferenceStep(
        t_s=c.float("t_s"), mode=c.str("mode", MODES), pose_ned_m=c.floats("pose_ned_m", 3),  # type: ignore[arg-type]
        heading_rad=c.float("heading_rad"), line_start_ned_m=c.floats("line_start_ned_m", 3),  # type: ignore[arg-type]
        line_end_ned_m=c.floats("line_end_ned_m", 3), speed_m_s=c.float("speed_m_s"),  # type: ignore[arg-type]
        heading_policy=c.str("heading_policy", HEADING_POLICIES), enable=enable)
    c.done()
    return step


def reference_steps(c: ConfigFile) -> list[ReferenceStep]:
    """references.json (read as a ConfigFile) -> its steps; ConfigError names a bad key."""
    steps = [reference_step(s) for s in c.sections("steps")]
    c.done()
    return steps


def read(path: str) -> list[ReferenceStep]:
    """The scripted references' config file at `path`."""
    return reference_steps(ConfigFile.read(path))
