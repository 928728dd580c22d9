"""Drives a real plant as its only lockstep participant and sends it bad thruster commands.

Run as `python bad_commands_probe.py SCENARIO OUT_JSON` (root, or with user namespaces): it
isolates itself on a private network namespace, starts the plant, answers each tick, and
writes what the plant reported (last thruster state, last heartbeat, truth finiteness) as JSON.
Plan per tick: 0-4 valid 0.5 on sway_fore; 5 NaN; 6 unknown thruster; 7 value 1.5 (clamped);
8 bytes that do not decode; 9 +Inf; then nothing.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lcm

from auv import heartbeat_t, sim_ack_t, sim_clock_t, thruster_command_t, thruster_state_t, vehicle_state_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate


def command(utime: int, seq: int, names: list[str], values: list[float], run_id: int = 0) -> bytes:
    m = thruster_command_t()
    m.utime, m.seq, m.run_id = utime, seq, run_id
    m.num_thrusters = len(names)
    m.names, m.command = names, values
    return m.encode()


def main() -> int:
    scenario, out_json = Path(sys.argv[1]), Path(sys.argv[2])
    url, how = isolate(DEFAULT_LCM_URL)
    # imported after isolating: they import numpy, whose threads would keep us from making a user namespace
    from auvsim.launcher import plant_binary
    from auvsim.schema import load_scenario
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    cfg_path = Path(tempfile.mkdtemp()) / "plant_config.json"
    cfg_path.write_text(json.dumps(load_scenario(scenario).plant_config()))

    lc = lcm.LCM(url)
    seen = {"state": None, "heartbeat": None, "finite": True, "final": False}

    def on_clock(_c, data):
        clock = sim_clock_t.decode(data)
        k = clock.seq
        plan = {5: ["sway_fore"], 6: ["bogus"], 7: ["sway_fore"], 9: ["sway_fore"]}
        if k <= 4:
            lc.publish("AUV_THRUSTER_CMD", command(clock.utime, k, ["sway_fore"], [0.5], clock.run_id))
        elif k == 5:
            lc.publish("AUV_THRUSTER_CMD", command(clock.utime, k, plan[k], [math.nan], clock.run_id))
        elif k == 6:
            lc.publish("AUV_THRUSTER_CMD", command(clock.utime, k, plan[k], [0.3], clock.run_id))
        elif k == 7:
            lc.publish("AUV_THRUSTER_CMD", command(clock.utime, k, plan[k], [1.5], clock.run_id))
        elif k == 8:
            lc.publish("AUV_THRUSTER_CMD", b"\x00\x01not an lcm message")
        elif k == 9:
            lc.publish("AUV_THRUSTER_CMD", command(clock.utime, k, plan[k], [math.inf], clock.run_id))
        ack = sim_ack_t()
        ack.utime, ack.seq, ack.participant, ack.run_id = clock.utime, k, "probe", clock.run_id
        lc.publish("SIM_ACK", ack.encode())
        seen["final"] = clock.final_tick

    def on_state(_c, data):
        s = vehicle_state_t.decode(data)
        seen["finite"] = seen["finite"] and all(math.isfinite(v) for v in (*s.velocity_body, *s.position_ned))

    def on_thr(_c, data):
        seen["state"] = thruster_state_t.decode(data)

    def on_hb(_c, data):
        hb = heartbeat_t.decode(data)
        if hb.name == "plant":
            seen["heartbeat"] = hb
            if hb.state == heartbeat_t.STATE_STARTING:  # the plant waits for its participants' heartbeats
                ours = heartbeat_t()
                ours.utime, ours.name, ours.pid, ours.state = -1, "probe", 0, heartbeat_t.STATE_RUNNING
                ours.status_text = ""
                lc.publish("AUV_HEARTBEAT", ours.encode())

    lc.subscribe("SIM_CLOCK", on_clock)
    lc.subscribe("AUV_STATE", on_state)
    lc.subscribe("AUV_THRUSTER_STATE", on_thr)
    lc.subscribe("AUV_HEARTBEAT", on_hb)
    plant = subprocess.Popen([str(plant_binary()), "--config", str(cfg_path), "--lcm-url", url,
                              "--participants", "probe", "--run-id", "random"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    while plant.poll() is None and time.monotonic() < deadline:
        lc.handle_timeout(100)
    if plant.poll() is None:
        plant.kill()
    stderr = plant.communicate()[1]
    while lc.handle_timeout(50) > 0:
        pass
    st, hb = seen["state"], seen["heartbeat"]
    i = list(st.names).index("sway_fore")
    out_json.write_text(json.dumps({
        "plant_exit": plant.returncode, "plant_stderr": stderr, "truth_finite": seen["finite"],
        "final_tick_seen": seen["final"], "accepted": st.commands_accepted, "invalid": st.commands_invalid,
        "clamped": st.commands_clamped, "command_applied": st.command_applied[i], "thrust_n": st.thrust[i],
        "heartbeat_dropped": hb.messages_dropped if hb else None,
        "heartbeat_invalid": hb.messages_invalid if hb else None}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
