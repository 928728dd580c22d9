"""The bus logger announces itself like every process (docs/bus.md, Channels): heartbeat_t on
AUV_HEARTBEAT (with the channel prefix) as "logger" with its pid, STARTING once it records,
RUNNING about once a second, STOPPING and DONE at the end, the newest SIM_CLOCK utime and its
message counters; and it acks a tick sent again (logger_heartbeat_probe.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from auv import heartbeat_t

HERE = Path(__file__).resolve().parent
PERIOD_US = 50_000
STARTING, RUNNING, DONE, STOPPING = (heartbeat_t.STATE_STARTING, heartbeat_t.STATE_RUNNING, heartbeat_t.STATE_DONE,
                                     heartbeat_t.STATE_STOPPING)


@pytest.fixture(scope="module")
def probe():
    out = subprocess.run([sys.executable, str(HERE / "logger_heartbeat_probe.py")], capture_output=True, text=True,
                         check=True, timeout=90).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_heartbeats_name_the_logger_with_its_pid_on_the_prefixed_channel(probe):
    assert probe["exit"] == 0, probe["stderr"]
    beats = probe["beats"]
    assert beats
    assert {(b["name"], b["pid"]) for b in beats} == {("logger", probe["started_pid"])}
    assert probe["unprefixed"] == []


def test_states_starting_running_stopping_done(probe):
    states = [b["state"] for b in probe["beats"]]
    assert states[0] == STARTING and states[-2:] == [STOPPING, DONE], states
    assert set(states[1:-2]) == {RUNNING}, states
    assert probe["beats"][0]["utime"] == -1  # no clock yet


def test_about_once_a_second_of_wall_time(probe):
    """At least one second apart (never from the per-message path), and not much more: the loop
    looks at the clock after every message and at least every 100 ms."""
    times = [b["t"] for b in probe["beats"] if b["state"] in (STARTING, RUNNING)]
    quiet = [t for t in times if probe["quiet_from"] <= t <= probe["quiet_from"] + probe["quiet_s"]]
    assert len(quiet) >= 2, times
    gaps = [b - a for a, b in zip(times, times[1:])]
    assert gaps and all(0.9 <= g <= 1.6 for g in gaps), gaps


def test_utime_and_counters(probe):
    beats = probe["beats"]
    q0, q1 = probe["quiet_from"], probe["quiet_from"] + probe["quiet_s"]
    running = [b for b in beats if b["state"] == RUNNING and q0 + 0.5 < b["t"] <= q1]
    assert running and running[-1]["utime"] == 5 * PERIOD_US  # newest SIM_CLOCK so far
    done = beats[-1]
    assert done["utime"] == 6 * PERIOD_US
    assert done["dropped"] == 1  # the clock that did not decode
    assert done["invalid"] == 0
    assert done["received"] == probe["log_events"]  # everything it received is in the log


def test_own_heartbeats_are_in_the_log(probe):
    logged = probe["logged_beat_states"]
    assert logged[:1] == [STARTING] and RUNNING in logged, logged


def test_a_tick_sent_again_is_acked_again(probe):
    """Tick 0 acked (next_seq 20), sent again as after a lost ack: acked again; ticks 1-5 are not
    awaited; the final tick 6 is acked."""
    assert [(a["seq"], a["next_seq"], a["participant"]) for a in probe["acks"]] == [
        (0, 20, "logger"), (0, 20, "logger"), (6, 26, "logger")]
