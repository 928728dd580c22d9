"""Plays a finished run's event log to a live recorder process (`python -m viz`) on a private
network namespace, in lockstep: every SIM_CLOCK waits for the recorder's SIM_ACK of that seq
before the next event goes out, as the plant would.

    python node_probe.py LOG RUN_DIR OUT_RRD RESULT_JSON

RUN_DIR is handed to the recorder (`--run-dir`); its config is the played run's recorder.json.
SIM_ACK and AUV_HEARTBEAT events of the log are not replayed. The result JSON holds the
recorder's exit status, the ticks played and acked, and the tail of its stderr.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import lcm

from auv import heartbeat_t, sim_ack_t, sim_clock_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate
from auvbus.eventlog import iter_events

ACK_TIMEOUT_S = 10.0
START_TIMEOUT_S = 30.0
EXIT_TIMEOUT_S = 30.0


def main() -> int:
    log, run_dir, out_rrd, result = (Path(a) for a in sys.argv[1:5])
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        result.write_text(json.dumps({"skipped": f"cannot isolate the bus here: {how}"}))
        return 0
    lc = lcm.LCM(url)
    acks: set[int] = set()
    heartbeats: list[int] = []

    def on_ack(_c, data):
        a = sim_ack_t.decode(data)
        if a.participant == "recorder":
            acks.add(a.seq)

    def on_hb(_c, data):
        hb = heartbeat_t.decode(data)
        if hb.name == "recorder":
            heartbeats.append(hb.state)

    lc.subscribe("SIM_ACK", on_ack)
    lc.subscribe("AUV_HEARTBEAT", on_hb)
    stderr_path = out_rrd.with_suffix(".stderr")
    with open(stderr_path, "wb") as err:
        # the recorder's config as the launcher wrote it for the run whose log is played
        proc = subprocess.Popen([sys.executable, "-m", "viz", "--run-dir", str(run_dir), "--out", str(out_rrd),
                                 "--config", str(log.parent / "recorder.json"), "--lcm-url", url],
                                stdin=subprocess.DEVNULL, stdout=err, stderr=subprocess.STDOUT)

    def wait(cond, timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            if proc.poll() is not None:
                raise RuntimeError(f"recorder exited ({proc.returncode}) while waiting for {what}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"timed out waiting for {what}")
            lc.handle_timeout(20)

    ticks = 0
    error = ""
    try:
        wait(lambda: heartbeats, START_TIMEOUT_S, "the recorder's heartbeat")
        for ch, data in iter_events(log):
            if ch in ("SIM_ACK", "AUV_HEARTBEAT"):
                continue
            lc.publish(ch, data)
            if ch == "SIM_CLOCK":
                seq = sim_clock_t.decode(data).seq
                ticks += 1
                wait(lambda: seq in acks, ACK_TIMEOUT_S, f"the ack of tick {seq}")
        proc.wait(EXIT_TIMEOUT_S)
    except (RuntimeError, subprocess.TimeoutExpired) as e:
        error = str(e)
        proc.kill()
        proc.wait()
    result.write_text(json.dumps({
        "exit_status": proc.returncode, "error": error, "ticks_played": ticks, "acks": len(acks),
        "heartbeat_states": sorted(set(heartbeats)),
        "stderr_tail": stderr_path.read_text(errors="replace")[-3000:],
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
