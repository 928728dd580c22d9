"""Bad thruster commands on the bus never reach the physics (SPEC sec. 6): a probe process plays
the autopilot towards a real plant on a private network namespace (bad_commands_probe.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
SWAY_SLOPE_N = 22.0  # sway_fore forward thrust at command +1 (override below)


def test_bad_commands_are_counted_dropped_or_clamped(tmp_path):
    scenario = tmp_path / "bad_commands.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "bad_commands", "duration_s": 0.2, "seed": 0,
        "vehicle": {"file": str(REPO / "vehicles" / "gavia_tested.yaml"),
                    "overrides": {"thruster_models": {"seabotix_btd150": {
                        "forward_max_n": SWAY_SLOPE_N, "lag": {"type": "none"}}}}},
        "initial_state": {"position_ned_m": [0, 0, 2]},
        "clock": {"control_period_s": 0.01, "physics_timestep_s": 0.005},
        "processes": {"commander": "external"},
    }))
    out = tmp_path / "probe.json"
    subprocess.run([sys.executable, str(HERE / "bad_commands_probe.py"), str(scenario), str(out)], check=True,
                   timeout=120)
    r = json.loads(out.read_text())
    assert r["plant_exit"] == 0, r["plant_stderr"]
    assert r["final_tick_seen"]
    # Ticks 0-4 valid and tick 7 (1.5, clamped) accepted; NaN, unknown name, undecodable, Inf dropped.
    assert r["accepted"] == 6
    assert r["clamped"] == 1
    assert r["invalid"] == 4
    assert r["heartbeat_dropped"] >= 1  # the undecodable one
    # The last accepted command is the clamped 1.5 -> 1.0; the later Inf did not replace it.
    assert r["command_applied"] == 1.0
    assert abs(r["thrust_n"] - SWAY_SLOPE_N) < 1e-9
    assert r["truth_finite"]
