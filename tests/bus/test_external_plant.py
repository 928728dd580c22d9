"""A plant of our own, written from docs/external.md, docs/bus.md and the types, replaces the simulator
(`processes.plant: external`): the launcher starts the rest, waits for its heartbeat, and the
autopilot holds station 1 m east on its navigation (external_plant_probe.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

from auvbus.eventlog import read_log

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
TARGET_EAST_M = 1.0


def station_keeping_scenario(path: Path, **clock_and_processes) -> Path:
    path.write_text(yaml.safe_dump({
        "name": path.stem, "duration_s": 30.0, "seed": 0,
        "vehicle": {"file": str(REPO / "vehicles" / "gavia_tested.yaml")},
        "clock": {"control_period_s": 0.05, **clock_and_processes.get("clock", {})},
        "processes": {"plant": "external", "commander": "autopilot", "references": "scripted_references",
                      "external_timeout_s": 20.0, **clock_and_processes.get("processes", {})},
        # kp = P 40 deg/m * 2 * 22 N / 90 deg (table 4.4), kd from D 20; yaw from table 4.5, P 2, D 0.4.
        "autopilot": {"dofs": {"sway": {"kp": 19.56, "kd": 9.78}, "yaw": {"kp": 33.61, "kd": 6.72}}},
        "references": [{"t_s": 0, "mode": "hold_pose", "pose_ned_m": [0.0, TARGET_EAST_M, 2.0], "heading_deg": 0,
                        "enable": {"surge": False, "sway": True, "heave": False, "yaw": True}}],
    }))
    return path


def run_probe_and_check_the_station(tmp_path: Path, scenario: Path, participants: str, *flags: str) -> dict:
    """Runs the probe plant with the launcher; the run is ok and the station kept: within 0.1 m
    of the target after 30 s (the closed-loop Gavia sway settles in about 27 s with thesis
    sensors; this plant has ideal navigation), heading held within 1 deg. Returns the probe's result."""
    out = tmp_path / "probe.json"
    subprocess.run([sys.executable, str(HERE / "external_plant_probe.py"), str(scenario), str(tmp_path / "runs"),
                    str(out), participants, *flags], check=True, timeout=180)
    r = json.loads(out.read_text())
    assert "error" not in r, r
    assert r["launcher_exit"] == 0
    metrics = json.loads((Path(r["run_dir"]) / "metrics.json").read_text())
    assert metrics["status"] == "ok", metrics["reason"]
    assert abs(r["final_east_m"] - TARGET_EAST_M) < 0.1
    assert abs(r["final_heading_rad"]) < 0.0175
    return r


def test_external_plant_station_keeping(tmp_path):
    scenario = station_keeping_scenario(tmp_path / "external_plant.yaml")
    r = run_probe_and_check_the_station(tmp_path, scenario, "logger,scripted_references,autopilot")
    log = read_log(Path(r["run_dir"]) / "bus.lcmlog", ["AUV_THRUSTER_CMD", "AUV_NAV", "AUV_REFERENCE", "SIM_ACK"],
                   run_id=0)  # every message, whatever its run id
    assert len(log["AUV_THRUSTER_CMD"]) == len(log["AUV_NAV"]) == round(30.0 / 0.05) + 1
    # The run id this plant stamped on its clocks (the launcher's, or its own without one) comes back
    # on every ack, command and reference, and no command or ack was refused as another run's.
    for channel in ("AUV_THRUSTER_CMD", "AUV_REFERENCE", "SIM_ACK"):
        assert {m.run_id for m in log[channel]} == {r["run_id"]}, channel
    assert r["foreign"] == 0


def test_vehicle_without_a_clock_drives_the_autopilot_on_its_navigation(tmp_path):
    """A vehicle that publishes only AUV_NAV, as a real one through links/nav_udp (no SIM_CLOCK,
    no acks), in real time with processes.tick_on: nav: the autopilot and the scripted references
    tick on each navigation message, stamp their outputs with its time, and the station is held.
    The probe's own time runs 5x the wall clock, and it applies whatever command came last."""
    scenario = station_keeping_scenario(tmp_path / "vehicle_nav_only.yaml", clock={"mode": "realtime"},
                                        processes={"tick_on": "nav"})
    r = run_probe_and_check_the_station(tmp_path, scenario, "scripted_references,autopilot", "--nav-only")
    log = read_log(Path(r["run_dir"]) / "bus.lcmlog", ["AUV_THRUSTER_CMD", "AUV_NAV", "SIM_CLOCK", "AUV_REFERENCE"])
    assert not log["SIM_CLOCK"]
    nav_times = {n.utime for n in log["AUV_NAV"]}
    assert len(nav_times) == round(30.0 / 0.05) + 1
    # One command per navigation message, stamped with its time (a message lost on the way would
    # show as a gap; allow a few for a loaded machine: UDP, no lockstep here).
    assert {c.utime for c in log["AUV_THRUSTER_CMD"]} <= nav_times
    assert len(log["AUV_THRUSTER_CMD"]) >= 0.98 * len(nav_times)
    assert log["AUV_REFERENCE"] and log["AUV_REFERENCE"][0].utime == 0
    # Without AUV_STATE the run is timed by the navigation, and its plot drawn from it.
    metrics = json.loads((Path(r["run_dir"]) / "metrics.json").read_text())
    assert metrics["time_source"] == "AUV_NAV" and metrics["sim_time_s"] == max(nav_times) * 1e-6
    assert metrics["ticks"] == len(log["AUV_NAV"])
    assert (Path(r["run_dir"]) / "summary.png").stat().st_size > 10_000


def test_a_plant_stuck_waiting_for_an_ack_is_reported_with_the_participants_times(tmp_path):
    """A lockstep plant that waits for an ack that never comes (here from a participant that does
    not exist) still sends heartbeats, and counts the acks the others repeat for the re-sent
    tick, but its time stands still at 0 (the first tick): after external_timeout_s the launcher
    fails the run saying so, with each participant's last heartbeat time, rather than calling the
    plant silent or taking the acks for progress."""
    scenario = station_keeping_scenario(tmp_path / "stuck_plant.yaml", processes={"external_timeout_s": 3.0})
    out = tmp_path / "probe.json"
    probe = subprocess.run([sys.executable, str(HERE / "external_plant_probe.py"), str(scenario),
                            str(tmp_path / "runs"), str(out), "logger,scripted_references,autopilot", "--also-wait-for", "ghost"],
                           timeout=180)
    assert probe.returncode == 1
    r = json.loads(out.read_text())
    assert r["error"].startswith("no acks at tick 0") and r["launcher_exit"] == 1
    metrics = json.loads((Path(r["run_dir"]) / "metrics.json").read_text())
    assert metrics["status"] == "failed"
    assert "made no progress for 3 s" in metrics["reason"] and "stays at 0.000 s" in metrics["reason"]
    assert "autopilot at 0.000 s" in metrics["reason"] and "references at 0.000 s" in metrics["reason"]
