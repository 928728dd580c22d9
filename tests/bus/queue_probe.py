"""Publishes 200 messages on a private network namespace while nobody handles them, then counts
what a LockstepParticipant subscription and a plain LCM subscription (LCM's default queue
capacity) deliver. Prints JSON {"participant": n, "default": m}.

usage: python queue_probe.py
"""
from __future__ import annotations

import json
import sys
import time

import lcm

from auv import heartbeat_t
from auvbus.channels import DEFAULT_LCM_URL, BusConfig
from auvbus.participant import LockstepParticipant
from auvsim.isolation import isolate

MESSAGES = 200


def drain(lc: lcm.LCM) -> None:
    while lc.handle_timeout(0) > 0:
        pass


def main() -> int:
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    counts = {"participant": 0, "default": 0}
    participant = LockstepParticipant("probe", BusConfig(url), on_tick=lambda _clock: None)
    participant.subscribe("PROBE", heartbeat_t, lambda _m: counts.__setitem__("participant", counts["participant"] + 1))
    plain = lcm.LCM(url)
    plain.subscribe("PROBE", lambda _c, _d: counts.__setitem__("default", counts["default"] + 1))
    sender = lcm.LCM(url)
    hb = heartbeat_t()
    for i in range(MESSAGES):
        hb.utime = i
        sender.publish("PROBE", hb.encode())
    time.sleep(0.5)  # every receive thread has read its socket by now; no handler has run
    drain(participant.lc)
    drain(plain)
    print(json.dumps(counts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
