"""Each process's input filter (issue 14 items 16 and 17): a NaN/Inf or out-of-range input, or one
of another run id, is dropped, counted in the heartbeat's messages_invalid, and the last valid one
is kept; outputs carry the run id. The nodes run on LCM's in-process `memq://` bus: no network."""
from __future__ import annotations

import math

import pytest

from auv import (autopilot_reference_t, autopilot_status_t, nav_t, sim_clock_t, thruster_command_t,
                 thruster_state_t)
from auvbus.channels import BusConfig
from autopilot.core.autopilot import Autopilot
from autopilot.node import AutopilotNode, reference_from_msg
from mission_planner.core import MissionPlanner
from auvsim.launcher.configs import mission_section_json
from mission_planner.config import from_json
from mission_planner.node import MissionPlannerNode
from test_autopilot_control import config, gavia_thrusters
from test_planner_node import _mission

RUN, OTHER = 31337, 2718
PERIOD_US = 50_000


def clock(seq: int) -> sim_clock_t:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us, c.mode, c.honours_next_seq = seq * PERIOD_US, seq, RUN, PERIOD_US, 0, True
    return c


def nav(seq: int, **fields) -> nav_t:
    m = nav_t()
    m.utime, m.valid = seq * PERIOD_US, 63
    m.position_ned, m.depth, m.altitude, m.rpy = [0.0, 0.0, 2.0], 2.0, 18.0, [0.0, 0.0, 0.0]
    m.velocity_body, m.angular_velocity_body = [0.0] * 3, [0.0] * 3
    for k, v in fields.items():
        setattr(m, k, v)
    return m


def reference(utime: int, run_id: int = RUN, **fields) -> autopilot_reference_t:
    m = autopilot_reference_t()
    m.utime, m.run_id, m.mode = utime, run_id, autopilot_reference_t.MODE_HOLD_POSE
    m.pose_ned, m.heading, m.line_start_ned, m.line_end_ned, m.speed = [0.0, 1.0, 2.0], 0.0, [0.0] * 3, [0.0] * 3, 0.0
    m.enable_surge = m.enable_sway = m.enable_heave = m.enable_yaw = True
    for k, v in fields.items():
        setattr(m, k, v)
    return m


class AutopilotHarness:
    def __init__(self) -> None:
        self.node = AutopilotNode("autopilot", BusConfig("memq://", run_id=RUN), Autopilot(config(), gavia_thrusters()))
        self.lc = self.node.participant.lc
        self.commands: list[thruster_command_t] = []
        self.statuses: list[autopilot_status_t] = []
        self.lc.subscribe("AUV_THRUSTER_CMD", lambda _c, d: self.commands.append(thruster_command_t.decode(d)))
        self.lc.subscribe("AUV_AUTOPILOT_STATUS", lambda _c, d: self.statuses.append(autopilot_status_t.decode(d)))

    def send(self, channel: str, msg) -> None:
        self.lc.publish(channel, msg.encode())
        while self.lc.handle_timeout(0) > 0:
            pass

    def tick(self, seq: int) -> None:
        self.send("AUV_NAV", nav(seq))
        self.send("SIM_CLOCK", clock(seq))

    @property
    def invalid(self) -> int:
        return self.node.participant.counters.invalid


def test_the_autopilot_stamps_its_commands_with_the_run_id():
    h = AutopilotHarness()
    h.tick(0)
    assert [(c.seq, c.run_id) for c in h.commands] == [(0, RUN)]


ELSEWHERE = [0.0, 5.0, 2.0]  # a bad reference also asks for another pose: taken, it would change the demand


@pytest.mark.parametrize("bad", [dict(pose_ned=[0.0, math.nan, 2.0]), dict(heading=math.inf),
                                 dict(speed=-0.5, pose_ned=ELSEWHERE), dict(mode=9, pose_ned=ELSEWHERE),
                                 dict(heading_policy=7, pose_ned=ELSEWHERE), dict(run_id=OTHER, pose_ned=ELSEWHERE)],
                         ids=["nan_pose", "inf_heading", "negative_speed", "unknown_mode", "unknown_policy",
                              "another_run"])
