"""The lockstep participant's handling of the run id, of SIM_CLOCK seq jumps and of the start-up
handshake (auvbus.participant.LockstepParticipant), on LCM's in-process `memq://` bus: no network."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from auv import heartbeat_t, run_info_t, sim_ack_t, sim_clock_t
from auvbus import cli, participant
from auvbus.channels import AUV_HEARTBEAT, AUVSIM_RUN, SIM_ACK, BusConfig
from auvbus.participant import Latched, LockstepParticipant

RUN = 0x1234_5678_9ABC_DEF0   # this run's id
OTHER = 0x0FED_CBA9_8765_4321  # another run's
PERIOD_US = 50_000


def clock(seq: int, run_id: int = RUN, mode: int = sim_clock_t.MODE_LOCKSTEP, honours: bool = True,
          final: bool = False, factor: float = 0.0) -> sim_clock_t:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us = seq * PERIOD_US, seq, run_id, PERIOD_US
    c.mode, c.realtime_factor, c.final_tick, c.honours_next_seq = mode, factor, final, honours
    return c


class Harness:
    """A participant on memq:// with the ticks it handled and the acks and heartbeats it sent."""

    def __init__(self, run_id: int = RUN, answer_next=None) -> None:
        self.ticks: list[int] = []
        self.acks: list[sim_ack_t] = []
        self.heartbeats: list[heartbeat_t] = []

        def on_tick(c: sim_clock_t) -> None:
            self.ticks.append(c.seq)
            if answer_next is not None:
                self.p.answer_next(answer_next(c.seq))

        self.p = LockstepParticipant("probe", BusConfig("memq://", run_id=run_id), on_tick)
        self.p.lc.subscribe(SIM_ACK, lambda _c, d: self.acks.append(sim_ack_t.decode(d)))
        self.p.lc.subscribe(AUV_HEARTBEAT, lambda _c, d: self._heartbeat(d))

    def _heartbeat(self, data: bytes) -> None:
        hb = heartbeat_t.decode(data)
        if hb.name == "probe":
            self.heartbeats.append(hb)

    def send(self, channel: str, msg) -> None:
        """Publishes on the participant's bus and lets it handle everything queued."""
        self.p.lc.publish(channel, msg.encode())
        self.pump()

    def pump(self) -> None:
        while self.p.lc.handle_timeout(0) > 0:
            pass


def test_acks_carry_the_run_id():
    h = Harness()
    h.send("SIM_CLOCK", clock(0))
    assert h.ticks == [0]
    assert [(a.seq, a.run_id) for a in h.acks] == [(0, RUN)]


def test_a_clock_of_another_run_is_ignored_and_counted_invalid():
    h = Harness()
    h.send("SIM_CLOCK", clock(0))
    h.send("SIM_CLOCK", clock(1, run_id=OTHER))
    assert h.ticks == [0]
    assert h.p.counters.invalid == 1
    assert [a.seq for a in h.acks] == [0]
    h.send("SIM_CLOCK", clock(1))  # the run's own tick 1 still comes through
    assert h.ticks == [0, 1]


def test_a_clock_of_another_run_is_ignored_before_the_first_tick():
    h = Harness()
    h.send("SIM_CLOCK", clock(0, run_id=OTHER))
    assert h.ticks == [] and h.p.counters.invalid == 1 and not h.acks


def test_a_participant_without_a_run_id_adopts_that_of_the_first_run_info():
    h = Harness(run_id=0)
    info = run_info_t()
    info.run_id, info.scenario, info.participants, info.num_participants = RUN, "x.yaml", ["probe"], 1
    h.send(AUVSIM_RUN, info)
    assert h.p.run_id == RUN
    info.run_id = OTHER  # a later announcement (another run's) changes nothing: the first one heard wins
    h.send(AUVSIM_RUN, info)
    assert h.p.run_id == RUN
    h.send("SIM_CLOCK", clock(0, run_id=OTHER))
    assert h.ticks == []
    h.send("SIM_CLOCK", clock(0))
    assert h.ticks == [0] and h.acks[-1].run_id == RUN


