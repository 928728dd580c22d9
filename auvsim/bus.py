"""Shared bus helpers for the Python processes: channel names, the default LCM URL, and
`LockstepParticipant`, the loop every Python process runs on the plant's clock.

A participant handles each SIM_CLOCK tick once: it runs its tick handler (which publishes the
process's outputs for that tick), then publishes SIM_ACK. Because a process's messages leave its
socket in order, its outputs reach everyone before its ack reaches the plant, so the plant's
next tick comes after them: the run is deterministic. Inputs from other participants carry a
utime; a handler must use only inputs stamped before the current tick (see `Latched`).

A handler that knows it has nothing to publish until a later tick says so (`answer_next`): the
ack carries that tick as next_seq, and neither the plant waits for it nor does it ack in
between. A handler can also end the run (`end_run`): the plant makes the next tick the final one.

Without a simulation clock (a real vehicle, or a plant of your own that publishes only AUV_NAV,
in real time) a participant started with `--tick-on nav` takes every AUV_NAV newer than the last
as a tick: a real-time clock stamped with the navigation's utime, handled after the process's
own AUV_NAV handlers have seen that message.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import Callable, Generic, Optional, TypeVar

import lcm

from auv import heartbeat_t, nav_t, sim_ack_t, sim_clock_t

# TTL 0: nothing leaves the host. A 4 MiB receive buffer absorbs bursts outside lockstep (the
# kernel caps it at net.core.rmem_max).
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

# Channel names (fixed per type; a run may prefix them all).
SIM_CLOCK = "SIM_CLOCK"
SIM_ACK = "SIM_ACK"
AUV_STATE = "AUV_STATE"
AUV_NAV = "AUV_NAV"
AUV_THRUSTER_CMD = "AUV_THRUSTER_CMD"
AUV_THRUSTER_STATE = "AUV_THRUSTER_STATE"
AUV_REFERENCE = "AUV_REFERENCE"
AUV_AUTOPILOT_STATUS = "AUV_AUTOPILOT_STATUS"
AUV_MISSION_PLAN = "AUV_MISSION_PLAN"
AUV_MISSION_STATUS = "AUV_MISSION_STATUS"
AUV_POI_DETECTION = "AUV_POI_DETECTION"
AUV_HEARTBEAT = "AUV_HEARTBEAT"

# Messages one subscription may hold unhandled before LCM discards more (LCM's default is 30).
# A lockstep participant lags the plant by at most the ticks it skips (next_seq: up to 1 s of
# ticks), and 30 queued clocks were too few for that: they were dropped, and the plant waited
# 1 s to send the tick again.
QUEUE_CAPACITY = 10_000

T = TypeVar("T")


@dataclass
class BusConfig:
    """The bus part of every process's config."""
    lcm_url: str = DEFAULT_LCM_URL
    channel_prefix: str = ""
    tick_on: str = "sim_clock"  # "sim_clock" (the plant's SIM_CLOCK) or "nav" (each new AUV_NAV)

    def channel(self, name: str) -> str:
        return self.channel_prefix + name


