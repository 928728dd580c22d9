"""Plays a plant and other senders towards the bus logger on a private network namespace, and
prints what the logger wrote and how often it woke, as JSON.

`python logger_receive_probe.py MODE`, MODE one of:
- log: the logger (run id 77) gets 50 short messages on A, a 200 000-byte message on BIG (LCM
  sends it in fragments), 5 more on A, then 400 lockstep ticks (SIM_CLOCK 0 ... 400, 400 final)
  of which the probe waits for the logger's ack where the logger named the tick as its next
  (next_seq); then SIGTERM. Prints the log's channels in order, whether BIG came out whole, the
  acks, and the logger's voluntary context switches during the ticks (all its threads).
- lost: the logger on a URL with recv_buf_size=4096 gets 500 datagrams on NOISE at once, which
  rings nothing, so most cannot be queued; prints how many the log holds, how many its last
  heartbeat counts as dropped, and its stderr.
"""
from auvsim.isolation import isolate  # first: before anything starts a thread

URL, HOW = isolate("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304")

import json  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import lcm  # noqa: E402

from auv import heartbeat_t, sim_ack_t, sim_clock_t  # noqa: E402

TICKS = 400
BIG = bytes(range(256)) * (200_000 // 256) + b"end"


def clock(seq: int, final: bool = False) -> bytes:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us = seq * 10000, seq, 77, 10000
    c.mode, c.realtime_factor, c.final_tick, c.honours_next_seq = sim_clock_t.MODE_LOCKSTEP, 0.0, final, True
    return c.encode()


def switches(pid: int) -> int:
    total = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        for line in open(f"/proc/{pid}/task/{task}/status"):
            if line.startswith("voluntary_ctxt_switches:"):
                total += int(line.split()[1])
    return total


def start_logger(url: str, log_path: Path):
    from auvsim.launcher import bus_logger_binary
    lc = lcm.LCM(URL)
    beats: list[heartbeat_t] = []
    acks: list[sim_ack_t] = []
    lc.subscribe("AUV_HEARTBEAT", lambda _c, d: beats.append(heartbeat_t.decode(d)))
    lc.subscribe("SIM_ACK", lambda _c, d: acks.append(sim_ack_t.decode(d)))
    logger = subprocess.Popen([str(bus_logger_binary()), "--output", str(log_path), "--lcm-url", url],
                              env={**os.environ, "AUVSIM_RUN_ID": "77"}, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 10
    while not any(b.name == "logger" for b in beats):
        if time.monotonic() > deadline:
            raise SystemExit("no heartbeat from the logger within 10 s")
        lc.handle_timeout(50)
    return lc, logger, beats, acks


def stop(logger, lc, beats) -> str:
    logger.send_signal(signal.SIGTERM)
    stderr = logger.communicate(timeout=10)[1]
    deadline = time.monotonic() + 1
    while time.monotonic() < deadline:
        lc.handle_timeout(20)
    return stderr


def log_mode() -> dict:
    log_path = Path(tempfile.mkdtemp()) / "bus.lcmlog"
    lc, logger, beats, acks = start_logger(URL, log_path)
    for i in range(50):
        lc.publish("A", b"short %d" % i)
    lc.publish("BIG", BIG)
    for i in range(50, 55):
        lc.publish("A", b"short %d" % i)
    before = switches(logger.pid)
    answer = 0  # the next tick the logger answers (its last ack's next_seq)
    for seq in range(TICKS + 1):
        lc.publish("SIM_CLOCK", clock(seq, final=seq == TICKS))
        if seq >= answer or seq == TICKS:
            deadline = time.monotonic() + 5
            while not any(a.seq == seq for a in acks):
                if time.monotonic() > deadline:
                    raise SystemExit(f"no ack of tick {seq} from the logger")
                lc.handle_timeout(20)
            answer = next(a.next_seq for a in acks if a.seq == seq)
    woke = switches(logger.pid) - before
    stderr = stop(logger, lc, beats)
    events = [(e.channel, e.data) for e in lcm.EventLog(str(log_path))]
    return {"exit": logger.returncode, "stderr": stderr, "switches": woke,
            "channels": [c for c, _ in events if c in ("A", "BIG")],
            "a_payloads": [d.decode() for c, d in events if c == "A"],
            "big_whole": [d == BIG for c, d in events if c == "BIG"],
            "clocks": sum(c == "SIM_CLOCK" for c, _ in events),
            "acks": [(a.seq, a.next_seq) for a in acks]}


def lost_mode() -> dict:
    log_path = Path(tempfile.mkdtemp()) / "bus.lcmlog"
    lc, logger, beats, _ = start_logger(URL.replace("recv_buf_size=4194304", "recv_buf_size=4096"), log_path)
    for _ in range(500):
        lc.publish("NOISE", b"x" * 200)
    stderr = stop(logger, lc, beats)
    last = [b for b in beats if b.name == "logger"][-1]
    noise = sum(e.channel == "NOISE" for e in lcm.EventLog(str(log_path)))
    return {"exit": logger.returncode, "logged": noise, "dropped": last.messages_dropped, "text": last.status_text,
            "stderr": stderr}


def main() -> int:
    if "namespace" not in HOW:
        raise SystemExit(f"cannot isolate the bus here: {HOW}")
    print(json.dumps({"log": log_mode, "lost": lost_mode}[sys.argv[1]]()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
