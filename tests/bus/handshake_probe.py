"""The start-up handshake from a participant's side: on a private network namespace it starts the
scripted references process (a Python lockstep participant, auvbus.participant), waits for its first
heartbeat, then plays a plant waiting before tick 0: TRIALS times, STARTING heartbeats named
"plant" SPACING_S apart, timing how long the participant takes to send a heartbeat after each.
Writes the delays and the answers' states as JSON.

usage: python handshake_probe.py OUT_JSON
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lcm

from auv import heartbeat_t
from auvbus.channels import DEFAULT_LCM_URL
from auvsim.isolation import isolate

TRIALS = 8
SPACING_S = 0.35          # > the participants' 0.1 s answer limit, and off the 1 s heartbeat period
ANSWER_WINDOW_S = 0.5     # a heartbeat later than this after ours is no answer
START_TIMEOUT_S = 60.0


def main() -> int:
    out_json = Path(sys.argv[1])
    url, how = isolate(DEFAULT_LCM_URL)
    if "namespace" not in how:
        raise SystemExit(f"cannot isolate the bus here: {how}")
    refs = Path(tempfile.mkdtemp()) / "references.json"
    from auvsim.launcher.configs import reference_step_json  # after isolate(): it imports numpy
    from auvsim.schema import ReferenceStep
    step = ReferenceStep.model_validate({"t_s": 0, "mode": "hold_pose", "pose_ned_m": [0.0, 0.0, 2.0], "heading_deg": 0})
    refs.write_text(json.dumps({"steps": [reference_step_json(step)]}))
    lc = lcm.LCM(url)
    beats: list[tuple[float, int]] = []  # (monotonic time, state) of the participant's heartbeats

    def on_heartbeat(_c, data):
        hb = heartbeat_t.decode(data)
        if hb.name == "scripted_references":
            beats.append((time.monotonic(), hb.state))
    lc.subscribe("AUV_HEARTBEAT", on_heartbeat)
    proc = subprocess.Popen([sys.executable, "-m", "scripted_references", "--config", str(refs), "--lcm-url", url],
                            stderr=subprocess.PIPE, text=True)
    delays, states = [], []
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not beats:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise SystemExit("the references process sent no heartbeat")
            lc.handle_timeout(50)
        for k in range(TRIALS):
            end = time.monotonic() + SPACING_S
            while time.monotonic() < end:
                lc.handle_timeout(10)
            seen = len(beats)
            hb = heartbeat_t()
            hb.utime, hb.name, hb.pid, hb.state, hb.status_text = -1, "plant", os.getpid(), heartbeat_t.STATE_STARTING, ""
            sent = time.monotonic()
            lc.publish("AUV_HEARTBEAT", hb.encode())
            while len(beats) == seen and time.monotonic() < sent + ANSWER_WINDOW_S:
                lc.handle_timeout(5)
            if len(beats) > seen:
                delays.append(beats[seen][0] - sent)
                states.append(beats[seen][1])
            else:
                delays.append(None)
                states.append(None)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    out_json.write_text(json.dumps({"delays_s": delays, "states": states}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
