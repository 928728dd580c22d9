"""Across hosts (SPEC sec. 3): the plant, logger and scripted references on one test host, the
autopilot on another, LCM multicast with TTL 1 over the veth pair between them only. The run
completes and, in lockstep, its truth log is bit-identical to the same scenario on one host."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from auvbus.eventlog import raw_channel, read_log
from auvsim.launcher.configs import autopilot_json
from auvsim.schema import load_scenario

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
URL_TTL1 = "udpm://239.255.76.67:7667?ttl=1"


def scenario(commander: str) -> dict:
    return {
        "name": f"two_hosts_{commander}", "duration_s": 10.0, "seed": 3,
        "vehicle": {"file": str(REPO / "vehicles" / "case_study.yaml")},
        "initial_state": {"position_ned_m": [0.0, 0.0, 2.0]},
        "sensors": {"position": {"sample_period_s": 0.01, "delay_s": 0.25, "resolution_m": 0.1}},
        "clock": {"control_period_s": 0.02},
        "processes": {"commander": commander, "references": "scripted_references", "external_timeout_s": 30.0},
        "autopilot": {"dofs": {"sway": {"kp": 37.33}}},
        "references": [{"t_s": 0, "mode": "hold_pose", "pose_ned_m": [0.0, 1.0, 2.0],
                        "enable": {"surge": False, "sway": True, "heave": False, "yaw": False}}],
    }


def run_dir_of(out: str) -> Path:
    return Path(out.strip().splitlines()[-1])


@pytest.fixture
def hosts():
    if os.geteuid() != 0:
        pytest.skip("creating network namespaces needs root")
    names = (f"auvA{os.getpid() % 10000}", f"auvB{os.getpid() % 10000}")
    subprocess.run([str(HERE / "two_hosts.sh"), "up", *names], check=True, timeout=30)
    yield names
    subprocess.run([str(HERE / "two_hosts.sh"), "down", *names], timeout=30)


def test_two_hosts_lockstep_matches_one_host(tmp_path, hosts):
    host_a, host_b = hosts
    split = tmp_path / "split.yaml"
    split.write_text(yaml.safe_dump(scenario("external")))
    single = tmp_path / "single.yaml"
    single.write_text(yaml.safe_dump(scenario("autopilot")))

    # The autopilot's config, as the launcher would write it (autopilot.json).
    resolved = load_scenario(split)
    ap_cfg = tmp_path / "autopilot.json"
    ap_cfg.write_text(json.dumps(autopilot_json(resolved)))  # as the launcher writes it

    autopilot = subprocess.Popen(["ip", "netns", "exec", host_b, sys.executable, "-m", "autopilot", "--config",
                                  str(ap_cfg), "--name", "commander", "--lcm-url", URL_TTL1], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, text=True)
    try:
        a = subprocess.run(["ip", "netns", "exec", host_a, sys.executable, "-m", "auvsim.cli", "run", str(split),
                            "--runs-dir", str(tmp_path / "runs_a"), "--lcm-url", URL_TTL1, "--quiet",
                            "--print-run-dir"], capture_output=True, text=True, timeout=180)
        autopilot_rc = autopilot.wait(timeout=30)
    finally:
        if autopilot.poll() is None:
            autopilot.kill()
    assert a.returncode == 0, a.stderr
    assert autopilot_rc == 0, autopilot.stderr.read()
    one = subprocess.run([sys.executable, "-m", "auvsim.cli", "run", str(single), "--runs-dir",
                          str(tmp_path / "runs_1"), "--quiet", "--print-run-dir"], capture_output=True, text=True,
                         timeout=180)
    assert one.returncode == 0, one.stderr

    two_dir, one_dir = run_dir_of(a.stdout), run_dir_of(one.stdout)
    for channel in ("AUV_STATE", "AUV_NAV"):
        split_msgs = raw_channel(two_dir / "bus.lcmlog", channel)
        assert len(split_msgs) == round(10.0 / 0.02) + 1, channel
        assert split_msgs == raw_channel(one_dir / "bus.lcmlog", channel), channel
    # The commands to the bit but for their run id, which each run draws anew.
    commands = [[(m.utime, m.seq, m.names, m.command) for m in read_log(d / "bus.lcmlog", ["AUV_THRUSTER_CMD"],
                                                                       run_id=0)["AUV_THRUSTER_CMD"]]
                for d in (two_dir, one_dir)]
    assert len(commands[0]) == round(10.0 / 0.02) + 1
    assert commands[0] == commands[1]
    metrics = json.loads((two_dir / "metrics.json").read_text())
    print(f"two hosts: {metrics['wall_time_s']:.2f} s wall, {metrics['realtime_factor']:.1f}x; "
          f"one host: {json.loads((one_dir / 'metrics.json').read_text())['realtime_factor']:.1f}x")
