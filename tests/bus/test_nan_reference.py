"""A NaN AUV_REFERENCE in the middle of a run changes nothing (issue 14 item 16): the autopilot
drops it on arrival, counts it, and follows the valid reference it came after, so the true
trajectory is bit-identical to the same run without it; forged SIM_CLOCKs (item 17) neither
(nan_reference_probe.py runs both on one private bus)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from auvbus.eventlog import raw_channel, read_log

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
DURATION_S, PERIOD_S = 6.0, 0.05


def step_scenario(tmp_path: Path) -> Path:
    scenario = tmp_path / "nan_reference.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "nan_reference", "duration_s": DURATION_S, "seed": 1,
        "vehicle": {"file": str(REPO / "vehicles" / "gavia_tested.yaml")},
        "initial_state": {"position_ned_m": [0.0, 0.0, 2.0]},
        "clock": {"control_period_s": PERIOD_S},
        "processes": {"commander": "autopilot", "references": "scripted_references"},
        # gains of tests/bus/test_external_plant.py (thesis tables 4.4, 4.5 converted)
        "autopilot": {"dofs": {"sway": {"kp": 19.56, "kd": 9.78}, "yaw": {"kp": 33.61, "kd": 6.72}}},
        # a step 1 m east at 2 s: a reference the autopilot must not miss
        "references": [{"t_s": t, "mode": "hold_pose", "pose_ned_m": [0.0, east, 2.0], "heading_deg": 0,
                        "enable": {"surge": False, "sway": True, "heave": False, "yaw": True}}
                       for t, east in ((0, 0.0), (2, 1.0))],
    }))
    return scenario


def run_probe(tmp_path: Path, mode: str) -> dict:
    out = tmp_path / "probe.json"
    subprocess.run([sys.executable, str(HERE / "nan_reference_probe.py"), str(step_scenario(tmp_path)),
                    str(tmp_path / "runs"), str(out), mode], check=True, timeout=600)
    return json.loads(out.read_text())


def test_a_nan_reference_leaves_the_trajectory_bit_identical(tmp_path):
    r = run_probe(tmp_path, "nan")
    assert r["clean_exit"] == 0 and r["hostile_exit"] == 0, r
    clean, hostile = Path(r["clean_dir"]) / "bus.lcmlog", Path(r["hostile_dir"]) / "bus.lcmlog"
    # The scripted references publish once a simulated second and at the step: 7 valid ones in 6 s,
    # each followed by a NaN copy.
    assert r["sent"] == int(DURATION_S) + 1
    assert len(read_log(hostile, ["AUV_REFERENCE"], skipped=(skipped := {}))["AUV_REFERENCE"]) == int(DURATION_S) + 1
    assert skipped["AUV_REFERENCE"] == {"a NaN or infinite value": r["sent"]}
    states = raw_channel(clean, "AUV_STATE")
    assert len(states) == round(DURATION_S / PERIOD_S) + 1
    assert raw_channel(hostile, "AUV_STATE") == states
    assert raw_channel(hostile, "AUV_THRUSTER_CMD") == raw_channel(clean, "AUV_THRUSTER_CMD") or \
        _same_commands(clean, hostile)
    # The autopilot counted the NaN references in its heartbeat: all but perhaps the last, which
    # answers the final tick's reference and may arrive after the autopilot's last heartbeat.
    beats = [h for h in read_log(hostile, ["AUV_HEARTBEAT"])["AUV_HEARTBEAT"] if h.name == "autopilot"]
    assert r["sent"] - 1 <= beats[-1].messages_invalid <= r["sent"]
    metrics = json.loads((Path(r["hostile_dir"]) / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["log_messages_skipped"]["AUV_REFERENCE"] == {"a NaN or infinite value": r["sent"]}


def _same_commands(clean: Path, hostile: Path) -> bool:
    """The commands' values (their run ids differ from run to run)."""
    a = read_log(clean, ["AUV_THRUSTER_CMD"])["AUV_THRUSTER_CMD"]
    b = read_log(hostile, ["AUV_THRUSTER_CMD"])["AUV_THRUSTER_CMD"]
    return [(m.seq, m.names, m.command) for m in a] == [(m.seq, m.names, m.command) for m in b]


def test_forged_clocks_leave_the_trajectory_bit_identical(tmp_path):
    """Item 17: a SIM_CLOCK of the run's id with a far future seq stalled every participant; one of
    another run id was taken as a tick. Both are ignored: the run ends ok, as it does without them,
    with the same truth to the bit, and the Python participants counted both as invalid."""
    r = run_probe(tmp_path, "clocks")
    assert r["sent"] == 2
    assert r["clean_exit"] == 0, r
    clean, hostile = Path(r["clean_dir"]) / "bus.lcmlog", Path(r["hostile_dir"]) / "bus.lcmlog"
    beats = read_log(hostile, ["AUV_HEARTBEAT"])["AUV_HEARTBEAT"]
    # The Python participants (auvbus.participant) counted both. The C++ logger refuses them too (else the run
    # stalls at the forged seq: "logger did not answer"), but its last heartbeat in the log may come
    # before them (it stops recording before its DONE heartbeat), so its count is not read here.
    for name in ("autopilot", "scripted_references"):
        assert [h for h in beats if h.name == name][-1].messages_invalid == 2, name
    metrics = json.loads((Path(r["hostile_dir"]) / "metrics.json").read_text())
    assert r["hostile_exit"] == 0, metrics["reason"]
    states = raw_channel(clean, "AUV_STATE")
    assert len(states) == round(DURATION_S / PERIOD_S) + 1
    assert raw_channel(hostile, "AUV_STATE") == states
    assert metrics["status"] == "ok" and metrics["ticks"] == len(states)


def test_a_thruster_state_of_the_wrong_shape_is_skipped_by_the_metrics(tmp_path):
    """Item 15: one decodable AUV_THRUSTER_STATE with 1 thruster instead of 5 made the metrics fail
    (inhomogeneous shape) and so the run. It is skipped and counted, and the thrust figures are
    the run's own, equal to those of the same run without it (the intruder claims 500 N)."""
    r = run_probe(tmp_path, "thrusters")
    assert r["sent"] == 1
    assert r["clean_exit"] == 0 and r["hostile_exit"] == 0, r
    clean = json.loads((Path(r["clean_dir"]) / "metrics.json").read_text())
    hostile = json.loads((Path(r["hostile_dir"]) / "metrics.json").read_text())
    assert hostile["status"] == "ok" and "log_error" not in hostile
    assert hostile["peak_thrust_N"] == clean["peak_thrust_N"]
    assert hostile["energy_J"] == clean["energy_J"]
    assert clean["log_messages_skipped"] == {}
    (reason, count), = hostile["log_messages_skipped"]["AUV_THRUSTER_STATE"].items()
    assert count == 1 and reason.startswith("names other than the run's 5")