class Latched(Generic[T]):
    """Keeps the newest message stamped strictly before the current tick.

    `offer` stores incoming messages; `at(utime)` returns the newest one whose utime is earlier
    than `utime`, so a value published by another participant during tick k is used from tick
    k+1 on, whatever the arrival order within tick k.
    """

    def __init__(self) -> None:
        self._pending: list[T] = []
        self._current: Optional[T] = None

    def offer(self, msg: T) -> None:
        self._pending.append(msg)

    def at(self, utime: int) -> Optional[T]:
        keep = []
        for m in self._pending:
            if m.utime < utime:  # type: ignore[attr-defined]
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
    """Runs a process on the plant's clock, with heartbeats and decode-error counting."""

    def __init__(self, name: str, bus: BusConfig, on_tick: Callable[[sim_clock_t], None],
                 plant_silence_timeout_s: float = 30.0) -> None:
        self.name = name
        self.bus = bus
        self.lc = lcm.LCM(bus.lcm_url)
        self.on_tick = on_tick
        self.plant_silence_timeout_s = plant_silence_timeout_s
        self.counters = Counters()
        self.last_seq = -1
        self.last_utime = -1
        self.finished = False
        self.status_text = ""
        self._answer_next: Optional[int] = None  # set by the handler for the tick being handled
        self._end_run = False
        self._last_ack: Optional[sim_ack_t] = None  # its next_seq: the next tick the plant waits for
        self._skipping = False       # the plant honours next_seq (lockstep clock says so)
        self._stop = False
        self._last_heartbeat = 0.0
        self._nav_handlers: list[Callable] = []  # tick_on nav: the process's own AUV_NAV handlers
        if bus.tick_on == "nav":
            self.lc.subscribe(bus.channel(AUV_NAV), self._on_nav_tick_raw).set_queue_capacity(QUEUE_CAPACITY)
        else:
            self.lc.subscribe(bus.channel(SIM_CLOCK), self._on_clock_raw).set_queue_capacity(QUEUE_CAPACITY)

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

    def answer_next(self, seq: int) -> None:
        """From the tick handler: the next tick this participant has something to do in (it
        still sees every tick; the plant waits for it only from `seq` on, and on the final tick)."""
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
        clock.utime, clock.seq = nav.utime, self.last_seq + 1
        clock.mode, clock.realtime_factor = sim_clock_t.MODE_REALTIME, 1.0
        self._on_clock(clock)

    def _on_clock_raw(self, _ch: str, data: bytes) -> None:
        try:
            clock = sim_clock_t.decode(data)
        except Exception:  # noqa: BLE001
            self.counters.dropped += 1
            return
        self._on_clock(clock)

    def _on_clock(self, clock: sim_clock_t) -> None:
        self._last_clock_wall = time.monotonic()
        lockstep = clock.mode == sim_clock_t.MODE_LOCKSTEP
        self._skipping = lockstep and clock.honours_next_seq
        if clock.seq > self.last_seq:
            self.last_seq = clock.seq
            self.last_utime = clock.utime
            self._answer_next = None
            self.on_tick(clock)
            if clock.final_tick:
                self.finished = True
            if lockstep and (self.awaited(clock.seq) or clock.final_tick):  # the plant waits for us
                self._last_ack = self._ack(clock, max(self._answer_next or 0, clock.seq + 1))
        elif lockstep and self._last_ack is not None and clock.seq == self._last_ack.seq:
            self.publish(SIM_ACK, self._last_ack)  # the plant sent the tick again: our ack was lost

    def _ack(self, clock: sim_clock_t, next_seq: int) -> sim_ack_t:
        ack = sim_ack_t()
        ack.utime = clock.utime
        ack.seq = clock.seq
        ack.participant = self.name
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
                print(f"{self.name}: {self.status_text}; giving up", file=sys.stderr)
                self.heartbeat(heartbeat_t.STATE_FAULT)
                return 3
        self.heartbeat(heartbeat_t.STATE_DONE)
        return 0


def add_bus_arguments(parser, ticks: bool = True) -> None:
    """The bus options every process takes (`--tick-on` only those that tick: participants)."""
    parser.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", DEFAULT_LCM_URL),
                        help="LCM provider URL (default: $LCM_DEFAULT_URL or %(default)s)")
    parser.add_argument("--channel-prefix", default="", help="prefix of every channel name")
    if ticks:
        parser.add_argument("--tick-on", choices=("sim_clock", "nav"), default="sim_clock",
                            help="what makes a tick: the plant's SIM_CLOCK (default), or each new AUV_NAV (real "
                                 "time without a simulation clock: a real vehicle)")


def participant_parser(prog: str, description: str, name: str, config_help: str):
    """The command line every lockstep participant's main starts from: --config (JSON that
    `auvsim run` writes), --name (participant name on SIM_ACK) and the bus options."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--config", required=True, help=config_help)
    parser.add_argument("--name", default=name, help="participant name on SIM_ACK")
    add_bus_arguments(parser)
    return parser


def read_config(path: str) -> dict:
    """A participant's JSON config."""
    with open(path) as f:
        return json.load(f)


def bus_config(args) -> BusConfig:
    """The BusConfig of parsed `add_bus_arguments` options."""
    return BusConfig(args.lcm_url, args.channel_prefix, getattr(args, "tick_on", "sim_clock"))
