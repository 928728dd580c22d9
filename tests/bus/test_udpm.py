"""A participant's own reader of the udpm bus (auvbus.udpm.GroupBus) and LCM understand each
other: it gets LCM's short and fragmented messages as LCM would hand them over, patterns as LCM
reads them, nothing of a channel it does not read; and LCM gets what it publishes
(udpm_probe.py, on a private network namespace)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def test_groupbus_and_lcm_understand_each_other():
    out = subprocess.run([sys.executable, str(HERE / "udpm_probe.py")], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["got"] == [["A", b"short one".hex()], ["BIG_1", True], ["A", ""]], r
    assert r["heard_by_lcm"] == [["FROM_GROUPBUS", "hello"]], r
