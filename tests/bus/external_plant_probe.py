"""An external plant written only from docs/external.md, docs/bus.md and the message types: a
decoupled 4-DOF Gavia model (thesis ch. 5 coefficients) that publishes SIM_CLOCK (lockstep),
AUV_NAV and AUV_HEARTBEAT as "plant", and applies AUV_THRUSTER_CMD. It runs `auvsim run --lcm-url URL`
(the scenario's plant is `external`) next to itself on a private network namespace, and writes
the launcher's exit status and the run folder as JSON.

Run id (docs/bus.md, *Run id*): it takes the run id of the first AUVSIM_RUN it hears while it waits
for the participants' heartbeats (the launcher announces it from before it starts anything);
without one by then it draws its own, which the participants adopt from its first SIM_CLOCK. It
stamps the run id on every SIM_CLOCK and ignores commands and acks of another run id (and, in
lockstep, commands that answer another tick), as our plant does.

With --nav-only it is a vehicle without a simulation clock, as a real one (processes.tick_on:
nav): no SIM_CLOCK and no acks, only AUV_NAV every control period of its own time, which runs
SPEEDUP times faster than the wall clock, applying whatever command came last.

usage: python external_plant_probe.py SCENARIO RUNS_DIR OUT_JSON PARTICIPANT[,PARTICIPANT...] [--nav-only]
"""
from __future__ import annotations

import json
import math
import os
import secrets
import subprocess
import sys
import time
from pathlib import Path

import lcm

from auv import heartbeat_t, nav_t, run_info_t, sim_ack_t, sim_clock_t, thruster_command_t
from auvbus.channels import AUVSIM_RUN, DEFAULT_LCM_URL
from auvbus.runid import run_id_accepted
from auvsim.isolation import isolate

DT_S = 0.05                        # control period of the external plant
M_SWAY, M_YAW = 63.0 + 59.6, 28.5 + 13.3   # m + Y_vdot', I_z + N_rdot' (tables 5.5, 5.7)
Y_V, N_R = 12.0, 12.0              # linear damping (tables 5.5, 5.7)
FWD_N, BWD_N, LEVER_M = 22.0, 13.0, 0.6   # Seabotix pair as in vehicles/gavia_tested.yaml
SPEEDUP = 5.0                      # --nav-only: own time per wall time


def thrust(c: float) -> float:
    return FWD_N * c if c >= 0 else BWD_N * c


