"""Plays the plant's only lockstep participant (or a plant, towards the bus logger) on a private
network namespace and records what the run id and the start-up handshake did, as JSON.

`python plant_run_id_probe.py MODE SCENARIO OUT_JSON`, MODE one of:
- plant: a plant with the run id in AUVSIM_RUN_ID (as auvsim run starts it) and --participants probe. The probe answers the plant's STARTING
  heartbeats only from 1 s after the plant's start (tick 0 must wait for it), then acks every
  tick with the run id; tick 3 a command of another run, tick 4 one with a future seq, tick 5 a
  valid one, tick 6 acks with end_run from a non-participant and from another run, tick 7 an ack
  of another run only (the real one 0.3 s later: the plant must wait for it), tick 8 an untagged
  command (run id 0).
- timeout: a plant with --participants probe,ghost and clock.ack_timeout_s 1; ghost never speaks.
- adopt: a plant with neither --run-id nor --participants; the probe announces a run on AUVSIM_RUN.
- logger: the bus logger with run id 77 (AUVSIM_RUN_ID); the probe sends a plant STARTING heartbeat and SIM_CLOCK
  ticks of runs 78 and 77.
"""
from auvsim.isolation import isolate  # first: before anything starts a thread

URL, HOW = isolate("udpm://239.255.76.67:7667?ttl=0")

import json  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import lcm  # noqa: E402

from auv import heartbeat_t, run_info_t, sim_ack_t, sim_clock_t, thruster_command_t, thruster_state_t  # noqa: E402
from auvsim.launcher import bus_logger_binary, plant_binary  # noqa: E402
from auvsim.schema import load_scenario  # noqa: E402

RUN_ID = 1234
DELAY_S = 1.0  # the probe's heartbeat comes this long after the plant's start


def heartbeat(name: str, state: int) -> bytes:
    hb = heartbeat_t()
    hb.utime, hb.name, hb.pid, hb.state, hb.status_text = -1, name, 0, state, ""
    return hb.encode()


def command(run_id: int, seq: int, value: float) -> bytes:
    m = thruster_command_t()
    m.utime, m.seq, m.run_id = 0, seq, run_id
    m.num_thrusters, m.names, m.command = 1, ["sway_fore"], [value]
    return m.encode()


def ack(run_id: int, seq: int, who: str = "probe", end_run: bool = False) -> bytes:
    a = sim_ack_t()
    a.utime, a.seq, a.participant, a.run_id, a.next_seq, a.end_run = 0, seq, who, run_id, 0, end_run
    return a.encode()


def clock(run_id: int, seq: int) -> bytes:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us, c.mode = seq * 10000, seq, run_id, 10000, sim_clock_t.MODE_LOCKSTEP
    c.realtime_factor, c.final_tick, c.honours_next_seq = 0.0, False, True
    return c.encode()


def start_plant(cfg: dict, *args: str, run_id_env: str = "") -> subprocess.Popen:
    path = Path(tempfile.mkdtemp()) / "plant_config.json"
    path.write_text(json.dumps(cfg))
    env = {k: v for k, v in os.environ.items() if k != "AUVSIM_RUN_ID"}
    if run_id_env:
        env["AUVSIM_RUN_ID"] = run_id_env
    return subprocess.Popen([str(plant_binary()), "--config", str(path), "--lcm-url", URL, *args],
                            stderr=subprocess.PIPE, text=True, env=env)


def serve(lc: lcm.LCM, proc: subprocess.Popen, limit_s: float, step=None) -> str:
    deadline = time.monotonic() + limit_s
    while proc.poll() is None and time.monotonic() < deadline:
        lc.handle_timeout(20)
        if step:
            step()
    if proc.poll() is None:
        proc.kill()
    return proc.communicate(timeout=10)[1]


def plant_mode(cfg: dict) -> dict:
    lc = lcm.LCM(URL)
    r = {"clock_run_ids": [], "seqs": [], "hb_sent_at": None, "tick0_at": None, "tick8_at": None,
         "real_ack7_at": None, "state": None}
    handled: set[int] = set()
    pending = {}
    t0 = time.monotonic()

    def on_hb(_c, data):
        hb = heartbeat_t.decode(data)
        if (hb.name == "plant" and hb.state == heartbeat_t.STATE_STARTING and r["hb_sent_at"] is None
                and time.monotonic() - t0 >= DELAY_S):
            lc.publish("AUV_HEARTBEAT", heartbeat("probe", heartbeat_t.STATE_RUNNING))
            r["hb_sent_at"] = time.monotonic() - t0

    def on_clock(_c, data):
        c = sim_clock_t.decode(data)
        k = c.seq
        r["clock_run_ids"].append(c.run_id)
        r["seqs"].append(k)
        now = time.monotonic() - t0
        if k == 0 and r["tick0_at"] is None:
            r["tick0_at"] = now
        if k == 8 and r["tick8_at"] is None:
            r["tick8_at"] = now
        if k not in handled:
            handled.add(k)
            if k == 3:
                lc.publish("AUV_THRUSTER_CMD", command(999, 3, 0.9))
            elif k == 4:
                lc.publish("AUV_THRUSTER_CMD", command(RUN_ID, 9, 0.9))
            elif k == 5:
                lc.publish("AUV_THRUSTER_CMD", command(RUN_ID, 5, 0.5))
            elif k == 6:
                lc.publish("SIM_ACK", ack(RUN_ID, 6, who="intruder", end_run=True))
                lc.publish("SIM_ACK", ack(999, 6, end_run=True))
            elif k == 7:
                lc.publish("SIM_ACK", ack(999, 7))
                pending[7] = time.monotonic() + 0.3
                return
            elif k == 8:
                lc.publish("AUV_THRUSTER_CMD", command(0, 8, 0.3))
        if k == 7 and 7 in pending:
            return  # the real ack is still to come
        lc.publish("SIM_ACK", ack(c.run_id, k))

    def on_state(_c, data):
        r["state"] = thruster_state_t.decode(data)

    def step():
        if 7 in pending and time.monotonic() >= pending[7]:
            del pending[7]
            r["real_ack7_at"] = time.monotonic() - t0
            lc.publish("SIM_ACK", ack(RUN_ID, 7))

    lc.subscribe("AUV_HEARTBEAT", on_hb)
    lc.subscribe("SIM_CLOCK", on_clock)
    lc.subscribe("AUV_THRUSTER_STATE", on_state)
    plant = start_plant(cfg, "--participants", "probe", run_id_env=str(RUN_ID))  # as auvsim run gives it
    stderr = serve(lc, plant, 60.0, step)
    st = r.pop("state")
    r.update(plant_exit=plant.returncode, plant_stderr=stderr,
             foreign=st.commands_foreign if st else None, accepted=st.commands_accepted if st else None)
    return r


