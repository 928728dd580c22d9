"""The autopilot on the bus: AUV_NAV + AUV_REFERENCE in, AUV_THRUSTER_CMD + AUV_AUTOPILOT_STATUS
out, once per SIM_CLOCK tick. Uses measured navigation only, never AUV_STATE.

Invalid input is dropped, counted in the heartbeat's messages_invalid, and the last valid one
kept: a navigation message with a NaN/Inf value, a reference with a NaN/Inf value, an unknown
mode or heading policy, a negative speed, or another run's id (docs/bus.md, *Invalid input*). A reference is
checked when it arrives, so a bad one never replaces the reference the autopilot follows.
"""
from __future__ import annotations

from dataclasses import dataclass

from auv import autopilot_reference_t, autopilot_status_t, nav_t, sim_clock_t, thruster_command_t
from auvbus.channels import AUV_AUTOPILOT_STATUS, AUV_NAV, AUV_REFERENCE, AUV_THRUSTER_CMD, BusConfig
from auvbus.participant import Latched, LockstepParticipant
from autopilot.core.autopilot import Autopilot, AutopilotOutput
from auvbus.contract import VALID_ALL
from auvbus.values import Nav, Reference
from autopilot.core.guidance import all_finite, nav_from_fields, vector3


def nav_from_msg(m: nav_t) -> Nav | None:
    """The message as the core's Nav, None if a value is not finite."""
    return nav_from_fields(m.utime * 1e-6, m.position_ned, m.depth, m.rpy, m.velocity_body, m.angular_velocity_body,
                           m.valid & VALID_ALL)


def reference_from_msg(m: autopilot_reference_t) -> Reference | None:
    """The message as the core's Reference, None if a value is not finite or out of range (an
    unknown mode or heading policy, a negative speed)."""
    if not all_finite(m.pose_ned, (m.heading,), m.line_start_ned, m.line_end_ned, (m.speed,)):
        return None
    if m.speed < 0.0:
        return None
    try:
        return Reference(mode=int(m.mode), pose_ned_m=vector3(m.pose_ned), heading_rad=float(m.heading),
                         line_start_ned_m=vector3(m.line_start_ned), line_end_ned_m=vector3(m.line_end_ned),
                         speed_m_s=float(m.speed), heading_policy=int(m.heading_policy),
                         enable_surge=bool(m.enable_surge), enable_sway=bool(m.enable_sway),
                         enable_heave=bool(m.enable_heave), enable_yaw=bool(m.enable_yaw))
    except (ValueError, IndexError):  # an unknown mode or heading policy; a vector short of 3 values
        return None


def status_msg(utime: int, out: AutopilotOutput) -> autopilot_status_t:
    s = autopilot_status_t()
    s.utime = utime
    s.num_dofs = len(out.dofs)
    s.dof_names = [d.name for d in out.dofs]
    (s.enabled, s.reference, s.reference_rate, s.measured, s.error, s.demand,
     s.saturated) = out.status_columns()
    s.fault = int(out.fault)
    s.fault_text = out.fault_text
    return s


@dataclass(frozen=True)
class ReceivedReference:
    """A valid AUV_REFERENCE, converted on arrival (its run id is checked when its tick comes)."""
    utime: int
    run_id: int
    reference: Reference


class AutopilotNode:
    def __init__(self, name: str, bus: BusConfig, autopilot: Autopilot) -> None:
        self.autopilot = autopilot
        self.participant = LockstepParticipant(name, bus, self.on_tick)
        self.nav: Nav | None = None        # the plant publishes AUV_NAV before SIM_CLOCK: newest is this tick's
        # Another participant's: use only those from earlier ticks, and only of this run.
        self.references: Latched[ReceivedReference] = Latched(
            accept=lambda r: self.participant.accepts_run_id(r.run_id), reject=self._count_invalid)
        self.participant.subscribe(AUV_NAV, nav_t, self.on_nav)
        self.participant.subscribe(AUV_REFERENCE, autopilot_reference_t, self.on_reference)

    def _count_invalid(self, _msg=None) -> None:
        self.participant.counters.invalid += 1

    def on_reference(self, m: autopilot_reference_t) -> None:
        reference = reference_from_msg(m)
        if reference is None:
            self._count_invalid()
            return
        self.references.offer(ReceivedReference(int(m.utime), int(m.run_id), reference))

    def on_nav(self, m: nav_t) -> None:
        nav = nav_from_msg(m)
        if nav is None:
            self.participant.counters.invalid += 1
            return
        self.nav = nav

    def on_tick(self, clock: sim_clock_t) -> None:
        received = self.references.at(clock.utime)
        reference = received.reference if received is not None else None
        out = self.autopilot.step(clock.utime * 1e-6, self.nav, reference)
        self.nav = None
        cmd = thruster_command_t()
        cmd.utime = clock.utime
        cmd.seq = clock.seq
        cmd.run_id = self.participant.run_id
        cmd.names = list(out.commands)
        cmd.command = [out.commands[n] for n in cmd.names]
        cmd.num_thrusters = len(cmd.names)
        self.participant.publish(AUV_THRUSTER_CMD, cmd)
        self.participant.publish(AUV_AUTOPILOT_STATUS, status_msg(clock.utime, out))

    def run(self) -> int:
        return self.participant.run()