def main() -> int:
    scenario, runs_dir, out_json, participants = sys.argv[1], sys.argv[2], Path(sys.argv[3]), sys.argv[4].split(",")
    nav_only = "--nav-only" in sys.argv[5:]
    # --also-wait-for NAME: an ack the plant also waits for, from a participant that need not exist
    extra = sys.argv[sys.argv.index("--also-wait-for") + 1] if "--also-wait-for" in sys.argv else None
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    lc = lcm.LCM(url)
    commands: dict[str, float] = {}
    acks: set[str] = set()
    seq = 0
    run = {"id": 0}  # the run id: the first AUVSIM_RUN's, else our own
    foreign = [0]    # commands and acks of another run, or commands of another tick

    def on_run_info(_c, data):
        info = run_info_t.decode(data)
        if not run["id"] and info.run_id > 0:
            run["id"] = info.run_id

    def on_cmd(_c, data):
        m = thruster_command_t.decode(data)
        if not run_id_accepted(run["id"], m.run_id) or (not nav_only and m.seq != seq):
            foreign[0] += 1
            return
        commands.update(zip(m.names, m.command))

    received = [0]  # messages handled, as our plant counts them in its heartbeat (the acks among them)

    def on_ack(_c, data):
        received[0] += 1
        a = sim_ack_t.decode(data)
        if a.seq == seq and run_id_accepted(run["id"], a.run_id):
            acks.add(a.participant)

    alive: set[str] = set()

    def on_heartbeat(_c, data):
        alive.add(heartbeat_t.decode(data).name)

    lc.subscribe("AUV_THRUSTER_CMD", on_cmd)
    lc.subscribe("SIM_ACK", on_ack)
    lc.subscribe("AUV_HEARTBEAT", on_heartbeat)
    lc.subscribe(AUVSIM_RUN, on_run_info)

    def heartbeat(state: int, utime: int) -> None:
        hb = heartbeat_t()
        hb.utime, hb.name, hb.pid, hb.state, hb.status_text = utime, "plant", os.getpid(), state, "probe"
        hb.messages_received, hb.messages_dropped, hb.messages_invalid = received[0], 0, 0
        lc.publish("AUV_HEARTBEAT", hb.encode())

    launcher = subprocess.Popen([sys.executable, "-m", "auvsim.cli", "run", scenario, "--runs-dir", runs_dir,
                                 "--lcm-url", url, "--quiet", "--print-run-dir"], stdout=subprocess.PIPE, text=True)
    # Announce ourselves and start once every participant has sent its heartbeat (docs/external.md,
    # *A lockstep plant of your own*: the launcher waits for ours before it carries on; the bus
    # logger announces itself too).
    deadline = time.monotonic() + 120.0
    last_beat = 0.0
    while not set(participants) <= alive and time.monotonic() < deadline:
        if time.monotonic() - last_beat > 0.5:
            heartbeat(heartbeat_t.STATE_STARTING, -1)
            last_beat = time.monotonic()
        lc.handle_timeout(50)
    if not run["id"]:
        run["id"] = secrets.randbits(63) or 1  # no launcher announced one: a run of our own
    east_m, v_m_s, psi_rad, r_rad_s = 0.0, 0.0, 0.0, 0.0
    ticks = round(30.0 / DT_S)
    wall_start = time.monotonic()
    for seq in range(ticks + 1):
        clock = sim_clock_t()
        clock.utime, clock.seq, clock.control_period_us = round(seq * DT_S * 1e6), seq, round(DT_S * 1e6)
        clock.run_id = run["id"]
        clock.mode, clock.realtime_factor, clock.final_tick = sim_clock_t.MODE_LOCKSTEP, 0.0, seq == ticks
        nav = nav_t()
        nav.utime, nav.valid = clock.utime, 63
        nav.position_ned, nav.depth, nav.altitude = [0.0, east_m, 2.0], 2.0, 18.0
        nav.rpy, nav.velocity_body, nav.angular_velocity_body = [0.0, 0.0, psi_rad], [0.0, v_m_s, 0.0], [0.0, 0.0, r_rad_s]
        acks.clear()
        lc.publish("AUV_NAV", nav.encode())
        if nav_only:  # its own clock: the next period starts at its wall instant, commands as they come
            while time.monotonic() < wall_start + (seq + 1) * DT_S / SPEEDUP:
                lc.handle_timeout(1)
            if time.monotonic() - last_beat > 0.5:
                heartbeat(heartbeat_t.STATE_RUNNING, clock.utime)
                last_beat = time.monotonic()
        else:
            lc.publish("SIM_CLOCK", clock.encode())
        resent = time.monotonic()
        while not nav_only and not set(participants) | ({extra} if extra else set()) <= acks:
            if time.monotonic() > deadline or launcher.poll() is not None:
                launcher.kill()
                out, _ = launcher.communicate(timeout=60)
                out_json.write_text(json.dumps({"error": f"no acks at tick {seq}: {sorted(acks)}",
                                                "launcher_exit": launcher.returncode,
                                                "run_dir": (out.strip().splitlines() or [""])[-1]}))
                return 1
            if time.monotonic() - last_beat > 0.5:
                heartbeat(heartbeat_t.STATE_RUNNING, clock.utime)
                last_beat = time.monotonic()
            if time.monotonic() - resent > 0.5:  # participants still starting: tell them again
                lc.publish("SIM_CLOCK", clock.encode())
                resent = time.monotonic()
            lc.handle_timeout(20)
        fore, aft = thrust(commands.get("sway_fore", 0.0)), thrust(commands.get("sway_aft", 0.0))
        for _ in range(10):  # 10 substeps per control period, explicit Euler
            h = DT_S / 10
            v_m_s += h * (fore + aft - Y_V * v_m_s) / M_SWAY
            r_rad_s += h * (LEVER_M * (fore - aft) - N_R * r_rad_s) / M_YAW
            east_m += h * v_m_s * math.cos(psi_rad)
            psi_rad += h * r_rad_s
    heartbeat(heartbeat_t.STATE_DONE, round(ticks * DT_S * 1e6))
    out, _ = launcher.communicate(timeout=60)
    out_json.write_text(json.dumps({"launcher_exit": launcher.returncode, "run_dir": out.strip().splitlines()[-1],
                                    "final_east_m": east_m, "final_heading_rad": psi_rad, "run_id": run["id"],
                                    "foreign": foreign[0]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
