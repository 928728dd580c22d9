"""auvbus.udpm.GroupBus against LCM itself on a private network namespace: what LCM publishes
(a short message, one large enough to go in fragments, one on a channel not subscribed) and what
GroupBus publishes for an LCM subscriber. Prints JSON.

usage: python udpm_probe.py
"""
from auvsim.isolation import isolate  # first: before anything starts a thread

URL, HOW = isolate("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import lcm  # noqa: E402

from auvbus.udpm import GroupBus  # noqa: E402

BIG = bytes(range(256)) * 1000  # 256 000 bytes: LCM sends it in fragments


def main() -> int:
    if "namespace" not in HOW:
        raise SystemExit(f"cannot isolate the bus here: {HOW}")
    theirs = lcm.LCM(URL)
    heard_by_lcm: list[tuple[str, bytes]] = []
    theirs.subscribe("FROM_GROUPBUS", lambda c, d: heard_by_lcm.append((c, d)))
    ours = GroupBus(URL)
    got: list[tuple[str, bytes]] = []
    ours.subscribe("A", lambda c, d: got.append((c, d)))
    ours.subscribe("BIG_.*", lambda c, d: got.append((c, d)))  # a pattern, as LCM reads it
    theirs.publish("A", b"short one")
    theirs.publish("C", b"not subscribed")
    theirs.publish("BIG_1", BIG)
    theirs.publish("A", b"")
    ours.publish("FROM_GROUPBUS", b"hello")
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline and (len(got) < 3 or not heard_by_lcm):
        ours.handle_timeout(50)
        theirs.handle_timeout(0)
    print(json.dumps({"got": [[c, d.hex() if c.startswith("A") else (d == BIG)] for c, d in got],
                      "heard_by_lcm": [[c, d.decode()] for c, d in heard_by_lcm]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
