"""A Python participant answers a plant heartbeat in state STARTING with its own heartbeat at
once (docs/bus.md, Start-up handshake), so a plant waiting for its participants before
tick 0 waits milliseconds, not a heartbeat period (handshake_probe.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from auv import heartbeat_t

HERE = Path(__file__).resolve().parent
# Bound of an answer: an LCM hop on loopback and a Python handler take about a millisecond; the
# 2-core host shared with other runs may delay a wake-up by tens of ms. 0.2 s is far below the 1 s
# heartbeat period that bounded the wait without the answer (a periodic beat falls within 0.2 s of
# a given instant one time in five, so eight trials all answered so by chance are 0.2^8 ~ 3e-6).
ANSWER_WITHIN_S = 0.2


def test_a_starting_plant_heartbeat_is_answered_at_once(tmp_path):
    out = tmp_path / "handshake.json"
    subprocess.run([sys.executable, str(HERE / "handshake_probe.py"), str(out)], check=True, timeout=120)
    r = json.loads(out.read_text())
    delays = r["delays_s"]
    print(f"handshake: answers after {', '.join('-' if d is None else f'{d * 1e3:.1f}' for d in delays)} ms")
    assert all(d is not None and d < ANSWER_WITHIN_S for d in delays), delays
    assert set(r["states"]) == {heartbeat_t.STATE_STARTING}  # no tick yet: still starting