def test_a_participant_without_a_run_id_adopts_that_of_the_first_clock():
    h = Harness(run_id=0)
    h.send("SIM_CLOCK", clock(0))
    assert h.p.run_id == RUN and h.acks[-1].run_id == RUN
    h.send("SIM_CLOCK", clock(1, run_id=OTHER))
    assert h.ticks == [0] and h.p.counters.invalid == 1


def test_a_participant_with_a_run_id_ignores_run_info_of_another():
    h = Harness()
    info = run_info_t()
    info.run_id, info.scenario, info.num_participants, info.participants = OTHER, "x.yaml", 0, []
    h.send(AUVSIM_RUN, info)
    assert h.p.run_id == RUN


def test_an_untagged_clock_is_refused():
    h = Harness()
    h.send("SIM_CLOCK", clock(0, run_id=0))
    assert h.ticks == [] and h.p.counters.invalid == 1


def test_an_untagged_reference_is_refused():
    """The autopilot's references go through a Latched that checks the run id (autopilot/node.py)."""
    p = Harness().p
    latched = Latched(accept=lambda m: p.accepts_run_id(m.run_id))

    class Msg:
        def __init__(self, utime, run_id):
            self.utime, self.run_id = utime, run_id
    good = Msg(0, RUN)
    latched.offer(good)
    latched.offer(Msg(1, 0))
    assert latched.at(10) is good


def test_a_forged_future_seq_does_not_stall_the_participant():
    """Issue 14 item 17: one SIM_CLOCK with a far seq made every participant ignore the real ticks after it."""
    h = Harness()
    for k in range(3):
        h.send("SIM_CLOCK", clock(k))
    h.send("SIM_CLOCK", clock(10**9))
    assert h.ticks == [0, 1, 2]
    assert h.p.counters.invalid == 1
    h.send("SIM_CLOCK", clock(3))
    assert h.ticks == [0, 1, 2, 3]
    assert [a.seq for a in h.acks] == [0, 1, 2, 3]


def test_ticks_up_to_the_acked_next_seq_may_come_but_none_beyond():
    """With next_seq 20 the plant does not wait for us until tick 20: clocks in between may be
    lost (we are not awaited on them), so tick 15 after tick 0 is taken, 21 is not."""
    h = Harness(answer_next=lambda seq: 20)
    h.send("SIM_CLOCK", clock(0))
    assert h.acks[-1].next_seq == 20
    h.send("SIM_CLOCK", clock(21))
    assert h.ticks == [0] and h.p.counters.invalid == 1
    h.send("SIM_CLOCK", clock(15))
    assert h.ticks == [0, 15]
    assert [a.seq for a in h.acks] == [0]  # not awaited on 15: no ack


def test_a_plant_that_waits_for_every_tick_cannot_skip_one():
    h = Harness(answer_next=lambda seq: 20)
    h.send("SIM_CLOCK", clock(0, honours=False))
    h.send("SIM_CLOCK", clock(2, honours=False))
    assert h.ticks == [0] and h.p.counters.invalid == 1
    h.send("SIM_CLOCK", clock(1, honours=False))
    assert h.ticks == [0, 1]


def test_a_resent_tick_gets_its_ack_again_and_is_not_handled_twice():
    h = Harness()
    h.send("SIM_CLOCK", clock(0))
    h.send("SIM_CLOCK", clock(0))
    assert h.ticks == [0]
    assert [a.seq for a in h.acks] == [0, 0]
    assert h.p.counters.invalid == 0


