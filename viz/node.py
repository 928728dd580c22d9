"""The live recorder on the bus: a lockstep participant ("recorder") that hands every message of
the recorded channels to a `Recorder`, writes the run's `.rrd` and optionally streams to a viewer.

The recorder may be given ready, or as a `RecorderStart`: built in a thread of its own (importing
Rerun takes longer than the rest of the process's start), so the node is on the bus, heartbeats
and acks from its first moment; the messages that come before the recorder is ready are kept in
order and recorded once it is (at the latest when the recording is closed).

Buffered rows are sent once per `flush_period_s` of simulation time, and only after this tick's
SIM_ACK has gone out (the send happens when the next message arrives), so the plant does not
wait for it. After the final tick the node keeps listening until the bus has been quiet for
`drain_quiet_s` (the other participants' outputs for the final tick come after the clock), then
closes the file. SIGTERM/SIGINT close it too.

A message that cannot be the run's own is not recorded, and is counted in the heartbeat's
messages_invalid (docs/bus.md, *Invalid input*): one with a NaN/Inf value or an out-of-range field
(auvbus.eventlog.message_problem), one of another run id, and one whose names differ from those the
first message of its channel carried (the plant's thrusters, the autopilot's DOFs).
"""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Union

from auv import sim_clock_t
from auvbus.channels import BusConfig
from auvbus.participant import LockstepParticipant
from auvbus.eventlog import CHANNEL_TYPES, SHAPE_KEYS, message_problem
from viz import _analytics
from viz.channels import RECORDED_CHANNELS

if TYPE_CHECKING:
    from viz.recording import Recorder

LOOPBACK = "127.0.0.1"
START_SWITCH_INTERVAL_S = 0.0005  # the interpreter's thread switch interval while the recorder is built


class RecorderStart:
    """A Recorder built by `make` in a thread of its own. While it runs, the interpreter switches
    threads every START_SWITCH_INTERVAL_S (rather than every 5 ms), so the node's acks wait at
    most that long for the building thread."""

    def __init__(self, make: Callable[[], "Recorder"]) -> None:
        self._make = make
        self.recorder: Optional["Recorder"] = None
        self.error: Optional[BaseException] = None
        self._interval = sys.getswitchinterval()
        sys.setswitchinterval(START_SWITCH_INTERVAL_S)
        self._thread = threading.Thread(target=self._build, name="recorder-start", daemon=True)
        self._thread.start()

    def _build(self) -> None:
        try:
            self.recorder = self._make()
        except BaseException as e:  # noqa: BLE001 - handed to the node's thread by result()
            self.error = e

    def ready(self) -> bool:
        return not self._thread.is_alive()

    def result(self) -> "Recorder":
        """The recorder (waits for it); the error that stopped its building, raised again."""
        self._thread.join()
        sys.setswitchinterval(self._interval)
        if self.error is not None:
            raise self.error
        return self.recorder


