"""The scripted references on the bus, as a lockstep participant: on a tick it publishes on
AUV_REFERENCE the schedule entry holding then, whenever it changes and once per simulated second
(for processes that join late). Between those ticks it has nothing to publish and says so in its
ack (next_seq), so the plant does not wait for it on every tick (docs/bus.md). The reference
carries the run id."""
from __future__ import annotations

from typing import Optional

from auv import autopilot_reference_t, sim_clock_t
from auvbus.channels import AUV_REFERENCE, BusConfig
from auvbus.participant import LockstepParticipant
from scripted_references.config import ReferenceStep
from scripted_references.core import REPEAT_US, next_tick, step_at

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


class ScriptedReferencesNode:
    """The schedule `steps` on the bus under the participant name `name`."""

    def __init__(self, name: str, bus: BusConfig, steps: list[ReferenceStep]) -> None:
        self.steps = steps
        self.last_step: Optional[ReferenceStep] = None
        self.last_utime = -10**12  # when the last reference was published [us]
        self.participant = LockstepParticipant(name, bus, self.on_tick)

    def on_tick(self, clock: sim_clock_t) -> None:
        node = self.participant
        if not node.awaited(clock.seq):
            return  # nothing falls due before the tick named in the last ack
        step = step_at(self.steps, clock.utime * 1e-6)
        if step is not None and (step is not self.last_step or clock.utime - self.last_utime >= REPEAT_US):
            msg = reference_msg(step, clock.utime)
            msg.run_id = node.run_id
            node.publish(AUV_REFERENCE, msg)
            self.last_step, self.last_utime = step, clock.utime
        repeat_utime = self.last_utime + REPEAT_US if step is not None else None
        node.answer_next(next_tick(self.steps, repeat_utime, clock.seq, clock.utime, clock.control_period_us))

    def run(self) -> int:
        return self.participant.run()
