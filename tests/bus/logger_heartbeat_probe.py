"""Starts the bus logger on a private network namespace with a channel prefix, plays a lockstep
plant towards it for a few seconds, stops it with SIGTERM and prints JSON (last stdout line):
every heartbeat it sent (wall time received, state, utime, pid, counters), its acks, its exit
status, the pid it was started with, and what its log holds.

Plan: tick 0 (honours_next_seq), sent again once acked (a lost ack); ticks 1-5 (not awaited
with --ack-every 20); bytes on SIM_CLOCK that do not decode; about 3 s of nothing but
heartbeats; final tick 6; SIGTERM.

usage: python logger_heartbeat_probe.py
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lcm

from auv import heartbeat_t, sim_ack_t, sim_clock_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate

PREFIX = "HB_"
PERIOD_US = 50_000
QUIET_S = 3.2  # wall time with no ticks: only the once-a-second heartbeats come


def clock(seq: int, final: bool = False) -> bytes:
    c = sim_clock_t()
    c.utime, c.seq, c.control_period_us = seq * PERIOD_US, seq, PERIOD_US
    c.mode, c.realtime_factor, c.final_tick, c.honours_next_seq = sim_clock_t.MODE_LOCKSTEP, 0.0, final, True
    return c.encode()


def main() -> int:
    url, how = isolate(DEFAULT_LCM_URL)
    # imported after isolating: they import numpy, whose threads would keep us from making a user namespace
    from auvsim.launcher import bus_logger_binary
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    lc = lcm.LCM(url)
    start = time.monotonic()
    beats: list[dict] = []
    unprefixed: list[str] = []
    acks: list[dict] = []

    def on_beat(_c, data):
        hb = heartbeat_t.decode(data)
        beats.append({"t": time.monotonic() - start, "name": hb.name, "pid": hb.pid, "state": hb.state,
                      "utime": hb.utime, "received": hb.messages_received, "dropped": hb.messages_dropped,
                      "invalid": hb.messages_invalid, "text": hb.status_text})

    def on_ack(_c, data):
        a = sim_ack_t.decode(data)
        acks.append({"seq": a.seq, "next_seq": a.next_seq, "participant": a.participant})

    lc.subscribe(PREFIX + "AUV_HEARTBEAT", on_beat)
    lc.subscribe("AUV_HEARTBEAT", lambda _c, data: unprefixed.append(heartbeat_t.decode(data).name))
    lc.subscribe(PREFIX + "SIM_ACK", on_ack)

    def spin_until(cond, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < deadline:
            lc.handle_timeout(20)
        return cond()

    log_path = Path(tempfile.mkdtemp()) / "bus.lcmlog"
    logger = subprocess.Popen([str(bus_logger_binary()), "--output", str(log_path), "--lcm-url", url,
                               "--channel-prefix", PREFIX], stderr=subprocess.PIPE, text=True)
    result: dict = {"started_pid": logger.pid}
    try:
        if not spin_until(lambda: beats, 10.0):
            raise RuntimeError("no heartbeat from the logger within 10 s")
        lc.publish(PREFIX + "SIM_CLOCK", clock(0))
        spin_until(lambda: len(acks) >= 1, 5.0)
        lc.publish(PREFIX + "SIM_CLOCK", clock(0))  # as a plant does when an ack is late
        spin_until(lambda: len(acks) >= 2, 5.0)
        for seq in range(1, 6):
            lc.publish(PREFIX + "SIM_CLOCK", clock(seq))
        lc.publish(PREFIX + "SIM_CLOCK", b"\x00not a clock")
        quiet_from = time.monotonic() - start
        spin_until(lambda: False, QUIET_S)
        lc.publish(PREFIX + "SIM_CLOCK", clock(6, final=True))
        spin_until(lambda: len(acks) >= 3, 5.0)
        os.kill(logger.pid, signal.SIGTERM)
        spin_until(lambda: logger.poll() is not None and any(b["state"] == heartbeat_t.STATE_DONE for b in beats),
                   10.0)
        spin_until(lambda: False, 0.2)  # anything still on the way
        result.update(quiet_from=quiet_from, quiet_s=QUIET_S)
    finally:
        if logger.poll() is None:
            logger.kill()
        _, err = logger.communicate(timeout=10)
    events, logged_beats = 0, []
    for ev in lcm.EventLog(str(log_path), "r"):
        events += 1
        if ev.channel == PREFIX + "AUV_HEARTBEAT":
            logged_beats.append(heartbeat_t.decode(ev.data).state)
    result.update(exit=logger.returncode, stderr=err, beats=beats, acks=acks, unprefixed=unprefixed,
                  log_events=events, logged_beat_states=logged_beats)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
