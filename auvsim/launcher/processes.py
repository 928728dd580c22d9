"""The process table: which process plays which role in a run, in ONE place.

Each entry names a process by its folder: `python -m <name>`, its SIM_ACK / heartbeat name, its log
(logs/<name>.log), its metrics.json `processes.<name>` entry and, for a role, the value of the
scenario's processes.<role> that selects it (docs/layout.md, "Names"). The entry says
when a run starts it, how it is started (its module and any options of its own; every process then
gets the bus options and --tick-on), which config file it reads and the translator that writes that
file from the resolved scenario (auvsim/launcher/configs.py), and whether it is a lockstep
participant (the plant waits for its SIM_ACK on every tick). The bus logger and the plant, the C++
programs every run has, come before and after the table's processes. The order of the table is the
order the processes start in and the order of the participants the plant is given.

Adding a process: one entry here plus its translator (docs/layout.md, "How to add a process").
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from auvsim.launcher.configs import autopilot_json, mission_json, open_loop_json, recorder_json, references_json
from auvsim.launcher.procs import Proc, bus_logger_binary, plant_binary
from auvsim.schema import ResolvedScenario, Scenario

DONE_FILE = "mission_done.json"  # the mission planner writes it when the mission has ended


@dataclass(frozen=True)
class RunContext:
    """What an entry needs to decide whether it runs and to build its command line."""

    scenario: Scenario
    run_dir: Path
    recorder: str          # RunOptions.recorder: after, live, none
    spawn_viewer: bool     # the live recorder also opens a viewer


@dataclass(frozen=True)
class ProcessEntry:
    name: str                                   # SIM_ACK and heartbeat name; logs/<name>.log
    role: str                                   # the scenario's processes.<role> it plays (or "recorder")
    runs: Callable[[RunContext], bool]          # whether this run starts it
    module: str                                 # python -m <module>
    config_file: Optional[str] = None           # in the run folder; --config <file>
    translator: Optional[Callable[[ResolvedScenario], dict]] = None  # resolved scenario -> the config file
    section: Optional[str] = None               # the scenario section the config file is written for (None:
                                                # every run folder gets it)
    options: Callable[[RunContext], list[str]] = field(default=lambda ctx: [])  # after --config
    options_last: Callable[[RunContext], list[str]] = field(default=lambda ctx: [])  # after the bus options
    participant: bool = True                    # a lockstep participant (acks every tick)

    def argv(self, ctx: RunContext, bus_args: list[str], tick_args: list[str]) -> list[str]:
        config = ["--config", str(ctx.run_dir / self.config_file)] if self.config_file is not None else []
        return [sys.executable, "-m", self.module, *config, *self.options(ctx), *bus_args, *tick_args,
                *self.options_last(ctx)]


PROCESSES: tuple[ProcessEntry, ...] = (
    ProcessEntry("open_loop", "commander", lambda ctx: ctx.scenario.processes.commander == "open_loop",
                 "open_loop", "open_loop.json", open_loop_json, "open_loop"),
    ProcessEntry("scripted_references", "references",
                 lambda ctx: ctx.scenario.processes.references == "scripted_references",
                 "scripted_references", "references.json", references_json, "references"),
    ProcessEntry("mission_planner", "references", lambda ctx: ctx.scenario.processes.references == "mission_planner",
                 "mission_planner", "mission.json", mission_json, "mission",
                 options=lambda ctx: ["--done-file", str(ctx.run_dir / DONE_FILE)]),
    ProcessEntry("autopilot", "commander", lambda ctx: ctx.scenario.processes.commander == "autopilot",
                 "autopilot", "autopilot.json", autopilot_json, "autopilot"),
    ProcessEntry("recorder", "recorder", lambda ctx: ctx.recorder == "live", "viz", "recorder.json", recorder_json,
                 options=lambda ctx: ["--run-dir", str(ctx.run_dir)],
                 options_last=lambda ctx: ["--spawn"] if ctx.spawn_viewer else []),
)


def run_processes(ctx: RunContext, url: str, channel_prefix: str) -> tuple[Proc, list[Proc], Optional[Proc], list[str]]:
    """The run's processes: the bus logger, the table's processes this run starts (in the table's
    order), our plant (None when the plant is external), and the SIM_ACK names the plant waits for
    (the logger, ours, then the external participants, which ack under their role's name)."""
    s = ctx.scenario
    bus_args = ["--lcm-url", url, "--channel-prefix", channel_prefix]
    tick_args = ["--tick-on", s.processes.tick_on]  # for the processes that tick
    logs = ctx.run_dir / "logs"
    logger = Proc("logger", [str(bus_logger_binary()), "--output", str(ctx.run_dir / "bus.lcmlog"), *bus_args],
                  logs / "logger.log", participant=True)
    participants = [Proc(e.name, e.argv(ctx, bus_args, tick_args), logs / f"{e.name}.log", participant=e.participant)
                    for e in PROCESSES if e.runs(ctx)]
    external = [n for n in s.processes.external_roles() if n != "plant"]
    lockstep = ([logger.name] + [p.name for p in participants if p.participant] + external
                if s.clock.mode == "lockstep" else [])
    plant = None
    if s.processes.plant == "internal":
        plant = Proc("plant", [str(plant_binary()), "--config", str(ctx.run_dir / "plant_config.json"), *bus_args,
                               "--participants", ",".join(lockstep), "--write-model", str(ctx.run_dir / "model.xml"),
                               "--write-coefficients", str(ctx.run_dir / "coefficients.json"),
                               "--write-timing", str(ctx.run_dir / "timing.json")], logs / "plant.log")
    return logger, participants, plant, lockstep
