"""Plant and one commander alone, for `bench.py`: the "plant plus autopilot" of issue 3's target,
with no logger and no references process on the bus.

It isolates its bus as a run does (auvsim.isolation: a private network namespace) and, like
`auvsim run` in lockstep, runs both processes as SCHED_BATCH (no wake-up preemption). It starts
the commander (the autopilot of a run folder, or bench/null_commander.py with or without
--ack-only), waits for its heartbeat, publishes the run's first scripted reference once (utime -1, so the autopilot
takes it from tick 0), runs the plant in lockstep with the commander as its only participant
(`plant`: the plant alone), and prints the plant's microseconds per tick and real-time factor as
JSON. It gives both processes one run id of its own (AUVSIM_RUN_ID in their environment, which
each reads as the default of its --run-id), as the launcher does, and stamps it on the reference.

    python bench/pair.py RUN_DIR plant|ack|null|autopilot
"""
from __future__ import annotations

import json
import os
import re
import secrets
import subprocess
import sys
import time
from pathlib import Path

import lcm

from auv import autopilot_reference_t, heartbeat_t
from auvbus.channels import AUV_HEARTBEAT, AUV_REFERENCE, DEFAULT_LCM_URL
from auvbus.runid import RUN_ID_ENV
from auvsim.isolation import isolate

REPO = Path(__file__).resolve().parents[1]
PLANT = REPO / "build" / "plant_mujoco" / "plant_mujoco"
HEARTBEAT_TIMEOUT_S = 30.0


def first_reference(run_dir: Path, run_id: int) -> autopilot_reference_t:
    """The run's first scripted reference as the scripted references publish it, stamped -1."""
    # imported here, after isolate(): they import numpy, whose threads would keep the process from
    # making a user namespace
    from scripted_references.config import read
    from scripted_references.node import reference_msg
    m = reference_msg(read(str(run_dir / "references.json"))[0], -1)
    m.run_id = run_id
    return m


def main() -> int:
    run_dir, which = Path(sys.argv[1]), sys.argv[2]
    url, _ = isolate(DEFAULT_LCM_URL)  # before any thread; the children inherit the namespace
    os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))  # the children inherit it, as the launcher's do
    run_id = secrets.randbits(63) or 1
    env = {**os.environ, RUN_ID_ENV: str(run_id)}  # the plant and the commander: one run id, whichever reads it
    plant_config = json.loads((run_dir / "plant_config.json").read_text())
    names = ",".join(t["name"] for t in plant_config["vehicle"]["thrusters"])
    commander = {"autopilot": [sys.executable, "-m", "autopilot", "--config", str(run_dir / "autopilot.json")],
                 "null": [sys.executable, str(REPO / "bench" / "null_commander.py"), "--thrusters", names],
                 "ack": [sys.executable, str(REPO / "bench" / "null_commander.py"), "--thrusters", names,
                         "--ack-only"],
                 "plant": None}[which]
    name = "autopilot" if which == "autopilot" else "commander"  # the null commander acks as the role
    plant = [str(PLANT), "--config", str(run_dir / "plant_config.json"), "--lcm-url", url]
    proc = None
    try:
        if commander is not None:
            proc = subprocess.Popen([*commander, "--lcm-url", url], cwd=REPO, stderr=subprocess.DEVNULL, env=env)
            lc = lcm.LCM(url)
            heard = []
            subscription = lc.subscribe(AUV_HEARTBEAT, lambda _ch, data: heard.append(heartbeat_t.decode(data).name))
            deadline = time.monotonic() + HEARTBEAT_TIMEOUT_S
            while name not in heard:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise SystemExit(f"no heartbeat from the {which} commander within {HEARTBEAT_TIMEOUT_S:.0f} s")
                lc.handle_timeout(100)
            if which == "autopilot":
                lc.publish(AUV_REFERENCE, first_reference(run_dir, run_id).encode())
            lc.unsubscribe(subscription)
            del lc  # leaves the bus: a third receiver of every message would slow the pair down
            plant += ["--participants", name]
        out = subprocess.run(plant, capture_output=True, text=True, timeout=600, check=True, env=env)
        if proc is not None:
            proc.wait(timeout=30)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
    done = re.search(r"done at t = (\S+) s after (\S+) s wall", out.stderr)
    sim_s, wall_s = float(done.group(1)), float(done.group(2))
    ticks = round(sim_s / plant_config["clock"]["control_period_s"]) + 1
    print(json.dumps({"us_per_tick": 1e6 * wall_s / ticks, "realtime_factor": sim_s / wall_s}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
