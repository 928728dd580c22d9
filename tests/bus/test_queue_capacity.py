"""A lockstep participant that lags (it skips ticks, or is held up) keeps what it has not handled
yet: its subscriptions hold far more than LCM's default of 30 unhandled messages, which dropped
clocks of participants that skipped ticks and whole ticks of a lagging logger."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def test_a_lagging_participant_loses_nothing_where_lcm_default_would():
    out = subprocess.run([sys.executable, str(HERE / "queue_probe.py")], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    counts = json.loads(out.strip().splitlines()[-1])
    assert counts["participant"] == 200, counts
    assert counts["default"] < 200, counts  # LCM's own limit is real: the check above can fail
