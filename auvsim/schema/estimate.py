"""What a run will take before it starts, from the scenario alone: control ticks, bus log bytes,
wall time; and the sizes `auvsim run` refuses without --long-run or for want of disk space."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:
    from auvsim.schema.scenario import ResolvedScenario


# Bytes a message takes in the bus log (LCM event log: a 28-byte event header, the channel name,
# the encoded message), measured on shipped runs of today's message types (lcmtypes/): the event
# sizes per channel in bus.lcmlog of open_loop_sway (3601 ticks), cs1_sway_100mm (6001) and
# poi_survey (21794 ticks), divided by the ticks. Every tick the plant publishes SIM_CLOCK (88 B),
# AUV_STATE (285 B: 261 B before it carried the current, 3 doubles), AUV_NAV (167 B) and AUV_THRUSTER_STATE; the commander AUV_THRUSTER_CMD; each
# lockstep participant one SIM_ACK (90 B, 1.05 a tick with the extra acks of the start and the end);
# the autopilot AUV_AUTOPILOT_STATUS (279 B on average, its fault text varies); the planner
# AUV_MISSION_STATUS (135 B) and an AUV_REFERENCE every 20 ticks or so (8 B a tick); scripted
# references 7 B a tick (their rare references and acks); heartbeats and the rest under 1 B a tick.
# The thruster messages grow with the thrusters and their names, so they are computed from the
# encoding: a string is a 4-byte length, the text and a NUL, a double 8 bytes. With these the
# estimate is within 0.4 % of the three logs (1178.0, 1464.0 and 1694.0 bytes a tick estimated
# against 1177.7, 1459.7 and 1688.0 in the logs, measured before AUV_STATE carried the current,
# which adds 24 B a tick to both; tests/scenario/test_bad_input_cli.py checks a run of today).
# A mission that ends early (end_run) logs less.
_LOG_EVENT_HEADER_B = 28
_PLANT_TICK_B = 88 + 285 + 167       # SIM_CLOCK, AUV_STATE, AUV_NAV
_ACK_TICK_B = 94                     # a lockstep participant's SIM_ACK (90 B x 1.05)
_AUTOPILOT_STATUS_TICK_B = 279
_PLANNER_TICK_B = 135 + 8            # AUV_MISSION_STATUS, AUV_REFERENCE
_SCRIPTED_REFERENCES_TICK_B = 2      # AUV_REFERENCE (its acks are in _SCRIPTED_ACK_TICK_B)
_SCRIPTED_ACK_TICK_B = 5             # the references player acks only the ticks it publishes on
_OTHER_TICK_B = 1                    # heartbeats, probes, plans, detections

# Wall time a lockstep tick takes, measured here (2 shared cores, other work running): open loop
# 0.385 ms a tick (10 Hz, 20 physics steps), closed loop 0.83 ms (100 Hz, 2 steps), the demo
# mission 1.40 ms (20 Hz, 10 steps; 0.62 ms on an idle machine, see docs/benchmarks.md, Missions);
# a physics step with the hydrodynamics 11-14 us (plant_mujoco --bench). The range: at best the
# open loop's tick less its physics, 0.15 ms, plus 8 us a step; at worst the mission's under load
# with some margin, 1.5 ms, plus 20 us a step.
_LOCKSTEP_TICK_S = (0.15e-3, 1.5e-3)
_PHYSICS_STEP_S = (8e-6, 20e-6)

# When `auvsim validate` and `auvsim run` say what a run will take (a duration typed in ms, a run
# far longer than the shipped ones, at most 2400 s), and what `auvsim run` refuses without
# --long-run.
LONG_RUN_SIMULATED_S = 3600.0
LONG_RUN_LOG_BYTES = 1e9
CAP_SIMULATED_S = 86400.0
CAP_LOG_BYTES = 10e9


def _thruster_messages_bytes(names: list[str]) -> tuple[int, int]:
    """(AUV_THRUSTER_STATE, AUV_THRUSTER_CMD) event bytes in the log for these thrusters."""
    strings = sum(4 + len(n.encode()) + 1 for n in names)
    n = len(names)
    # fingerprint 8, utime 8, num_thrusters 4, names, 5 doubles each, energy_total 8, watchdog 1,
    # last_command_utime and 4 counters 8 each
    state = _LOG_EVENT_HEADER_B + len("AUV_THRUSTER_STATE") + 8 + 8 + 4 + strings + 5 * 8 * n + 8 + 1 + 5 * 8
    # fingerprint 8, utime, seq, run_id 8 each, num_thrusters 4, names, a double each
    command = _LOG_EVENT_HEADER_B + len("AUV_THRUSTER_CMD") + 8 + 3 * 8 + 4 + strings + 8 * n
    return state, command


class RunEstimate(BaseModel):
    """What a run will take: control ticks (t = 0 ... duration_s), bus log bytes, wall time range."""
    model_config = ConfigDict(frozen=True)
    ticks: int
    duration_s: float
    log_bytes: float
    wall_s: tuple[float, float]
    lockstep: bool

    @property
    def long(self) -> bool:
        """Worth a word before it starts (over an hour simulated or a GB of log)."""
        return self.duration_s > LONG_RUN_SIMULATED_S or self.log_bytes > LONG_RUN_LOG_BYTES


def _figure(v: float) -> str:
    """An estimate for people: two significant digits below 100, whole numbers above (never 7.1e+02)."""
    return f"{v:.0f}" if v >= 100.0 else f"{v:.2g}"


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{_figure(n / scale)} {unit}"
    return f"{n:.0f} B"


def _duration(seconds: float) -> str:
    for unit, scale in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= scale:
            return f"{_figure(seconds / scale)} {unit}"
    return f"{_figure(seconds)} s"


def estimate_run(resolved: "ResolvedScenario", live_recorder: bool = False) -> RunEstimate:
    """The ticks, the bus log size and the wall time a run of the scenario will take (pure: from
    the scenario alone; see the measurements above). `live_recorder`: the recorder acks every tick
    (`auvsim run --recorder live`)."""
    s = resolved.scenario
    period = s.clock.control_period_s
    ticks = int(round(s.duration_s / period)) + 1
    lockstep = s.clock.mode == "lockstep"
    state_b, command_b = _thruster_messages_bytes([t.name for t in resolved.thrusters])
    per_tick = _PLANT_TICK_B + state_b + _OTHER_TICK_B
    ack = _ACK_TICK_B if lockstep else 0
    if s.processes.commander != "none":
        per_tick += command_b + ack
    if s.processes.commander == "autopilot":
        per_tick += _AUTOPILOT_STATUS_TICK_B
    if s.processes.references == "mission_planner":
        per_tick += _PLANNER_TICK_B + ack
    elif s.processes.references == "scripted_references":
        per_tick += _SCRIPTED_REFERENCES_TICK_B + (_SCRIPTED_ACK_TICK_B if lockstep else 0)
    if live_recorder:
        per_tick += ack
    if lockstep:
        steps = round(period / s.clock.physics_timestep_s)
        wall = tuple(ticks * (tick + steps * step) for tick, step in zip(_LOCKSTEP_TICK_S, _PHYSICS_STEP_S))
    else:
        wall = (s.duration_s / s.clock.realtime_factor,) * 2
    return RunEstimate(ticks=ticks, duration_s=s.duration_s, log_bytes=float(ticks * per_tick), wall_s=wall,
                       lockstep=lockstep)


def describe_run(resolved: "ResolvedScenario", estimate: RunEstimate) -> str:
    """One line on what a run will take: ticks, log size, wall time."""
    s = resolved.scenario
    lo, hi = estimate.wall_s
    wall = (f"{_duration(lo)} to {_duration(hi)} of wall time (lockstep, as fast as the processes answer)"
            if estimate.lockstep else f"{_duration(lo)} of wall time (real time x {s.clock.realtime_factor:g})")
    return (f"{resolved.path}: a long run: {estimate.ticks} ticks ({s.duration_s:g} s at clock.control_period_s "
            f"{s.clock.control_period_s:g} s), a bus log of about {_size(estimate.log_bytes)}, {wall}; is "
            f"duration_s in seconds?")


def run_size_problem(resolved: "ResolvedScenario", estimate: RunEstimate, free_bytes: Optional[int],
                     where: Path, long_run: bool) -> Optional[str]:
    """Why `auvsim run` refuses the run before it starts, or None: its log would not fit in the
    free_bytes where the run folder goes (`where`; --long-run or not), or it is beyond the cap
    (CAP_SIMULATED_S, CAP_LOG_BYTES) and long_run is not given."""
    d = resolved.scenario.duration_s
    field = f"{resolved.path}: field 'duration_s'"
    if free_bytes is not None and estimate.log_bytes > free_bytes:
        return (f"{field}: {d:g} s makes a bus log of about {_size(estimate.log_bytes)}, more than the "
                f"{_size(free_bytes)} free where the run folder would be ({where}); expected a shorter run, or "
                f"--runs-dir on a file system with room for it")
    if not long_run and (d > CAP_SIMULATED_S or estimate.log_bytes > CAP_LOG_BYTES):
        return (f"{field}: {d:g} s is more than a run may take without --long-run (a simulated day, "
                f"{CAP_SIMULATED_S:g} s, or {_size(CAP_LOG_BYTES)} of bus log): this one would be "
                f"{estimate.ticks} ticks, about {_size(estimate.log_bytes)} of log and "
                f"{_duration(estimate.wall_s[0])} or more of wall time; give --long-run to run it anyway")
    return None


def free_bytes_at(path: Path) -> tuple[Optional[int], Path]:
    """(bytes free to the user on the file system path is or would be on, the folder asked): the
    nearest existing folder of path."""
    import shutil
    folder = Path(path).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        return shutil.disk_usage(folder).free, folder
    except OSError:
        return None, folder
