"""`LockstepParticipant`, the loop every Python process runs on the plant's clock, with its
heartbeats, and `Latched`, the input latch of a tick handler.

A participant handles each SIM_CLOCK tick once: it runs its tick handler (which publishes the
process's outputs for that tick), then publishes SIM_ACK. Because a process's messages leave its
socket in order, its outputs reach everyone before its ack reaches the plant, so the plant's
next tick comes after them: the run is deterministic. Inputs from other participants carry a
utime; a handler must use only inputs stamped before the current tick (see `Latched`).

A handler that knows it has nothing to publish until a later tick says so (`answer_next`): the
ack carries that tick as next_seq, and neither the plant waits for it nor does it ack in
between. A handler can also end the run (`end_run`): the plant makes the next tick the final one.

On a udpm:// bus the process reads its socket in its own thread (auvbus.udpm.GroupBus, as
`self.lc`), and is woken only for what it reads: a kernel filter on it (auvbus.socket_filter)
passes the channels it subscribed to and, while its last ack skips ticks, only the SIM_CLOCKs it
answers.

Without a simulation clock (a real vehicle, or a plant of your own that publishes only AUV_NAV,
in real time) a participant started with `--tick-on nav` takes every AUV_NAV newer than the last
as a tick: a real-time clock stamped with the navigation's utime, handled after the process's
own AUV_NAV handlers have seen that message.

Run id (auvbus.runid): a process gets it from `--run-id` (default: the environment's AUVSIM_RUN_ID, which the launcher sets);
one started without it adopts the run id of the first AUVSIM_RUN or SIM_CLOCK it hears. A
SIM_CLOCK of another run id, or one whose seq the plant cannot have sent (see
`LockstepParticipant.clock_verdict`), is ignored and counted in the heartbeat's
messages_invalid; so is run id 0 ("untagged": a sender that does not carry the run id).
"""
from __future__ import annotations

import math
import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import Callable, Generic, Optional, TypeVar

import lcm

from auv import heartbeat_t, nav_t, run_info_t, sim_ack_t, sim_clock_t

from .channels import AUV_HEARTBEAT, AUV_NAV, AUVSIM_RUN, SIM_ACK, SIM_CLOCK, BusConfig
from .runid import RUN_ID_MAX, run_id_accepted
from .socket_filter import ClockGate
from .udpm import GroupBus, parse_udpm

STARTING_REPLY_MIN_S = 0.1     # answers to a STARTING plant heartbeat: at most one per this wall time
# Real time: the plant sends one tick per control period of wall time (divided by the factor) and
# catches up at once after a late one; a seq further ahead than that, plus this much wall time of
# slack, did not come from it (docs/bus.md, *Seq policy*: a hand-started plant may be late; nothing legitimately
# skips more).
REALTIME_SEQ_SLACK_S = 1.0

# Messages one subscription may hold unhandled before LCM discards more (LCM's default is 30).
# A lockstep participant lags the plant by at most the ticks it skips (next_seq: up to 1 s of
# ticks), and 30 queued clocks were too few for that: they were dropped, and the plant waited
# 1 s to send the tick again.
QUEUE_CAPACITY = 10_000

T = TypeVar("T")


class Latched(Generic[T]):
    """Keeps the newest message stamped strictly before the current tick.

    `offer` stores incoming messages; `at(utime)` returns the newest one whose utime is earlier
    than `utime`, so a value published by another participant during tick k is used from tick
    k+1 on, whatever the arrival order within tick k. With `accept`, a message it refuses when its
    tick comes (another run's, say: the run id is known by then) is dropped, `reject` is told, and
    the newest accepted one stays current.
    """

    def __init__(self, accept: Optional[Callable[[T], bool]] = None,
                 reject: Optional[Callable[[T], None]] = None) -> None:
        self._pending: list[T] = []
        self._current: Optional[T] = None
        self._accept = accept
        self._reject = reject

    def offer(self, msg: T) -> None:
        self._pending.append(msg)

    def at(self, utime: int) -> Optional[T]:
        keep = []
        for m in self._pending:
            if m.utime < utime:  # type: ignore[attr-defined]
                if self._accept is not None and not self._accept(m):
                    if self._reject is not None:
                        self._reject(m)
                    continue
                if self._current is None or m.utime >= self._current.utime:  # type: ignore[attr-defined]
                    self._current = m
            else:
                keep.append(m)
        self._pending = keep
        return self._current


