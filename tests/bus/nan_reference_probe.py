"""Runs a scenario twice with `auvsim run --lcm-url` on a private network namespace: once as it
is, once with a hostile sender. Writes both run folders and what the sender sent as JSON.

- `nan` (default): it answers every valid AUV_REFERENCE at once with a copy whose pose is NaN
  (same utime, same run id: it arrives after the valid one, so in the autopilot's latch it is the
  newer of two equal stamps).
- `clocks`: when it hears tick FORGE_AT_SEQ it sends two forged SIM_CLOCKs: one of the run's own
  id with a far future seq (issue 14 item 17: it stalled every participant), and the next tick's
  with another run id.
- `thrusters`: at tick FORGE_AT_SEQ it sends one decodable AUV_THRUSTER_STATE of 1 thruster
  (issue 14 item 15: it made the metrics fail).

usage: python nan_reference_probe.py SCENARIO RUNS_DIR OUT_JSON [nan|clocks|thrusters]
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import lcm

from auv import autopilot_reference_t, sim_clock_t, thruster_state_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate

RUN_TIMEOUT_S = 240.0
FORGE_AT_SEQ = 30
FUTURE_SEQ = 10**9
OTHER_RUN_ID = 0x5EED


def run(scenario: str, runs_dir: str, url: str, hostile: bool, mode: str = "nan") -> tuple[int, str, int]:
    """(launcher exit status, run folder, hostile messages sent)."""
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
        def on_clock(_ch: str, data: bytes) -> None:
            c = sim_clock_t.decode(data)
            if c.seq != FORGE_AT_SEQ or sent[0]:
                return
            if mode == "thrusters":
                t = thruster_state_t()
                t.utime, t.num_thrusters, t.names = c.utime, 1, ["intruder"]
                t.command_applied, t.thrust, t.shaft_speed, t.power, t.energy = [1.0], [500.0], [0.0], [0.0], [0.0]
                t.energy_total = 0.0
                lc.publish("AUV_THRUSTER_STATE", t.encode())
                sent[0] += 1
                return
            future = sim_clock_t.decode(data)
            future.seq, future.utime = FUTURE_SEQ, FUTURE_SEQ * c.control_period_us
            lc.publish("SIM_CLOCK", future.encode())
            other = sim_clock_t.decode(data)
            other.seq, other.utime, other.run_id = c.seq + 1, c.utime + c.control_period_us, OTHER_RUN_ID
            lc.publish("SIM_CLOCK", other.encode())
            sent[0] += 2
        if mode == "nan":
            lc.subscribe("AUV_REFERENCE", on_reference)
        else:
            lc.subscribe("SIM_CLOCK", on_clock)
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
    mode = sys.argv[4] if len(sys.argv) > 4 else "nan"
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    clean_exit, clean_dir, _ = run(scenario, runs_dir, url, hostile=False)
    hostile_exit, hostile_dir, sent = run(scenario, runs_dir, url, hostile=True, mode=mode)
    out_json.write_text(json.dumps({"clean_exit": clean_exit, "clean_dir": clean_dir, "hostile_exit": hostile_exit,
                                    "hostile_dir": hostile_dir, "sent": sent}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