def timeout_mode(cfg: dict) -> dict:
    cfg["clock"]["ack_timeout_s"] = 1.0
    lc = lcm.LCM(URL)
    lc.subscribe("AUV_HEARTBEAT", lambda _c, d: heartbeat_t.decode(d).name == "plant" and lc.publish(
        "AUV_HEARTBEAT", heartbeat("probe", heartbeat_t.STATE_RUNNING)))
    ticks = []
    lc.subscribe("SIM_CLOCK", lambda _c, d: ticks.append(sim_clock_t.decode(d).seq))
    t0 = time.monotonic()
    plant = start_plant(cfg, "--run-id", str(RUN_ID), "--participants", "probe,ghost")
    stderr = serve(lc, plant, 30.0)
    return {"plant_exit": plant.returncode, "plant_stderr": stderr, "wall_s": time.monotonic() - t0, "ticks": ticks}


def adopt_mode(cfg: dict) -> dict:
    lc = lcm.LCM(URL)
    ids = []

    def on_clock(_c, data):
        c = sim_clock_t.decode(data)
        ids.append(c.run_id)
        lc.publish("SIM_ACK", ack(c.run_id, c.seq))

    lc.subscribe("SIM_CLOCK", on_clock)
    lc.subscribe("AUV_HEARTBEAT", lambda _c, d: heartbeat_t.decode(d).name == "plant" and lc.publish(
        "AUV_HEARTBEAT", heartbeat("probe", heartbeat_t.STATE_RUNNING)))
    info = run_info_t()
    info.run_id, info.scenario, info.duration_us = 555, "probe", round(cfg["duration_s"] * 1e6)
    info.control_period_us, info.mode = 10000, run_info_t.MODE_LOCKSTEP
    info.num_participants, info.participants = 1, ["probe"]
    plant = start_plant(cfg)
    last = [0.0]

    def announce():
        if time.monotonic() - last[0] >= 0.2:
            lc.publish("AUVSIM_RUN", info.encode())
            last[0] = time.monotonic()

    stderr = serve(lc, plant, 30.0, announce)
    return {"plant_exit": plant.returncode, "plant_stderr": stderr, "clock_run_ids": sorted(set(ids))}


def logger_mode(out_dir: Path) -> dict:
    lc = lcm.LCM(URL)
    acks, beats = [], []
    lc.subscribe("SIM_ACK", lambda _c, d: acks.append(sim_ack_t.decode(d)))
    lc.subscribe("AUV_HEARTBEAT", lambda _c, d: beats.append((time.monotonic(), heartbeat_t.decode(d))))
    logger = subprocess.Popen([str(bus_logger_binary()), "--output", str(out_dir / "bus.lcmlog"), "--lcm-url", URL,
                               "--ack-every", "1"], stderr=subprocess.PIPE, text=True,
                              env={**os.environ, "AUVSIM_RUN_ID": "77"})
    r = {}
    try:
        deadline = time.monotonic() + 10.0
        while not any(hb.name == "logger" for _t, hb in beats) and time.monotonic() < deadline:
            lc.handle_timeout(20)
        time.sleep(0.3)  # past its first heartbeat; the next regular one is ~0.7 s away
        while lc.handle_timeout(0) > 0:
            pass
        beats.clear()
        sent = time.monotonic()
        lc.publish("AUV_HEARTBEAT", heartbeat("plant", heartbeat_t.STATE_STARTING))
        lc.publish("SIM_CLOCK", clock(78, 0))   # another run: not answered
        lc.publish("SIM_CLOCK", clock(77, 0))   # ours
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            lc.handle_timeout(20)
        answers = [t - sent for t, hb in beats if hb.name == "logger"]
        r["answer_after_s"] = answers[0] if answers else None
        r["acks"] = [(a.seq, a.run_id, a.participant) for a in acks]
    finally:
        logger.terminate()
        logger.wait(timeout=10)
    while lc.handle_timeout(50) > 0:
        pass
    done = [hb for _t, hb in beats if hb.name == "logger"]
    r["invalid"] = done[-1].messages_invalid if done else None
    r["logger_exit"] = logger.returncode
    return r


def main() -> int:
    mode, scenario, out_json = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    if "namespace" not in HOW:
        raise SystemExit(f"cannot isolate the bus here: {HOW}")
    cfg = load_scenario(scenario).plant_config()
    result = {"plant": plant_mode, "timeout": timeout_mode, "adopt": adopt_mode}.get(mode)
    out = result(cfg) if result else logger_mode(out_json.parent)
    out_json.write_text(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
