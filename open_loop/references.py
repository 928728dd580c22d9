"""Scripted references: publishes the scenario's `references` schedule on AUV_REFERENCE as a
lockstep participant: the entry holding at each tick, whenever it changes and once per
simulated second (for processes that join late). Between those ticks it has nothing to publish
and says so in its ack (next_seq), so the plant does not wait for it on every tick.
Stands in for the mission planner in control scenarios (thesis sec. 4.3.2, chapter 6)."""
from __future__ import annotations

import math
import sys

from auv import autopilot_reference_t, sim_clock_t
from auvbus.channels import AUV_REFERENCE
from auvbus.cli import bus_config, participant_parser
from auvbus.configfile import ConfigError
from auvbus.participant import LockstepParticipant
from open_loop.references_config import ReferenceStep, read

MODES = {"idle": autopilot_reference_t.MODE_IDLE, "hold_pose": autopilot_reference_t.MODE_HOLD_POSE,
         "track_line": autopilot_reference_t.MODE_TRACK_LINE, "surge_speed": autopilot_reference_t.MODE_SURGE_SPEED}
POLICIES = {"hold": autopilot_reference_t.HEADING_HOLD, "along_line": autopilot_reference_t.HEADING_ALONG_LINE}


def reference_msg(step: ReferenceStep, utime: int) -> autopilot_reference_t:
    m = autopilot_reference_t()
    m.utime = utime
    m.mode = MODES[step.mode]
    m.pose_ned = list(step.pose_ned_m)
    m.heading = step.heading_rad
    m.line_start_ned = list(step.line_start_ned_m)
    m.line_end_ned = list(step.line_end_ned_m)
    m.speed = step.speed_m_s
    m.heading_policy = POLICIES[step.heading_policy]
    m.enable_surge, m.enable_sway = step.enable.surge, step.enable.sway
    m.enable_heave, m.enable_yaw = step.enable.heave, step.enable.yaw
    return m


def step_at(steps: list[ReferenceStep], t_s: float) -> ReferenceStep | None:
    current = None
    for s in steps:
        if t_s + 1e-9 >= s.t_s:
            current = s
    return current


def next_tick(steps: list[ReferenceStep], repeat_utime: int | None, clock: sim_clock_t) -> int:
    """The first tick after this one at which `step_at` changes or the repeat falls due (ticks
    at seq * control_period_us); a tick past the end of any run when neither comes."""
    period_us = clock.control_period_us
    if period_us <= 0:  # ticks on navigation (no control period): every tick
        return clock.seq + 1
    candidates = [s.t_s for s in steps if s.t_s > clock.utime * 1e-6 + 1e-9]
    seqs = [math.ceil((t_s - 1e-9) * 1e6 / period_us) for t_s in candidates]
    if repeat_utime is not None:
        seqs.append(-(-repeat_utime // period_us))  # ceil
    return max(min(seqs, default=2**62), clock.seq + 1)


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser("python -m open_loop.references",
                                "Publishes a scripted reference schedule on AUV_REFERENCE.", "references",
                                "JSON with 'steps', the reference schedule (references.json; keys and units: open_loop/references_config.py)")
    args = parser.parse_args(argv)
    try:
        steps = read(args.config)
    except ConfigError as e:
        parser.error(str(e))

    last = {"step": None, "utime": -10**12}
    repeat_us = 1_000_000

    def on_tick(clock: sim_clock_t) -> None:
        if not node.awaited(clock.seq):
            return  # nothing falls due before the tick named in the last ack
        step = step_at(steps, clock.utime * 1e-6)
        if step is not None and (step is not last["step"] or clock.utime - last["utime"] >= repeat_us):
            msg = reference_msg(step, clock.utime)
            msg.run_id = node.run_id
            node.publish(AUV_REFERENCE, msg)
            last["step"], last["utime"] = step, clock.utime
        node.answer_next(next_tick(steps, last["utime"] + repeat_us if step is not None else None, clock))

    node = LockstepParticipant(args.name, bus_config(args), on_tick)
    return node.run()


if __name__ == "__main__":
    sys.exit(main())