def test_a_bad_reference_does_not_replace_the_valid_one(bad):
    """Item 16: a NaN reference stamped with the current tick replaced the valid one of that tick
    (the later of two equal stamps wins), and the autopilot then had none to follow until the next
    one (1.41 m divergence). It is dropped and counted; the demand stays the one of the valid
    reference, to the bit."""
    def demands(with_bad: bool):
        h = AutopilotHarness()
        h.tick(0)
        h.send("AUV_REFERENCE", reference(0))  # stamped with tick 0: used from tick 1 on
        if with_bad:
            h.send("AUV_REFERENCE", reference(0, **bad))  # the same stamp, later
        for k in (1, 2):
            h.tick(k)
        return h, [list(s.demand) for s in h.statuses], [list(s.enabled) for s in h.statuses]
    good, good_demand, good_enabled = demands(False)
    h, bad_demand, bad_enabled = demands(True)
    assert bad_demand == good_demand and bad_enabled == good_enabled
    assert any(good_enabled[-1]) and any(d != 0.0 for d in good_demand[-1])  # a reference is being followed
    assert h.invalid == 1 and good.invalid == 0


def test_navigation_with_a_nan_is_dropped_and_counted_by_the_autopilot():
    h = AutopilotHarness()
    h.send("AUV_NAV", nav(0, depth=math.nan))
    assert h.invalid == 1


def test_reference_conversion_refuses_a_negative_speed():
    assert reference_from_msg(reference(0, speed=-0.1)) is None
    assert reference_from_msg(reference(0, speed=0.2)) is not None


def test_the_autopilot_refuses_an_untagged_reference():
    h = AutopilotHarness()
    h.send("AUV_REFERENCE", reference(-1, run_id=0))
    h.tick(0)
    assert h.invalid == 1


class PlannerHarness:
    def __init__(self) -> None:
        self.node = MissionPlannerNode("mission_planner", BusConfig("memq://", run_id=RUN),
                                       MissionPlanner(from_json(mission_section_json(_mission(), seabed_depth_m=20.0))))
        self.lc = self.node.participant.lc
        self.references: list[autopilot_reference_t] = []
        self.lc.subscribe("AUV_REFERENCE", lambda _c, d: self.references.append(autopilot_reference_t.decode(d)))

    def send(self, channel: str, msg) -> None:
        self.lc.publish(channel, msg.encode())
        while self.lc.handle_timeout(0) > 0:
            pass


@pytest.mark.parametrize("field,value", [("depth", math.nan), ("altitude", math.inf), ("rpy", [0.0, 0.0, math.nan]),
                                         ("position_ned", [math.nan, 0.0, 2.0])])
def test_the_planner_drops_navigation_with_a_nan_and_keeps_the_last_valid(field, value):
    """Item 16: the planner took NaN/Inf navigation the autopilot drops (0.51 m)."""
    h = PlannerHarness()
    h.send("AUV_NAV", nav(0))
    kept = h.node.nav
    h.send("AUV_NAV", nav(1, **{field: value}))
    assert h.node.nav is kept
    assert h.node.participant.counters.invalid == 1


def test_the_planner_keeps_the_last_valid_energy():
    h = PlannerHarness()
    state = thruster_state_t()
    state.utime, state.num_thrusters, state.names = 0, 0, []
    state.command_applied = state.thrust = state.shaft_speed = state.power = state.energy = []
    state.energy_total = 12.5
    h.send("AUV_THRUSTER_STATE", state)
    for bad in (math.nan, -math.inf, -1.0):
        state.energy_total = bad
        h.send("AUV_THRUSTER_STATE", state)
    assert h.node.energy_j == 12.5
    assert h.node.participant.counters.invalid == 3


