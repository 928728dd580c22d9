"""Runs a scenario twice with `auvsim run --lcm-url` on a private network namespace: once as it
is, once with a hostile sender that answers every valid AUV_REFERENCE at once with a copy whose
pose is NaN (same utime, same run id: it arrives after the valid one, so in the autopilot's latch
it is the newer of two equal stamps). Writes both run folders and the number of NaN references
sent as JSON.

usage: python nan_reference_probe.py SCENARIO RUNS_DIR OUT_JSON
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import lcm

from auv import autopilot_reference_t
from auvsim.bus import DEFAULT_LCM_URL
from auvsim.isolation import isolate

RUN_TIMEOUT_S = 240.0


def run(scenario: str, runs_dir: str, url: str, hostile: bool) -> tuple[int, str, int]:
    """(launcher exit status, run folder, NaN references sent)."""
    launcher = subprocess.Popen([sys.executable, "-m", "auvsim.cli", "run", scenario, "--runs-dir", runs_dir,
                                 "--lcm-url", url, "--quiet", "--print-run-dir", "--recorder", "none"],
                                stdout=subprocess.PIPE, text=True)
    sent = [0]
    lc = lcm.LCM(url) if hostile else None
    if lc is not None:
        def on_reference(_ch: str, data: bytes) -> None:
            m = autopilot_reference_t.decode(data)
            if all(math.isfinite(v) for v in m.pose_ned):
                m.pose_ned = [math.nan, math.nan, math.nan]
                lc.publish("AUV_REFERENCE", m.encode())
                sent[0] += 1
        lc.subscribe("AUV_REFERENCE", on_reference)
    try:
        if lc is not None:
            while launcher.poll() is None:
                lc.handle_timeout(50)
        out, _ = launcher.communicate(timeout=RUN_TIMEOUT_S)
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
    return launcher.returncode, (out.strip().splitlines() or [""])[-1], sent[0]


def main() -> int:
    scenario, runs_dir, out_json = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    clean_exit, clean_dir, _ = run(scenario, runs_dir, url, hostile=False)
    hostile_exit, hostile_dir, sent = run(scenario, runs_dir, url, hostile=True)
    out_json.write_text(json.dumps({"clean_exit": clean_exit, "clean_dir": clean_dir, "hostile_exit": hostile_exit,
                                    "hostile_dir": hostile_dir, "nan_references_sent": sent}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