def test_real_time_seq_jumps_are_bounded_by_wall_time():
    """Real time at factor 1, 50 ms ticks: within the first wall second after a tick the plant can
    be at most (elapsed + 1 s slack) / 50 ms ticks further, about 21; 10^6 ticks on is forged."""
    h = Harness()
    rt = dict(mode=sim_clock_t.MODE_REALTIME, factor=1.0)
    h.send("SIM_CLOCK", clock(0, **rt))
    h.send("SIM_CLOCK", clock(10**6, **rt))
    assert h.ticks == [0] and h.p.counters.invalid == 1
    h.send("SIM_CLOCK", clock(3, **rt))  # two lost clocks: fine
    assert h.ticks == [0, 3]
    assert not h.acks  # no acks in real time


def test_the_clock_mode_does_not_change_during_a_run():
    h = Harness()
    h.send("SIM_CLOCK", clock(0))
    h.send("SIM_CLOCK", clock(1, mode=sim_clock_t.MODE_REALTIME, factor=1.0))
    assert h.ticks == [0] and h.p.counters.invalid == 1


def plant_heartbeat(state: int) -> heartbeat_t:
    hb = heartbeat_t()
    hb.utime, hb.name, hb.pid, hb.state, hb.status_text = -1, "plant", 1, state, "waiting"
    return hb


def test_a_starting_plant_heartbeat_is_answered_at_once_and_rate_limited():
    h = Harness()
    h.send(AUV_HEARTBEAT, plant_heartbeat(heartbeat_t.STATE_STARTING))
    assert [hb.state for hb in h.heartbeats] == [heartbeat_t.STATE_STARTING]
    h.send(AUV_HEARTBEAT, plant_heartbeat(heartbeat_t.STATE_STARTING))  # within 0.1 s: no second answer
    assert len(h.heartbeats) == 1
    time.sleep(participant.STARTING_REPLY_MIN_S + 0.02)
    h.send(AUV_HEARTBEAT, plant_heartbeat(heartbeat_t.STATE_STARTING))
    assert len(h.heartbeats) == 2
    time.sleep(participant.STARTING_REPLY_MIN_S + 0.02)
    h.send(AUV_HEARTBEAT, plant_heartbeat(heartbeat_t.STATE_RUNNING))  # a running plant needs no answer
    assert len(h.heartbeats) == 2


def test_run_id_option_defaults_to_the_environment(monkeypatch):
    parser = cli.participant_parser("p", "d", "probe", "c")
    monkeypatch.setenv("AUVSIM_RUN_ID", str(RUN))
    parser = cli.participant_parser("p", "d", "probe", "c")
    assert cli.bus_config(parser.parse_args(["--config", "x"])).run_id == RUN
    assert cli.bus_config(parser.parse_args(["--config", "x", "--run-id", "7"])).run_id == 7
    monkeypatch.delenv("AUVSIM_RUN_ID")
    parser = cli.participant_parser("p", "d", "probe", "c")
    assert cli.bus_config(parser.parse_args(["--config", "x"])).run_id == 0


@pytest.mark.integration  # an interpreter of its own reads the environment
@pytest.mark.parametrize("value", ["0", "-3", "abc", str(2**63)])
def test_a_bad_run_id_in_the_environment_is_refused_naming_it(value):
    code = "from auvbus.cli import participant_parser; participant_parser('p', 'd', 'n', 'c').parse_args(['--config', 'x'])"
    r = subprocess.run([sys.executable, "-c", code], env={**__import__("os").environ, "AUVSIM_RUN_ID": value},
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "AUVSIM_RUN_ID" in r.stderr and repr(value) in r.stderr


@pytest.mark.parametrize("field,value", [("mode", 5), ("seq", -2), ("utime", -1), ("control_period_us", -50_000),
                                         ("realtime_factor", float("nan")), ("realtime_factor", float("inf"))])
def test_a_clock_with_a_value_out_of_range_is_ignored_and_counted(field, value):
    h = Harness()
    c = clock(0)
    setattr(c, field, value)
    h.send("SIM_CLOCK", c)
    assert h.ticks == [] and h.p.counters.invalid == 1
    h.send("SIM_CLOCK", clock(0))
    assert h.ticks == [0]
