"""The open-loop commander's config file (open_loop.json, written by `auvsim run`) -> its schedule.

Keys:

    thrusters              the vehicle's thruster names, in the order of thruster_command_t.names
    schedule               [{t_s [s], commands {thruster name: normalized command [-1, 1]}}]
    stop_commands_after_s  null, or the time after which no command is published [s]
    prbs                   [] or [{start_s, end_s, bit_period_s [s], seed (int), levels [normalized
                           commands], gains {thruster name: gain [-1, 1]}}] (optional key: a
                           seeded pseudo-random excitation over the schedule, open_loop.schedule.Prbs)

Reads nothing but this file: no scenario schema, no launcher.
"""
from __future__ import annotations

from auvbus.configfile import ConfigFile
from open_loop.schedule import CommandSchedule, Prbs, ScheduleStep


def command_schedule(c: ConfigFile) -> CommandSchedule:
    """open_loop.json (read as a ConfigFile) -> the schedule; ConfigError names a bad key."""
    steps = []
    for s in c.sections("schedule"):
        steps.append(ScheduleStep(s.float("t_s"), s.float_map("commands")))
        s.done()
    prbs = []
    for p in (c.sections("prbs") if c.raw("prbs", None) is not None else []):
        prbs.append(Prbs(p.float("start_s"), p.float("end_s"), p.float("bit_period_s"), p.int("seed"),
                         p.floats("levels"), p.float_map("gains")))
        p.done()
    schedule = CommandSchedule(c.strings("thrusters"), steps, c.optional_float("stop_commands_after_s"), prbs)
    c.done()
    return schedule


def read(path: str) -> CommandSchedule:
    """The open-loop commander's config file at `path`."""
    return command_schedule(ConfigFile.read(path))