class InterruptedWait:
    """`lc.handle_timeout` that survives signals: a signal during the wait makes LCM's select fail
    (EINTR, raised as OSError) and the caller's loop then sees its stop flag. Only an error that
    repeats more than `max_failures` times in a row without a stop is re-raised."""

    def __init__(self, lc: "lcm.LCM", max_failures: int = 3) -> None:
        self.lc = lc
        self.max_failures = max_failures
        self._failures = 0

    def handle(self, timeout_ms: int) -> bool:
        """True when the wait ended normally, False when a signal interrupted it."""
        try:
            self.lc.handle_timeout(timeout_ms)
        except OSError:
            self._failures += 1
            if self._failures > self.max_failures:
                raise
            return False
        self._failures = 0
        return True


def heartbeat_msg(name: str, utime: int, state: int, status_text: str, received: int, dropped: int,
                  invalid: int) -> heartbeat_t:
    """An AUV_HEARTBEAT of this process (pid filled in)."""
    hb = heartbeat_t()
    hb.utime, hb.name, hb.pid, hb.state, hb.status_text = utime, name, os.getpid(), state, status_text
    hb.messages_received, hb.messages_dropped, hb.messages_invalid = received, dropped, invalid
    return hb


@dataclass
class Counters:
    received: int = 0
    dropped: int = 0   # failed to decode
    invalid: int = 0   # decoded but rejected by the handler