def test_the_planner_stamps_its_references_with_the_run_id():
    h = PlannerHarness()
    h.send("AUV_NAV", nav(0))
    h.send("SIM_CLOCK", clock(0))
    assert h.references and all(r.run_id == RUN for r in h.references)


class FakeRecorder:
    """Stands in for viz.recording.Recorder: what the node hands it."""

    def __init__(self) -> None:
        self.got: list[tuple[str, object]] = []
        self.messages: dict[str, int] = {}

    def on_message(self, channel: str, msg) -> None:
        self.got.append((channel, msg))

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


def test_the_recorder_drops_nan_foreign_and_misshapen_messages():
    from viz.node import RecorderNode
    node = RecorderNode(FakeRecorder(), BusConfig("memq://", run_id=RUN))
    lc = node.participant.lc

    def send(channel: str, msg) -> None:
        lc.publish(channel, msg.encode())
        while lc.handle_timeout(0) > 0:
            pass

    def thrusters(names):
        m = thruster_state_t()
        m.utime, m.num_thrusters, m.names = 0, len(names), list(names)
        m.command_applied = m.thrust = m.shaft_speed = m.power = m.energy = [0.0] * len(names)
        m.energy_total = 0.0
        return m
    send("AUV_NAV", nav(0))
    send("AUV_NAV", nav(1, depth=math.nan))
    send("AUV_REFERENCE", reference(0))
    send("AUV_REFERENCE", reference(0, run_id=OTHER))
    send("AUV_THRUSTER_STATE", thrusters(["a", "b"]))
    send("AUV_THRUSTER_STATE", thrusters(["a"]))
    assert [ch for ch, _ in node.recorder.got] == ["AUV_NAV", "AUV_REFERENCE", "AUV_THRUSTER_STATE"]
    assert node.participant.counters.invalid == 3


class FakePort:
    def __init__(self) -> None:
        self.lines: list[bytes] = []

    def write(self, data: bytes) -> int:
        self.lines.append(data)
        return len(data)

    def close(self) -> None:
        pass


def command(run_id: int, value: float) -> thruster_command_t:
    m = thruster_command_t()
    m.utime, m.seq, m.run_id, m.num_thrusters, m.names, m.command = 0, 0, run_id, 1, ["sway_fore"], [value]
    return m


def test_the_thruster_serial_link_drops_commands_of_another_run():
    from links.servo import ServoBridgeCore
    from links.thruster_serial.node import ThrusterSerialNode
    node = ThrusterSerialNode("thruster_serial", BusConfig("memq://", run_id=RUN),
                              ServoBridgeCore({"sway_fore": 1}), FakePort(), "fake")
    for m in (command(RUN, 0.5), command(OTHER, -1.0)):
        node.lc.publish("AUV_THRUSTER_CMD", m.encode())
        while node.lc.handle_timeout(0) > 0:
            pass
    assert node.core.commands["sway_fore"] == 0.5  # the other run's -1 did not replace it
    assert node.foreign == 1 and node.core.counters.invalid == 1 and node.core.counters.accepted == 1


def test_the_thruster_serial_link_adopts_the_run_id_of_the_first_run_info():
    from auv import run_info_t
    from links.servo import ServoBridgeCore
    from links.thruster_serial.node import ThrusterSerialNode
    node = ThrusterSerialNode("thruster_serial", BusConfig("memq://"), ServoBridgeCore({"sway_fore": 1}), FakePort(),
                              "fake")
    info = run_info_t()
    info.run_id, info.scenario, info.num_participants, info.participants = RUN, "x", 0, []
    for channel, m in (("AUVSIM_RUN", info), ("AUV_THRUSTER_CMD", command(OTHER, -1.0))):
        node.lc.publish(channel, m.encode())
        while node.lc.handle_timeout(0) > 0:
            pass
    assert node.run_id == RUN and node.foreign == 1 and node.core.commands["sway_fore"] == 0.0