class RecorderNode:
    def __init__(self, recorder: Union["Recorder", RecorderStart], bus: BusConfig, name: str = "recorder", *,
                 flush_period_s: float = 1.0, drain_quiet_s: float = 0.2, drain_max_s: float = 2.0) -> None:
        self._start = recorder if isinstance(recorder, RecorderStart) else None
        self.recorder: Optional["Recorder"] = None if self._start is not None else recorder
        self._early: list[tuple[str, object]] = []  # messages heard before the recorder was ready
        self.participant = LockstepParticipant(name, bus, self.on_tick)
        self.flush_period_us = int(round(flush_period_s * 1e6))
        self.drain_quiet_s = drain_quiet_s
        self.drain_max_s = drain_max_s
        self.ticks = 0
        self.busy_s = 0.0          # wall time spent in the recorder (handlers, flushes, close)
        self.errors = 0
        self._flush_due = False
        self._last_flush_utime: Optional[int] = None
        self._shapes: dict[str, tuple] = {}  # per SHAPE_KEYS channel: the names of its first valid message
        for ch in RECORDED_CHANNELS:
            self.participant.subscribe(ch, CHANNEL_TYPES[ch], self._handler(ch))

    def valid(self, channel: str, msg) -> bool:
        """Whether a message may be recorded (see the module's doc); a refused one is counted invalid."""
        problem = message_problem(channel, msg)
        if problem is None and hasattr(msg, "run_id") and not self.participant.accepts_run_id(msg.run_id):
            problem = f"run id {msg.run_id}"
        if problem is None and channel in SHAPE_KEYS:
            shape = SHAPE_KEYS[channel](msg)
            if self._shapes.setdefault(channel, shape) != shape:
                problem = f"names {list(shape)}, not {list(self._shapes[channel])}"
        if problem is None:
            return True
        self.participant.counters.invalid += 1
        if self.participant.counters.invalid <= 5:
            print(f"recorder: {channel} message not recorded: {problem}", file=sys.stderr)
        return False

    def _ready(self) -> bool:
        """Whether the recorder is there to record into (taking it, and what came before it, when
        its building has just ended)."""
        if self.recorder is None and self._start is not None and self._start.ready():
            self._take()
        return self.recorder is not None

    def _take(self) -> None:
        """The built recorder (waiting for it), then the messages that came before it, in order."""
        self.recorder = self._start.result()
        early, self._early = self._early, []
        for channel, msg in early:
            self._record(channel, msg)

    def _handler(self, channel: str):
        def handle(msg) -> None:
            if not self.valid(channel, msg):
                return
            if not self._ready():
                self._early.append((channel, msg))
                return
            self._record(channel, msg)
        return handle

    def _record(self, channel: str, msg) -> None:
        t0 = time.perf_counter()
        try:
            if self._flush_due:
                self._flush_due = False
                self.recorder.flush()
            self.recorder.on_message(channel, msg)
        except Exception as e:  # noqa: BLE001 - a message we cannot record must not stop the run
            self.errors += 1
            self.participant.counters.invalid += 1
            if self.errors <= 5:
                print(f"recorder: cannot record {channel}: {e!r}", file=sys.stderr)
        self.busy_s += time.perf_counter() - t0

    def on_tick(self, clock: sim_clock_t) -> None:
        self.ticks += 1
        if self._last_flush_utime is None:
            self._last_flush_utime = clock.utime
        elif clock.utime - self._last_flush_utime >= self.flush_period_us:
            self._flush_due = True
            self._last_flush_utime = clock.utime

    def drain(self) -> None:
        """Handles messages until the bus has been quiet for drain_quiet_s (at most drain_max_s)."""
        lc, counters = self.participant.lc, self.participant.counters
        start = last = time.monotonic()
        seen = counters.received
        while True:
            now = time.monotonic()
            if now - last >= self.drain_quiet_s or now - start >= self.drain_max_s:
                return
            try:
                lc.handle_timeout(20)
            except OSError:
                return
            if counters.received != seen:
                seen, last = counters.received, time.monotonic()

    def close(self) -> None:
        t0 = time.perf_counter()
        if self.recorder is None:
            self._take()
        self.recorder.close()
        self.busy_s += time.perf_counter() - t0

    def run(self) -> int:
        rc = 1
        try:
            rc = self.participant.run()
            if self.participant.finished:
                self.drain()
        finally:
            self.close()  # with a RecorderStart still building: waits for it, records what came, closes
        per_tick = 1e6 * self.busy_s / self.ticks if self.ticks else 0.0
        print(f"recorder: {self.ticks} ticks, {sum(self.recorder.messages.values())} messages recorded, "
              f"{per_tick:.0f} us recorder time per tick (flushes and close included), {self.errors} errors",
              file=sys.stderr)
        return rc


def spawn_viewer(port: int, log_path: Optional[Path] = None, timeout_s: float = 10.0) -> str:
    """Starts a native Rerun viewer listening on 127.0.0.1:port (detached: it outlives the run) and
    waits until it listens and stays up; returns the URL an SDK streams to. RuntimeError if it
    cannot start (no display, port taken, ...)."""
    exe = _analytics.rerun_cli()
    if exe is None:
        raise RuntimeError("the rerun viewer binary (package rerun_cli of rerun-sdk) is not installed")
    out = open(log_path, "ab") if log_path is not None else subprocess.DEVNULL
    try:
        proc = subprocess.Popen([str(exe), "--bind", LOOPBACK, "--port", str(port), "--expect-data-soon"],
                                stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True, env=dict(os.environ))
    finally:
        if log_path is not None:
            out.close()
    where = f" (see {log_path})" if log_path is not None else ""
    deadline = time.monotonic() + timeout_s
    while not _listening(port):
        if proc.poll() is not None:
            raise RuntimeError(f"the viewer exited with status {proc.returncode}{where}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"the viewer did not listen on {LOOPBACK}:{port} within {timeout_s:.0f} s{where}")
        time.sleep(0.05)
    time.sleep(0.5)  # a viewer without a display binds its port, then exits
    if proc.poll() is not None:
        raise RuntimeError(f"the viewer exited with status {proc.returncode}{where}")
    return f"rerun+http://{LOOPBACK}:{port}/proxy"


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((LOOPBACK, port)) == 0