class LockstepParticipant:
    """Runs a process on the plant's clock, with heartbeats, decode-error counting and the run id."""

    def __init__(self, name: str, bus: BusConfig, on_tick: Callable[[sim_clock_t], None],
                 plant_silence_timeout_s: float = 30.0) -> None:
        self.name = name
        self.bus = bus
        self._gated = False  # SIM_CLOCKs it does not answer are filtered out (a plant heartbeat says it is alive)
        url = bus.lcm_url or os.environ.get("LCM_DEFAULT_URL", "")
        # udpm: read in this thread, filtered to what it reads (auvbus.udpm); another provider: LCM.
        self.lc = GroupBus(url) if parse_udpm(url) else lcm.LCM(bus.lcm_url)
        self.on_tick = on_tick
        self.plant_silence_timeout_s = plant_silence_timeout_s
        self.counters = Counters()
        self.run_id = bus.run_id      # 0 until adopted from the first AUVSIM_RUN or SIM_CLOCK
        self.run_id_source = "--run-id" if bus.run_id else ""
        self.last_seq = -1
        self.last_utime = -1
        self.finished = False
        self.status_text = ""
        self.last_invalid_clock = ""  # why the last SIM_CLOCK was ignored (for the log)
        self._answer_next: Optional[int] = None  # set by the handler for the tick being handled
        self._end_run = False
        self._last_ack: Optional[sim_ack_t] = None  # its next_seq: the next tick the plant waits for
        self._skipping = False       # the plant honours next_seq (lockstep clock says so)
        self._mode: Optional[int] = None  # the clock mode of the first tick handled: it does not change
        self._stop = False
        self._last_heartbeat = 0.0
        self._last_starting_reply = -math.inf
        self._last_tick_wall = time.monotonic()
        self._last_clock_wall = time.monotonic()
        self._nav_handlers: list[Callable] = []  # tick_on nav: the process's own AUV_NAV handlers
        if bus.tick_on == "nav":
            self.lc.subscribe(bus.channel(AUV_NAV), self._on_nav_tick_raw).set_queue_capacity(QUEUE_CAPACITY)
        else:
            self.lc.subscribe(bus.channel(SIM_CLOCK), self._on_clock_raw).set_queue_capacity(QUEUE_CAPACITY)
        self.subscribe(AUV_HEARTBEAT, heartbeat_t, self._on_heartbeat)
        if not self.run_id:
            self.subscribe(AUVSIM_RUN, run_info_t, self._on_run_info)

    def subscribe(self, channel: str, msg_type, handler: Callable) -> None:
        """Subscribes `handler(msg)` to a prefixed channel; undecodable messages are counted."""
        if channel == AUV_NAV and self.bus.tick_on == "nav":
            self._nav_handlers.append(handler)  # called by the ticking subscription, before the tick
            return

        def raw(_ch: str, data: bytes) -> None:
            msg = self._decode(msg_type, data)
            if msg is not None:
                handler(msg)
        self.lc.subscribe(self.bus.channel(channel), raw).set_queue_capacity(QUEUE_CAPACITY)

    def _update_filter(self) -> None:
        """Of SIM_CLOCK the socket passes, while the plant honours next_seq and the last ack skips
        ticks, only the ticks it answers (ClockGate); its other channels pass as subscribed."""
        if not isinstance(self.lc, GroupBus):
            return
        gate = None
        ack = self._last_ack
        if self._skipping and ack is not None and ack.next_seq > ack.seq + 1 and self.bus.tick_on != "nav":
            gate = ClockGate(self.bus.channel(SIM_CLOCK), self.run_id, ack.seq, ack.next_seq)
        self._gated = self.lc.set_clock_gate(gate) and gate is not None

    def _decode(self, msg_type, data: bytes):
        """The decoded message, counted as received; None (counted as dropped) if it does not decode."""
        self.counters.received += 1
        try:
            return msg_type.decode(data)
        except Exception:  # noqa: BLE001 - any decode failure is a dropped message
            self.counters.dropped += 1
            return None

    def publish(self, channel: str, msg) -> None:
        self.lc.publish(self.bus.channel(channel), msg.encode())

    # -- run id
    def adopt_run_id(self, run_id: int, source: str) -> None:
        """Takes `run_id` as the run's, if none is known yet (the first AUVSIM_RUN or SIM_CLOCK heard)."""
        if not self.run_id and 0 < run_id <= RUN_ID_MAX:
            self.run_id, self.run_id_source = run_id, source
            print(f"{self.name}: run id {run_id} (from the first {source} heard)", file=sys.stderr)

    def accepts_run_id(self, run_id: int) -> bool:
        """Whether a message stamped `run_id` is of this run (see `run_id_accepted`)."""
        return run_id_accepted(self.run_id, run_id)

    def _on_run_info(self, info: run_info_t) -> None:
        self.adopt_run_id(int(info.run_id), AUVSIM_RUN)

    # -- the handshake
    def _on_heartbeat(self, hb: heartbeat_t) -> None:
        """A plant waiting for its participants' heartbeats before tick 0 (state STARTING): answer at once,
        at most once per STARTING_REPLY_MIN_S."""
        if hb.name == "plant" and self._gated:
            self._last_clock_wall = time.monotonic()  # the plant goes on; its clocks are filtered out
        if hb.name != "plant" or hb.state != heartbeat_t.STATE_STARTING or self.finished:
            return
        now = time.monotonic()
        if now - self._last_starting_reply >= STARTING_REPLY_MIN_S:
            self._last_starting_reply = now
            self.heartbeat(heartbeat_t.STATE_STARTING if self.last_seq < 0 else heartbeat_t.STATE_RUNNING)

    def answer_next(self, seq: int) -> None:
        """From the tick handler: the next tick this participant has something to do in (the plant
        waits for it only from `seq` on, and on the final tick). On a udpm bus the ticks in between
        do not reach it (its socket filter drops them); on another (memq) it sees them unawaited."""
        self._answer_next = seq

    def awaited(self, seq: int) -> bool:
        """Whether the plant waits for this participant's ack of tick `seq` (always outside lockstep,
        with a plant that does not honour next_seq, and before any `answer_next`). A handler that
        skips ticks publishes only on awaited ones."""
        return not self._skipping or self._last_ack is None or seq >= self._last_ack.next_seq

    def end_run(self) -> None:
        """From the tick handler: end the run after this tick (the plant makes the next one final)."""
        self._end_run = True

    def _on_nav_tick_raw(self, _ch: str, data: bytes) -> None:
        nav = self._decode(nav_t, data)
        if nav is None:
            return
        for handler in self._nav_handlers:
            handler(nav)
        if nav.utime <= self.last_utime:
            return  # not newer: no tick
        clock = sim_clock_t()
        clock.utime, clock.seq, clock.run_id = nav.utime, self.last_seq + 1, self.run_id
        clock.mode, clock.realtime_factor = sim_clock_t.MODE_REALTIME, 1.0
        self._last_clock_wall = time.monotonic()
        self._tick(clock)

    def _on_clock_raw(self, _ch: str, data: bytes) -> None:
        clock = self._decode(sim_clock_t, data)
        if clock is not None:
            self._on_clock(clock)

    def clock_verdict(self, clock: sim_clock_t) -> str:
        """What a SIM_CLOCK is to this participant: "tick" (a new tick: handle it), "resend" (the tick
        of its last ack again: the ack was lost), "old" (a tick already handled, sent again for someone
        else: nothing to do) or, for one it ignores and counts as invalid, the reason.

        Ticks only go forward, and never further than the plant can have gone: in lockstep the plant
        cannot send a tick past the one our last ack named as the next we answer (`next_seq`, or seq + 1
        when the plant waits for every tick), so it may skip the ticks in between (clocks of ticks we
        were not awaited on, lost on the way) but not go beyond; before our first ack any seq is taken
        (we cannot know where the plant is). In real time the plant sends one tick per control period
        of wall time (divided by the factor) and catches up after a late one: a seq further ahead than
        the wall time since our last tick allows, plus REALTIME_SEQ_SLACK_S, is refused. A clock of
        the run's id is trusted otherwise (LCM has no authentication: docs/bus.md, *Run id*)."""
        if not self.accepts_run_id(clock.run_id):
            return f"run id {clock.run_id}, not this run's {self.run_id}"
        if clock.mode not in (sim_clock_t.MODE_LOCKSTEP, sim_clock_t.MODE_REALTIME):
            return f"unknown mode {clock.mode}"
        if clock.seq < 0 or clock.utime < 0 or clock.control_period_us < 0 or not (
                math.isfinite(clock.realtime_factor) and clock.realtime_factor >= 0.0):
            return "a negative seq, utime or control period, or a realtime factor that is NaN, infinite or negative"
        if self._mode is not None and clock.mode != self._mode:
            return f"mode {clock.mode} after ticks of mode {self._mode}"
        if clock.seq <= self.last_seq:
            if (clock.mode == sim_clock_t.MODE_LOCKSTEP and self._last_ack is not None
                    and clock.seq == self._last_ack.seq):
                return "resend"
            return "old"
        if self.last_seq < 0:
            return "tick"
        if clock.mode == sim_clock_t.MODE_LOCKSTEP:
            if self._last_ack is None:
                return "tick"
            bound = self._last_ack.next_seq if self._skipping else self._last_ack.seq + 1
            if clock.seq > bound:
                return f"seq {clock.seq} past tick {bound}, which the plant waits for this participant's ack of"
            return "tick"
        if clock.control_period_us > 0 and clock.realtime_factor > 0.0:
            wall_s = time.monotonic() - self._last_tick_wall + REALTIME_SEQ_SLACK_S
            bound = self.last_seq + 1 + math.ceil(wall_s * clock.realtime_factor * 1e6 / clock.control_period_us)
            if clock.seq > bound:
                return f"seq {clock.seq} ahead of what real time allows (at most {bound})"
        return "tick"

    def _on_clock(self, clock: sim_clock_t) -> None:
        verdict = self.clock_verdict(clock)
        if verdict == "tick":
            self._last_clock_wall = time.monotonic()
            if clock.run_id:
                self.adopt_run_id(int(clock.run_id), SIM_CLOCK)
            self._tick(clock)
        elif verdict == "resend":
            self._last_clock_wall = time.monotonic()
            self.publish(SIM_ACK, self._last_ack)  # the plant sent the tick again: our ack was lost
        elif verdict == "old":
            self._last_clock_wall = time.monotonic()
        else:
            self.counters.invalid += 1
            if self.last_invalid_clock != verdict and self.counters.invalid <= 10:
                print(f"{self.name}: SIM_CLOCK ignored: {verdict}", file=sys.stderr)
            self.last_invalid_clock = verdict

    def _tick(self, clock: sim_clock_t) -> None:
        lockstep = clock.mode == sim_clock_t.MODE_LOCKSTEP
        self._mode = clock.mode
        self._skipping = lockstep and clock.honours_next_seq
        self._last_tick_wall = time.monotonic()
        self.last_seq = clock.seq
        self.last_utime = clock.utime
        self._answer_next = None
        self.on_tick(clock)
        if clock.final_tick:
            self.finished = True
        if lockstep and (self.awaited(clock.seq) or clock.final_tick):  # the plant waits for us
            previous = self._last_ack
            self._last_ack = self._ack(clock, max(self._answer_next or 0, clock.seq + 1))
            if self._last_ack.next_seq > clock.seq + 1 or (
                    previous is not None and previous.next_seq > previous.seq + 1):
                self._update_filter()  # the ticks it skips from now on, or no longer

    def _ack(self, clock: sim_clock_t, next_seq: int) -> sim_ack_t:
        ack = sim_ack_t()
        ack.utime = clock.utime
        ack.seq = clock.seq
        ack.participant = self.name
        ack.run_id = self.run_id
        ack.next_seq = next_seq
        ack.end_run, self._end_run = self._end_run, False  # asked once, on the tick that asks
        self.publish(SIM_ACK, ack)
        return ack

    def heartbeat(self, state: int) -> None:
        c = self.counters
        self.publish(AUV_HEARTBEAT, heartbeat_msg(self.name, self.last_utime, state, self.status_text, c.received,
                                                  c.dropped, c.invalid))
        self._last_heartbeat = time.monotonic()

    def run(self) -> int:
        """Handles ticks until the final tick (exit 0), SIGTERM/SIGINT (exit 0), or plant silence (exit 3)."""
        def stop(_sig, _frm) -> None:
            self._stop = True
        signal.signal(signal.SIGTERM, stop)
        signal.signal(signal.SIGINT, stop)
        self._last_clock_wall = time.monotonic()
        self.heartbeat(heartbeat_t.STATE_STARTING)
        wait = InterruptedWait(self.lc)
        while not self.finished and not self._stop:
            if not wait.handle(200):
                continue
            now = time.monotonic()
            if now - self._last_heartbeat >= 1.0:
                self.heartbeat(heartbeat_t.STATE_RUNNING)
            if now - self._last_clock_wall > self.plant_silence_timeout_s:
                what = "AUV_NAV" if self.bus.tick_on == "nav" else "SIM_CLOCK"
                self.status_text = f"no {what} for {self.plant_silence_timeout_s:.0f} s"
                if self.last_invalid_clock:
                    self.status_text += f" of this run (the last one ignored: {self.last_invalid_clock})"
                print(f"{self.name}: {self.status_text}; giving up", file=sys.stderr)
                self.heartbeat(heartbeat_t.STATE_FAULT)
                return 3
        self.heartbeat(heartbeat_t.STATE_DONE)
        return 0
