"""The bus logger's receive side (bus_logger/group_receiver.hpp): it writes every message in the
order it came, a large one (sent by LCM in fragments) whole, and it wakes only for what it
answers, not for every message (logger_receive_probe.py, on a private network namespace)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
TICKS = 400
ACK_EVERY = 20  # the logger's default --ack-every


def probe(mode: str) -> dict:
    out = subprocess.run([sys.executable, str(HERE / "logger_receive_probe.py"), mode], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def logged() -> dict:
    r = probe("log")
    assert r["exit"] == 0, r["stderr"]
    return r


def test_every_message_in_order_and_a_fragmented_one_whole(logged):
    assert logged["channels"] == ["A"] * 50 + ["BIG"] + ["A"] * 5
    assert logged["a_payloads"] == [f"short {i}" for i in range(55)]
    assert logged["big_whole"] == [True]
    assert logged["clocks"] == TICKS + 1


def test_it_acks_every_20th_tick_and_the_final_one(logged):
    assert logged["acks"] == [[seq, seq + ACK_EVERY] for seq in range(0, TICKS + 1, ACK_EVERY)]


def test_it_sleeps_through_the_ticks_it_does_not_answer(logged):
    """Its bell rings for the ticks it acks and every 4th one: about TICKS / 4 wake-ups (plus its
    100 ms timer), where LCM's receive thread and the main thread both woke for every clock (at
    least 2 * TICKS)."""
    assert logged["switches"] < TICKS / 2, logged["switches"]


def test_a_datagram_it_could_not_queue_is_counted_and_named():
    """500 datagrams at once on a 4 KiB receive buffer while it sleeps (NOISE rings nothing): what
    the kernel could not queue is counted as dropped in its heartbeat and named in its text and on
    stderr; each datagram is either in the log or counted (the count may also hold its own
    heartbeat, lost in the same flood)."""
    r = probe("lost")
    assert r["exit"] == 0, r["stderr"]
    assert r["dropped"] > 0, r  # the buffer holds a handful of 200-byte datagrams
    assert r["logged"] + r["dropped"] >= 500, r
    assert f"{r['dropped']} datagrams lost" in r["text"] and "datagrams lost" in r["stderr"], r
